# Figures drawn in process: cairo raster pages (PNG, pixels), PDF and SVG
# pages written here (the PDF embeds a subset of the TrueType font
# fontconfig finds), axes and keys, animated GIFs (an LZW encoder of its
# own). cairo and fontconfig are linked by absolute path, so the exported
# package needs no find module for them.
find_path(FORMSIM_CAIRO_INCLUDE_DIR cairo.h PATH_SUFFIXES cairo REQUIRED)
find_library(FORMSIM_CAIRO_LIBRARY cairo REQUIRED)
find_path(FORMSIM_FONTCONFIG_INCLUDE_DIR fontconfig/fontconfig.h REQUIRED)
find_library(FORMSIM_FONTCONFIG_LIBRARY fontconfig REQUIRED)
find_package(ZLIB REQUIRED)
formsim_add_library(NAME figure
  SOURCES src/canvas.cpp src/axes.cpp src/gif.cpp src/pdf.cpp
          src/rle_deflate.cpp src/truetype.cpp
  DEPS_PRIVATE ${FORMSIM_CAIRO_LIBRARY} ${FORMSIM_FONTCONFIG_LIBRARY}
               ZLIB::ZLIB)
target_include_directories(formsim_figure SYSTEM PRIVATE
  ${FORMSIM_CAIRO_INCLUDE_DIR} ${FORMSIM_FONTCONFIG_INCLUDE_DIR})
