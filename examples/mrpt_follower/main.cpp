// A formsim follower on a robot formsim does not simulate.
//
// FollowerComponent only talks to its robot through
// mrpt::nav::CRobot2NavInterface, the interface MRPT's navigators drive
// robots with. Here the robot is MRPT's CVehicleSimul_DiffDriven behind
// MRPT's own adapter; on a real TurtleBot3 Burger it would be the
// CRobot2NavInterface of its driver (odometry or localisation in,
// CVehicleVelCmd_DiffDriven out), and the leader messages would come from
// the radio instead of the loop below.
//
// The leader drives a circle of 4 m radius; the follower starts 2 m away
// and takes its slot 1 m behind and to the left, with the Lyapunov law and
// the SVSF on a 10 Hz leader broadcast with 2 cm of noise. Prints the slot
// error every 10 s; exits 1 unless it ends under 3 cm.
#include <mrpt/kinematics/CVehicleSimul_DiffDriven.h>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/nav/reactive/CRobot2NavInterfaceForSimulator.h>

#include <cmath>
#include <cstdio>
#include <random>

#include <formsim/follower/follower_component.h>
#include <formsim/formation/registry.h>

namespace {

/// MRPT's adapter for its simulator leaves obstacle sensing to the user;
/// the follower does not need obstacles.
class Vehicle final
    : public mrpt::nav::CRobot2NavInterfaceForSimulator_DiffDriven {
 public:
  using CRobot2NavInterfaceForSimulator_DiffDriven::
      CRobot2NavInterfaceForSimulator_DiffDriven;
  bool senseObstacles(mrpt::maps::CSimplePointsMap& obstacles,
                      mrpt::system::TTimeStamp& timestamp) override {
    obstacles.clear();
    timestamp = mrpt::Clock::now();
    return true;
  }
};

}  // namespace

int main() {
  using namespace formsim;
  mrpt::kinematics::CVehicleSimul_DiffDriven sim;
  sim.setDelayModelParams(0.0, 0.0);
  sim.setCurrentGTPose({-1.0, -1.5, 0.3});
  Vehicle robot(sim);

  follower::FollowerConfig cfg;
  cfg.slot.separation_m = 1.0;
  cfg.slot.bearing_rad = 0.75 * kPi;  // behind, to the left
  // Components by name from formsim's registries, with their default
  // parameters (a ParamBook); the Burger limits as the one command filter.
  const formation::ParamBook params;
  follower::CommandFilters filters;
  filters.push_back(formation::commandFilters().make("saturation", params));
  follower::FollowerComponent follower(
      robot, cfg, formation::estimators().make("svsf", params),
      formation::controllers().make("lyapunov", params), std::move(filters));

  const double v_L = 0.15, w_L = v_L / 4.0, dt = 0.01;
  std::mt19937 gen(7);
  std::normal_distribution<double> noise(0.0, 0.02);
  double err = 0.0;
  for (int k = 0; k <= 12000; ++k) {
    const double t = k * dt;
    // The leader's true state on its circle.
    const double th = w_L * t, r = v_L / w_L;
    const Pose2 X_WL{r * std::sin(th), r * (1.0 - std::cos(th)), th};
    formation::LeaderMeasurement msg;
    msg.stamp_s = t;
    msg.state.pose = {X_WL.x + noise(gen), X_WL.y + noise(gen), X_WL.theta};
    msg.state.twist = {v_L, w_L};
    const bool received = k % 10 == 0;  // 10 Hz
    const follower::FollowerStep st =
        follower.step(t, received ? &msg : nullptr);
    if (!st.robot_ok) std::fprintf(stderr, "robot call failed at %.2f s\n", t);

    const mrpt::math::TPose2D gt = sim.getCurrentGTPose();
    err = formation::trackingError(X_WL, {v_L, w_L}, {gt.x, gt.y, gt.phi},
                                   cfg.slot)
              .norm();
    if (k % 1000 == 0)
      std::printf(
          "t = %5.1f s  slot error %.4f m  cmd v %.3f m/s w %.3f "
          "rad/s\n",
          t, err, st.command.v, st.command.w);
    sim.simulateOneTimeStep(dt);
  }
  follower.stop();
  std::printf("final slot error %.4f m\n", err);
  return err < 0.03 ? 0 : 1;
}
