find_package(GTest REQUIRED)
include(GoogleTest)

# formsim_test(<name> SOURCES ... LIBS ... [LABELS ...])
function(formsim_test name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    FORMSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FORMSIM_APP="$<TARGET_FILE:formsim>")
  formsim_warnings(${name})
  # The sanitizer run (scripts/test.sh) builds only what its labels need.
  if("unit" IN_LIST A_LABELS OR "fuzz" IN_LIST A_LABELS)
    set_property(GLOBAL APPEND PROPERTY FORMSIM_UNIT_FUZZ_TESTS ${name})
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS "${A_LABELS}"
                       DISCOVERY_TIMEOUT 60)
  # gtest_discover_tests's PROPERTIES cannot carry a list (the ';' is lost
  # on the way to the discovery script): with several labels, set them from
  # a CTest include file that runs after the discovered tests are added.
  list(LENGTH A_LABELS n_labels)
  if(n_labels GREATER 1)
    set(f "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
    file(WRITE "${f}"
         "if(${name}_TESTS)\n"
         "  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${A_LABELS}\")\n"
         "endif()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${f}")
  endif()
endfunction()

formsim_test(test_core SOURCES test_core.cpp LIBS formsim::core LABELS unit)
formsim_test(test_formation SOURCES test_formation.cpp test_estimator.cpp
             LIBS formsim::formation LABELS unit)
find_package(mrpt-kinematics REQUIRED)
find_package(mrpt-maps REQUIRED)
formsim_test(test_follower SOURCES test_follower.cpp
             LIBS formsim::follower LABELS unit)
formsim_test(test_nav SOURCES test_nav.cpp
             LIBS formsim::nav formsim::sim formsim::physics formsim::sensors
                  mrpt::kinematics mrpt::maps
             LABELS unit)
formsim_test(test_config SOURCES test_config.cpp
             LIBS formsim::config formsim::sim formsim::run LABELS unit)
formsim_test(test_sim SOURCES test_sim.cpp
             LIBS formsim::sim formsim::physics formsim::run LABELS unit)
formsim_test(test_app SOURCES test_app.cpp
             LIBS formsim::core nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_app formsim)
formsim_test(test_exit_codes SOURCES test_exit_codes.cpp
             LIBS formsim::core nlohmann_json::nlohmann_json LABELS e2e)
target_compile_definitions(test_exit_codes PRIVATE
  FORMSIM_SWEEP_APP="$<TARGET_FILE:formsim-sweep>")
add_dependencies(test_exit_codes formsim formsim-sweep)
formsim_test(test_clutter SOURCES test_clutter.cpp
             LIBS formsim::sim formsim::world nlohmann_json::nlohmann_json
             LABELS unit)
add_dependencies(test_clutter formsim)
formsim_test(test_clutter_scenarios SOURCES test_clutter_scenarios.cpp
             LIBS formsim::core nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_clutter_scenarios formsim)

# The installed package: find_package(formsim) and link only formsim::formation.
add_test(NAME install_find_package
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.sh
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_find_package PROPERTIES LABELS install TIMEOUT 600)
# The installed formsim runs every installed config from cwd = / without
# the source or build tree (install_run.sh says how that is checked).
add_test(NAME install_runs_shipped_scenarios
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_run.sh
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_runs_shipped_scenarios PROPERTIES
                     LABELS "e2e;install" TIMEOUT 900)

formsim_test(test_physics SOURCES test_physics.cpp LIBS formsim::physics
             LABELS unit)
# The same closed-form tests at every physics step of the convergence study
# up to the default (test_physics.cpp says how).
formsim_test(test_physics_steps SOURCES test_physics.cpp
             LIBS formsim::physics LABELS convergence)
target_compile_definitions(test_physics_steps PRIVATE FORMSIM_PHYSICS_STEPS)
find_package(mrpt-obs REQUIRED)
formsim_test(test_odometry SOURCES test_odometry.cpp
             LIBS formsim::sensors formsim::physics mrpt::obs LABELS unit)
formsim_test(test_link SOURCES test_link.cpp
             LIBS formsim::sensors formsim::formation LABELS unit robustness)
find_package(ZLIB REQUIRED)
formsim_test(test_world SOURCES test_world.cpp LIBS formsim::world ZLIB::ZLIB
             LABELS unit)
formsim_test(test_laser SOURCES test_laser.cpp
             LIBS formsim::sensors formsim::world LABELS unit)
formsim_test(test_rawlog SOURCES test_rawlog.cpp LIBS formsim::core mrpt::obs
             LABELS e2e)
add_dependencies(test_rawlog formsim)
find_package(octomap REQUIRED)
find_package(mrpt-maps REQUIRED)
find_package(mrpt-io REQUIRED)
find_package(mrpt-opengl REQUIRED)
formsim_test(test_maps SOURCES test_maps.cpp
             LIBS formsim::world formsim::core mrpt::maps mrpt::io mrpt::opengl
                  ${OCTOMAP_LIBRARIES}
             LABELS e2e)
target_include_directories(test_maps SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
add_dependencies(test_maps formsim)

# formsim-sweep: the library (study, stats, CSV) and the app end to end.
formsim_test(test_sweep SOURCES test_sweep.cpp
             LIBS formsim::sweep formsim::config LABELS unit robustness)
target_compile_definitions(test_sweep PRIVATE
  FORMSIM_SWEEP_APP="$<TARGET_FILE:formsim-sweep>")
add_dependencies(test_sweep formsim-sweep)
set(_sweep_mpiexec "")
if(FORMSIM_WITH_MPI)
  set(_sweep_mpiexec "${MPIEXEC_EXECUTABLE}")
endif()
foreach(mode cli resume mpi)
  add_test(NAME sweep_${mode}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_e2e.sh ${mode}
                   $<TARGET_FILE:formsim-sweep> ${PROJECT_SOURCE_DIR}
                   "${_sweep_mpiexec}")
  set_tests_properties(sweep_${mode} PROPERTIES LABELS robustness TIMEOUT 300
                       SKIP_RETURN_CODE 77)
endforeach()
formsim_test(test_robustness SOURCES test_robustness.cpp
             LIBS formsim::sim formsim::config formsim::physics
             LABELS robustness)
formsim_test(test_process SOURCES test_process.cpp LIBS formsim::core
             LABELS unit)
formsim_test(test_control_laws SOURCES test_control_laws.cpp
             LIBS formsim::formation LABELS unit)

# The scenario safety checks (libs/sim checks.cpp), on their own.
formsim_test(test_checks SOURCES test_checks.cpp
             LIBS formsim::sim formsim::sweep formsim::config LABELS unit)

# Scenario checks before the run: the world (start footprints, waypoints),
# keys without effect, dropped followers.
formsim_test(test_worldcheck SOURCES test_worldcheck.cpp
             LIBS formsim::sim formsim::run formsim::config LABELS unit)

# formsim --describe-world and summary.json's "world" block.
formsim_test(test_describe_world SOURCES test_describe_world.cpp
             LIBS formsim::core nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_describe_world formsim)

# Fuzz label: mutated configs, worlds, studies and extreme --set values run
# by the built apps (fork/execv), each bounded in time and memory.
# FORMSIM_FUZZ_CASES caps the cases per test (default 100).
formsim_test(test_fuzz SOURCES test_fuzz.cpp
             LIBS nlohmann_json::nlohmann_json LABELS fuzz)
target_compile_definitions(test_fuzz PRIVATE
  FORMSIM_SWEEP_APP="$<TARGET_FILE:formsim-sweep>")
add_dependencies(test_fuzz formsim formsim-sweep)
formsim_test(test_registry SOURCES test_registry.cpp
             LIBS formsim::run formsim::config LABELS unit)
formsim_test(test_avoidance SOURCES test_avoidance.cpp LIBS formsim::formation LABELS unit)

# Honest exits and files: full / read-only / size-limited disks, signals,
# the non-finite state check, the output directory's own files cleaned.
formsim_test(test_outputs SOURCES test_outputs.cpp
             LIBS formsim::core formsim::sim formsim::physics mrpt::obs
                  nlohmann_json::nlohmann_json
             LABELS e2e)
add_dependencies(test_outputs formsim)
formsim_test(test_observer_thread SOURCES test_observer_thread.cpp
             LIBS formsim::run formsim::core LABELS e2e)
add_dependencies(test_observer_thread formsim)
find_package(ZLIB REQUIRED)
formsim_test(test_figures SOURCES test_figures.cpp
             LIBS formsim::io formsim::core nlohmann_json::nlohmann_json
                  ZLIB::ZLIB
             LABELS e2e)
target_compile_definitions(test_figures PRIVATE
  FORMSIM_COMPARE_APP="$<TARGET_FILE:formsim-compare>")
# giflib decodes formation.gif; libpng reads the PNGs back.
find_path(FORMSIM_GIF_INCLUDE_DIR gif_lib.h REQUIRED)
find_library(FORMSIM_GIF_LIBRARY gif REQUIRED)
find_path(FORMSIM_PNG_INCLUDE_DIR png.h REQUIRED)
find_library(FORMSIM_PNG_LIBRARY png REQUIRED)
target_include_directories(test_figures SYSTEM PRIVATE ${FORMSIM_GIF_INCLUDE_DIR}
                           ${FORMSIM_PNG_INCLUDE_DIR})
target_link_libraries(test_figures PRIVATE ${FORMSIM_GIF_LIBRARY}
                      ${FORMSIM_PNG_LIBRARY})
add_dependencies(test_figures formsim formsim-compare)
formsim_test(test_figure SOURCES test_figure.cpp LIBS formsim::figure formsim::core
             LABELS unit)
target_include_directories(test_figure SYSTEM PRIVATE ${FORMSIM_GIF_INCLUDE_DIR}
                           ${FORMSIM_PNG_INCLUDE_DIR})
target_link_libraries(test_figure PRIVATE ${FORMSIM_GIF_LIBRARY}
                      ${FORMSIM_PNG_LIBRARY})
formsim_test(test_assignment SOURCES test_assignment.cpp
             LIBS formsim::formation LABELS unit)

# Physics-step convergence of the shipped scenarios (tests/convergence.cpp;
# scripts/convergence.sh runs the whole study for docs/benchmarks.md).
add_executable(convergence convergence.cpp)
target_link_libraries(convergence PRIVATE formsim::run formsim::sim)
formsim_warnings(convergence)
# Each shipped scenario at its own step (the 2 ms default; office_wedge
# 1 ms) against its 0.25 ms run. The ones whose trajectories converge in
# the step: within 2 mm and 5 mrad, the same collisions, settle times and
# stuck followers.
foreach(cfg seed_rounded_lyapunov seed_rounded_fl seed_s_lyapunov)
  add_test(NAME convergence_${cfg}
           COMMAND convergence --steps 0.00025,config --check config
                   ${PROJECT_SOURCE_DIR}/config/${cfg}.ini)
endforeach()
# The kinematic ones (1 kHz control; exact arcs): bit-identical at any step.
add_test(NAME convergence_kinematic
         COMMAND convergence --steps 0.00025,0.001 --check 0.001
                 ${PROJECT_SOURCE_DIR}/config/seed_matlab_fl.ini
                 ${PROJECT_SOURCE_DIR}/config/seed_matlab_kanayama.ini
                 ${PROJECT_SOURCE_DIR}/config/seed_matlab_ll.ini
                 ${PROJECT_SOURCE_DIR}/config/seed_matlab_lyapunov.ini)
# The cluttered and navigating ones, and seed_s_fl (its slow third follower
# parts at 99 s), do not converge in the step at all (their runs part at any
# two steps: docs/benchmarks.md, "Physics step"): at their own step, their
# outcomes (collisions, which followers settle and which get stuck) are the
# 0.25 ms run's
# (seed_s_fl: its first 300 s of 900, to keep the label short).
foreach(cfg clutter_random corridor_wedge hexagon_pillars office_nav office_wedge
            seed_s_fl)
  set(extra)
  if(cfg STREQUAL "seed_s_fl")
    set(extra --set scenario.duration_s=300)
  endif()
  add_test(NAME convergence_${cfg}
           COMMAND convergence --steps 0.00025,config --check config
                   --outcomes-only ${extra}
                   ${PROJECT_SOURCE_DIR}/config/${cfg}.ini)
endforeach()
get_property(conv_tests DIRECTORY PROPERTY TESTS)
list(FILTER conv_tests INCLUDE REGEX "^convergence_")
set_tests_properties(${conv_tests} PROPERTIES LABELS convergence TIMEOUT 600)
# formsim --gui and formsim-replay: snapshots under xvfb-run checked against
# the run's trajectories; no display and bad flags (label gui: not in the
# sanitizer run).
find_package(mrpt-img REQUIRED)
formsim_test(test_gui SOURCES test_gui.cpp
             LIBS formsim::core mrpt::img nlohmann_json::nlohmann_json
             LABELS gui)
target_compile_definitions(test_gui PRIVATE
  FORMSIM_REPLAY_APP="$<TARGET_FILE:formsim-replay>")
add_dependencies(test_gui formsim formsim-replay)
find_package(mrpt-gui REQUIRED)
formsim_test(test_viz SOURCES test_viz.cpp
             LIBS formsim::viz formsim::run formsim::config mrpt::gui
             LABELS gui)

# formsim_unit_fuzz_tests: every test executable with the unit or fuzz label
# and the apps they run (their add_dependencies), and nothing else. The
# sanitizer build of scripts/test.sh builds this target only.
get_property(unit_fuzz_tests GLOBAL PROPERTY FORMSIM_UNIT_FUZZ_TESTS)
add_custom_target(formsim_unit_fuzz_tests)
add_dependencies(formsim_unit_fuzz_tests ${unit_fuzz_tests})
formsim_test(test_localization SOURCES test_localization.cpp
             LIBS formsim::localization formsim::sim formsim::run
                  formsim::world mrpt::maps
             LABELS e2e)
formsim_test(test_particle_filter SOURCES test_particle_filter.cpp
             LIBS formsim::localization formsim::world mrpt::maps LABELS unit)
# formsim-compare on hand-made run directories: its columns, escaping and
# input bounds.
formsim_test(test_compare SOURCES test_compare.cpp
             LIBS formsim::core nlohmann_json::nlohmann_json LABELS e2e)
target_compile_definitions(test_compare PRIVATE
  FORMSIM_COMPARE_APP="$<TARGET_FILE:formsim-compare>")
add_dependencies(test_compare formsim-compare)
