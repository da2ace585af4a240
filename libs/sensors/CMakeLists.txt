find_package(mrpt-obs REQUIRED)
find_package(mrpt-random REQUIRED)
find_package(mrpt-maps REQUIRED)
formsim_add_library(NAME sensors
  SOURCES src/odometry.cpp src/gyro.cpp src/laser.cpp src/link.cpp
  DEPS_PUBLIC formsim::core formsim::formation formsim::physics
  DEPS_PRIVATE formsim::world mrpt::obs mrpt::random mrpt::maps)
