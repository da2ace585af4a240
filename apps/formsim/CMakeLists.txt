add_executable(formsim main.cpp)
# The GUI is a module loaded for --gui only (formsim/viz/options.h): the
# headers of formsim::viz, none of its libraries.
target_link_libraries(formsim PRIVATE formsim_app_main formsim::run formsim::world ${CMAKE_DL_LIBS})
target_include_directories(formsim PRIVATE
  $<TARGET_PROPERTY:formsim::viz,INTERFACE_INCLUDE_DIRECTORIES>)
add_dependencies(formsim formsim_gui_plugin)
target_compile_definitions(formsim PRIVATE FORMSIM_VERSION="${PROJECT_VERSION}"
  FORMSIM_LIBDIR="${CMAKE_INSTALL_LIBDIR}")
formsim_warnings(formsim)
install(TARGETS formsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
