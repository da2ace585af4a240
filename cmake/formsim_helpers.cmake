# formsim_add_library(NAME <name> SOURCES ... DEPS_PUBLIC ... DEPS_PRIVATE ...)
# Creates formsim_<name> with the alias formsim::<name>, public headers in
# libs/<name>/include, warnings on, and an install/export rule.
function(formsim_add_library)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS_PUBLIC;DEPS_PRIVATE" ${ARGN})
  set(tgt formsim_${A_NAME})
  add_library(${tgt} ${A_SOURCES})
  add_library(formsim::${A_NAME} ALIAS ${tgt})
  set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${A_NAME}
                                          OUTPUT_NAME formsim-${A_NAME})
  target_include_directories(${tgt} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${tgt} PUBLIC ${A_DEPS_PUBLIC} PRIVATE ${A_DEPS_PRIVATE})
  formsim_warnings(${tgt})
  install(TARGETS ${tgt} EXPORT formsimTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

function(formsim_warnings tgt)
  target_compile_options(${tgt} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
    # No code reads errno after a math call: let sqrt/hypot inline.
    -fno-math-errno)
  if(FORMSIM_WARNINGS_AS_ERRORS)
    target_compile_options(${tgt} PRIVATE -Werror)
  endif()
endfunction()
