find_package(mrpt-obs REQUIRED)
find_package(mrpt-io REQUIRED)
find_package(mrpt-maps REQUIRED)
find_package(mrpt-serialization REQUIRED)
find_package(octomap REQUIRED)
find_package(mrpt-opengl REQUIRED)
find_package(mrpt-img REQUIRED)
find_package(ZLIB REQUIRED)
# libpng writes map.png; linked by absolute path (as cairo and giflib in
# libs/figure), so the exported package needs no find module for it.
find_path(FORMSIM_PNG_INCLUDE_DIR png.h REQUIRED)
find_library(FORMSIM_PNG_LIBRARY png REQUIRED)
formsim_add_library(NAME io
  SOURCES src/output.cpp src/plots.cpp src/figures.cpp src/compare.cpp src/summary.cpp src/rawlog.cpp src/maps.cpp
          src/mrpt_obs.cpp src/scene.cpp src/gz_file.cpp src/png.cpp
  DEPS_PUBLIC formsim::sim nlohmann_json::nlohmann_json
  DEPS_PRIVATE formsim::config formsim::figure formsim::world mrpt::obs
               mrpt::io mrpt::maps mrpt::serialization mrpt::opengl mrpt::img ZLIB::ZLIB ${FORMSIM_PNG_LIBRARY}
               ${OCTOMAP_LIBRARIES})
target_include_directories(formsim_io SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS}
  ${FORMSIM_PNG_INCLUDE_DIR})
if(FORMSIM_SANITIZE)
  # MRPT's opengl objects (CBox, CSetOfLines: inline code of MRPT's headers,
  # compiled here) are over-aligned types that MRPT's own factories allocate
  # misaligned: UBSan's alignment check fires inside MRPT's headers. The
  # rest of UBSan and ASan stay on for this file.
  set_source_files_properties(src/scene.cpp PROPERTIES
    COMPILE_OPTIONS -fno-sanitize=alignment)
endif()
