find_package(mrpt-slam REQUIRED)
find_package(mrpt-maps REQUIRED)
find_package(mrpt-obs REQUIRED)
find_package(mrpt-random REQUIRED)
formsim_add_library(NAME localization
  SOURCES src/particle_filter.cpp src/params.cpp
  DEPS_PUBLIC formsim::core formsim::sensors
  DEPS_PRIVATE formsim::world mrpt::slam mrpt::maps mrpt::obs mrpt::random)
