# Figures drawn in process: cairo pages (PNG, PDF, SVG, pixels), axes and
# keys, animated GIFs (an LZW encoder of its own). cairo is linked by
# absolute path, so the exported package needs no find module for it.
find_path(FORMSIM_CAIRO_INCLUDE_DIR cairo.h PATH_SUFFIXES cairo REQUIRED)
find_library(FORMSIM_CAIRO_LIBRARY cairo REQUIRED)
find_package(ZLIB REQUIRED)
formsim_add_library(NAME figure
  SOURCES src/canvas.cpp src/axes.cpp src/gif.cpp
  DEPS_PRIVATE ${FORMSIM_CAIRO_LIBRARY} ZLIB::ZLIB)
target_include_directories(formsim_figure SYSTEM PRIVATE
  ${FORMSIM_CAIRO_INCLUDE_DIR})
