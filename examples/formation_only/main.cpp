// The formation library on its own: one control step of a follower, as a
// robot's control loop would run it (no simulator, no MRPT needed).
#include <formsim/formation/controller.h>
#include <formsim/formation/estimator.h>
#include <cstdio>

int main() {
  using namespace formsim;
  formation::Slot slot;  // 1.5 m straight behind, d = 0.2 m
  formation::EstimatorParams ep;
  auto est = formation::makeEstimator("svsf", ep);
  formation::ControllerParams cp;
  auto ctrl = formation::makeController("lyapunov", cp);
  formation::SaturationParams sat;

  formation::LeaderMeasurement z;
  z.stamp_s = 0.0;
  z.state = {{1.0, 0.0, 0.0}, {0.15, 0.0}};  // leader pose and twist
  est->step(0.0, &z);
  const Pose2 me{-1.0, 0.2, 0.1};  // own odometry pose
  const auto e =
      formation::trackingError(est->state().pose, est->state().twist, me, slot);
  const Twist2 u = formation::saturate(ctrl->command(e), sat);
  std::printf("x_e = %.3f m, y_e = %.3f m -> v = %.3f m/s, w = %.3f rad/s\n",
              e.x_e, e.y_e, u.v, u.w);
  return (u.v > 0.0 && u.v <= sat.max_v_mps) ? 0 : 1;
}
