# Assembling a run from its config and running it with its outputs: what
# the formsim app, formsim-sweep and the benchmarks share.
formsim_add_library(NAME run
  SOURCES src/run.cpp src/observer_thread.cpp
  DEPS_PUBLIC formsim::io formsim::sim
  DEPS_PRIVATE formsim::config)
