#include "formsim/physics/backend_decorator.h"

#include "formsim/core/error.h"

namespace formsim::physics {

std::size_t BackendDecorator::addRobot(const Pose2&) {
  FORMSIM_CHECK(false, "add robots to the plant before wrapping it");
  return 0;
}

}  // namespace formsim::physics
