add_executable(formsim-replay main.cpp)
target_link_libraries(formsim-replay PRIVATE formsim_app_main formsim::viz formsim::run
                      nlohmann_json::nlohmann_json)
target_compile_definitions(formsim-replay PRIVATE FORMSIM_VERSION="${PROJECT_VERSION}")
formsim_warnings(formsim-replay)
install(TARGETS formsim-replay RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
