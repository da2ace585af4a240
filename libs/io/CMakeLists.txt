formsim_add_library(NAME io
  SOURCES src/run.cpp
  DEPS_PUBLIC formsim::sim
  DEPS_PRIVATE formsim::config nlohmann_json::nlohmann_json)
