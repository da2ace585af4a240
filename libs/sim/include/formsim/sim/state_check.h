// formsim sim: the per-tick check that every robot's state is finite.
//
// Simulation::run checks the ground-truth snapshot it takes once per tick:
// a non-finite pose or twist (a blown-up physics step, an overflowing
// command) stops the run there, with Result::stopped naming the robot and
// the sim time, instead of filling every output with NaN or inf.
#pragma once

#include <cmath>
#include <cstddef>
#include <optional>

#include "formsim/physics/backend.h"

namespace formsim::sim {

/// The first robot (index) whose pose or twist is not finite, if any.
inline std::optional<std::size_t> firstNonFinite(
    const physics::GroundTruth& gt) {
  for (std::size_t i = 0; i < gt.pose.size(); ++i) {
    const Pose2& p = gt.pose[i];
    const Twist2& u = gt.twist[i];
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta) &&
          std::isfinite(u.v) && std::isfinite(u.w)))
      return i;
  }
  return std::nullopt;
}

}  // namespace formsim::sim
