find_package(mrpt-obs REQUIRED)
find_package(mrpt-random REQUIRED)
formsim_add_library(NAME sensors
  SOURCES src/odometry.cpp
  DEPS_PUBLIC formsim::core formsim::physics
  DEPS_PRIVATE mrpt::obs mrpt::random)
