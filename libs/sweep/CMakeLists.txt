formsim_add_library(NAME sweep
  SOURCES src/study.cpp src/runner.cpp src/stats.cpp src/report.cpp
  DEPS_PUBLIC formsim::core
  DEPS_PRIVATE formsim::io formsim::config nlohmann_json::nlohmann_json)
