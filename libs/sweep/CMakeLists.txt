formsim_add_library(NAME sweep
  SOURCES src/study.cpp src/runner.cpp src/stats.cpp src/report.cpp
  DEPS_PUBLIC formsim::core formsim::sim
  DEPS_PRIVATE formsim::run formsim::io formsim::config nlohmann_json::nlohmann_json)
