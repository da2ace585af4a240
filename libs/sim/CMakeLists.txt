formsim_add_library(NAME sim
  SOURCES src/scenario.cpp src/simulation.cpp
  DEPS_PUBLIC formsim::formation formsim::nav formsim::config
  DEPS_PRIVATE formsim::physics)
