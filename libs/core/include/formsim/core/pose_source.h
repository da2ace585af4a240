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
  /// Its estimate of its pose, its localization (a particle filter, its
  /// odometry or ground truth): curPose, which the simulated robot sets
  /// from the robot's localization.
  estimate,
};

/// The .ini spelling: "ground_truth", "odometry" or "estimate".
inline const char* toString(PoseSource s) {
  switch (s) {
    case PoseSource::odometry:
      return "odometry";
    case PoseSource::estimate:
      return "estimate";
    case PoseSource::ground_truth:
      break;
  }
  return "ground_truth";
}
/// From the .ini spelling (validated by the loader's choice list).
inline PoseSource poseSourceFrom(const std::string& s) {
  if (s == "odometry") return PoseSource::odometry;
  if (s == "estimate") return PoseSource::estimate;
  return PoseSource::ground_truth;
}

}  // namespace formsim
