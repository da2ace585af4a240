// The formation library on its own: one control step of a follower, as a
// robot's control loop would run it (no simulator, no MRPT needed).
#include <formsim/formation/controller.h>
#include <formsim/formation/estimator.h>
#include <formsim/formation/registry.h>
#include <cmath>
#include <cstdio>

int main() {
  using namespace formsim;
  formation::Slot slot;               // 1.5 m straight behind, d = 0.2 m
  const formation::ParamBook params;  // every component's defaults
  auto est = formation::estimators().make("svsf", params);
  auto ctrl = formation::controllers().make("lyapunov", params);
  const formation::SaturationParams sat;

  formation::LeaderMeasurement z;
  z.stamp_s = 0.0;
  z.state = {{1.0, 0.0, 0.0}, {0.15, 0.0}};  // leader pose and twist
  est->step(0.0, &z);
  // What the law sees: own pose, the leader estimate, the slot.
  formation::ControlInput in;
  in.pose = {-1.0, 0.2, 0.1};  // own odometry pose
  in.cos_th = std::cos(in.pose.theta);
  in.sin_th = std::sin(in.pose.theta);
  in.leader.valid = true;
  in.leader.pose = est->state().pose;
  in.leader.twist = est->state().twist;
  in.leader.cos_th = est->cosHeading();
  in.leader.sin_th = est->sinHeading();
  in.slot = slot;
  in.p_L = slot.p_L();
  formation::updateTrackingError(in);
  const Twist2 u = formation::saturate(ctrl->command(in), sat);
  std::printf("x_e = %.3f m, y_e = %.3f m -> v = %.3f m/s, w = %.3f rad/s\n",
              in.error.x_e, in.error.y_e, u.v, u.w);
  return (u.v > 0.0 && u.v <= sat.max_v_mps) ? 0 : 1;
}
