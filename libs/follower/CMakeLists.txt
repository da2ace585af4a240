find_package(mrpt-nav REQUIRED)
find_package(mrpt-kinematics REQUIRED)
formsim_add_library(NAME follower
  SOURCES src/follower_component.cpp
  DEPS_PUBLIC formsim::formation mrpt::nav mrpt::kinematics)
