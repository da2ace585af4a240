formsim_add_library(NAME physics
  SOURCES src/kinematic.cpp
  DEPS_PUBLIC formsim::core)
