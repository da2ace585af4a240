# What the apps share: app_main.h (exceptions to messages and exit codes).
add_library(formsim_app_main INTERFACE)
target_include_directories(formsim_app_main INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(formsim_app_main INTERFACE formsim::core)
