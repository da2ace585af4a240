formsim_add_library(NAME sim
  SOURCES src/scenario.cpp src/simulation.cpp src/faults.cpp src/checks.cpp
          src/localization_stage.cpp
          src/sensing.cpp src/metrics.cpp src/clutter.cpp
  DEPS_PUBLIC formsim::formation formsim::follower formsim::nav formsim::config
              formsim::physics formsim::sensors formsim::localization
  DEPS_PRIVATE formsim::world)
