# Occupancy worlds: empty arenas, images + ini, MRPT .gridmap(.gz), ROS
# map_server yaml. MRPT grid types appear in the public API (grid()), so
# mrpt::maps is a public dependency; the rest stays private.
find_package(mrpt-maps REQUIRED)
find_package(mrpt-img REQUIRED)
find_package(mrpt-io REQUIRED)
find_package(mrpt-serialization REQUIRED)
find_package(mrpt-containers REQUIRED)
find_package(ZLIB REQUIRED)
formsim_add_library(NAME world
  SOURCES src/world.cpp src/loaders.cpp src/geometry.cpp
  DEPS_PUBLIC formsim::core mrpt::maps
  DEPS_PRIVATE formsim::config mrpt::img mrpt::io mrpt::serialization
               mrpt::containers ZLIB::ZLIB)
