# ODE from Debian's libode-dev (double precision). Found by path rather than
# through pkg-config's imported target so that the exported formsim package
# does not need pkg-config at find_package() time.
find_path(ODE_INCLUDE_DIR ode/ode.h REQUIRED)
find_library(ODE_LIBRARY ode REQUIRED)
formsim_add_library(NAME physics
  SOURCES src/kinematic.cpp src/burger.cpp src/ode_backend.cpp
    src/true_wheels.cpp src/backend_decorator.cpp
  DEPS_PUBLIC formsim::core
  DEPS_PRIVATE ${ODE_LIBRARY})
target_include_directories(formsim_physics SYSTEM PRIVATE ${ODE_INCLUDE_DIR})
