find_package(mrpt-obs REQUIRED)
find_package(mrpt-io REQUIRED)
find_package(mrpt-serialization REQUIRED)
formsim_add_library(NAME io
  SOURCES src/run.cpp src/rawlog.cpp
  DEPS_PUBLIC formsim::sim
  DEPS_PRIVATE formsim::config nlohmann_json::nlohmann_json mrpt::obs
               mrpt::io mrpt::serialization)
