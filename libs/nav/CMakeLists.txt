formsim_add_library(NAME nav
  SOURCES src/trajectory.cpp
  DEPS_PUBLIC formsim::core)
