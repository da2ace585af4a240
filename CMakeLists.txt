cmake_minimum_required(VERSION 3.16)
project(formsim VERSION 0.1.0 LANGUAGES CXX
  DESCRIPTION "Leader-follower formation simulator and control library")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FORMSIM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FORMSIM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(FORMSIM_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(FORMSIM_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
# formsim-sweep under mpirun: ON needs MPI, OFF builds the local runner only;
# unset, it is ON when find_package(MPI) finds a C++ MPI (OpenMPI on Debian).
if(NOT DEFINED FORMSIM_WITH_MPI)
  find_package(MPI QUIET COMPONENTS CXX)
  set(_formsim_mpi_default OFF)
  if(MPI_CXX_FOUND)
    set(_formsim_mpi_default ON)
  endif()
  option(FORMSIM_WITH_MPI "Build formsim-sweep with MPI (auto-detected)"
         ${_formsim_mpi_default})
endif()
if(FORMSIM_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  message(STATUS "formsim-sweep: MPI ${MPI_CXX_VERSION} (mpiexec: ${MPIEXEC_EXECUTABLE})")
else()
  message(STATUS "formsim-sweep: without MPI (local runner only)")
endif()

# No path of the source or build tree in the binaries (__FILE__ in
# FORMSIM_CHECK messages, debug info): an installed formsim must not point
# back at the tree it was built from (tests/install_run.sh checks).
add_compile_options("-ffile-prefix-map=${PROJECT_SOURCE_DIR}/="
                    "-ffile-prefix-map=${PROJECT_BINARY_DIR}/=")

if(FORMSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(cmake/formsim_helpers.cmake)

# --- dependencies (Debian packages; scripts/install-deps.sh installs them) ---
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(mrpt-config REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The shipped data: share/formsim (navigator config, ...), config/ and
# worlds/. The programs find it at run time relative to their executable
# (formsim/core/share.h: <exe>/../share/formsim, <exe>/../../share/formsim,
# or $FORMSIM_SHARE_DIR); no path is compiled in. The build tree gets a
# mirror of links, ${PROJECT_BINARY_DIR}/share/formsim, laid out like an
# install, so build/apps/formsim/formsim and build/tests/* find it.
set(_formsim_mirror "${PROJECT_BINARY_DIR}/share/formsim")
file(MAKE_DIRECTORY "${_formsim_mirror}")
file(GLOB _formsim_share_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/share/formsim"
     "${CMAKE_CURRENT_SOURCE_DIR}/share/formsim/*")
foreach(f ${_formsim_share_files})
  file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/share/formsim/${f}"
       "${_formsim_mirror}/${f}" SYMBOLIC)
endforeach()
foreach(d config worlds)
  file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/${d}" "${_formsim_mirror}/${d}"
       SYMBOLIC)
endforeach()

add_subdirectory(libs/core)
add_subdirectory(libs/figure)
add_subdirectory(libs/formation)
add_subdirectory(libs/follower)
add_subdirectory(libs/config)
add_subdirectory(libs/world)
add_subdirectory(libs/physics)
add_subdirectory(libs/sensors)
add_subdirectory(libs/localization)
add_subdirectory(libs/nav)
add_subdirectory(libs/sim)
add_subdirectory(libs/io)
add_subdirectory(libs/run)
add_subdirectory(libs/viz)
add_subdirectory(libs/sweep)
add_subdirectory(apps/common)
add_subdirectory(apps/formsim)
add_subdirectory(apps/formsim-sweep)
add_subdirectory(apps/formsim-compare)
add_subdirectory(apps/formsim-replay)

if(FORMSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FORMSIM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# <prefix>/share/formsim: the navigator config and the marker, the shipped
# scenarios (config/, whose world = ../worlds/x.ini still resolves) and
# worlds (worlds/, without the picture-making tools).
install(DIRECTORY share/formsim DESTINATION ${CMAKE_INSTALL_DATADIR})
install(DIRECTORY worlds/ DESTINATION ${CMAKE_INSTALL_DATADIR}/formsim/worlds
        PATTERN "tools" EXCLUDE)

# --- install / export: find_package(formsim) in other projects ---
install(EXPORT formsimTargets NAMESPACE formsim::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/formsim)
configure_package_config_file(cmake/formsimConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/formsimConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/formsim)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/formsimConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/formsimConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/formsimConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/formsim)
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/formsim/config)
