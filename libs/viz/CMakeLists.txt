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

# formsim-gui.so: what `formsim --gui` loads (dlopen), so that the formsim
# app itself links no GUI library. Built beside the formsim executable;
# installed in <libdir>/formsim.
add_library(formsim_gui_plugin MODULE src/plugin.cpp)
target_link_libraries(formsim_gui_plugin PRIVATE formsim::viz)
set_target_properties(formsim_gui_plugin PROPERTIES
  PREFIX "" OUTPUT_NAME formsim-gui
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/apps/formsim)
formsim_warnings(formsim_gui_plugin)
install(TARGETS formsim_gui_plugin
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/formsim)
