# The 3-D view of a formation (MRPT opengl scene, CDisplayWindow3D window,
# off-screen snapshots): formsim --gui and formsim-replay.
find_package(mrpt-gui REQUIRED)
find_package(mrpt-opengl REQUIRED)
find_package(mrpt-obs REQUIRED)
find_package(X11 REQUIRED)
formsim_add_library(NAME viz
  SOURCES src/scene.cpp src/viewer.cpp src/display.cpp src/live.cpp src/replay.cpp
  DEPS_PUBLIC formsim::sim
  DEPS_PRIVATE formsim::config formsim::world formsim::nav mrpt::gui
               mrpt::opengl mrpt::obs nlohmann_json::nlohmann_json X11::X11)
# The plots' palette (formsim io's private header): the same robot colours.
target_include_directories(formsim_viz PRIVATE ${PROJECT_SOURCE_DIR}/libs/io/src)
if(FORMSIM_SANITIZE)
  # As libs/io's scene.cpp: MRPT's over-aligned opengl types.
  set_source_files_properties(src/scene.cpp src/viewer.cpp PROPERTIES
    COMPILE_OPTIONS -fno-sanitize=alignment)
endif()
