# Figures drawn in process: cairo's image, PDF and SVG surfaces (cairo
# writes the PNG, PDF and SVG files; fontconfig finds the font), axes and
# keys, animated GIFs (frames mapped to a palette here, the file written by
# giflib). cairo and giflib are linked by absolute path, so the exported
# package needs no find module for them.
find_path(FORMSIM_CAIRO_INCLUDE_DIR cairo.h PATH_SUFFIXES cairo REQUIRED)
find_library(FORMSIM_CAIRO_LIBRARY cairo REQUIRED)
find_path(FORMSIM_GIF_INCLUDE_DIR gif_lib.h REQUIRED)
find_library(FORMSIM_GIF_LIBRARY gif REQUIRED)
formsim_add_library(NAME figure
  SOURCES src/canvas.cpp src/axes.cpp src/figure.cpp src/gif.cpp
  DEPS_PRIVATE ${FORMSIM_CAIRO_LIBRARY} ${FORMSIM_GIF_LIBRARY})
target_include_directories(formsim_figure SYSTEM PRIVATE
  ${FORMSIM_CAIRO_INCLUDE_DIR} ${FORMSIM_GIF_INCLUDE_DIR})
