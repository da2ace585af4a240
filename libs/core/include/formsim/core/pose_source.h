// formsim core: where a robot's own pose for control comes from.
#pragma once

#include <string>

namespace formsim {

/// The pose a robot controls (or navigates) on. One name everywhere: the
/// .ini key `pose_source`, the follower component, the robot adapter.
enum class PoseSource {
  /// Its localisation: CRobot2NavInterface's curPose; in the simulator a
  /// perfect localiser, i.e. ground truth (.ini: ground_truth).
  ground_truth,
  /// Its wheel odometry: curOdometry (drifts, locally smooth).
  odometry,
};

/// The .ini spelling: "ground_truth" or "odometry".
inline const char* toString(PoseSource s) {
  return s == PoseSource::odometry ? "odometry" : "ground_truth";
}
/// From the .ini spelling (validated by the loader's choice list).
inline PoseSource poseSourceFrom(const std::string& s) {
  return s == "odometry" ? PoseSource::odometry : PoseSource::ground_truth;
}

}  // namespace formsim
