formsim_add_library(NAME config
  SOURCES src/ini.cpp
  DEPS_PUBLIC formsim::core
  DEPS_PRIVATE mrpt::config)
