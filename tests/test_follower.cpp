// The follower as an MRPT navigation component: FollowerComponent against a
// scripted CRobot2NavInterface (what it asks, what it sends, how it fails)
// and in closed loop on MRPT's own differential-drive simulator.
#include <gtest/gtest.h>
#include <mrpt/kinematics/CVehicleSimul_DiffDriven.h>
#include <mrpt/kinematics/CVehicleVelCmd_DiffDriven.h>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/nav/reactive/CRobot2NavInterface.h>
#include <mrpt/nav/reactive/CRobot2NavInterfaceForSimulator.h>

#include <cmath>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/follower/follower_component.h"
#include "formsim/formation/controller.h"
#include "formsim/formation/registry.h"

using namespace formsim;

namespace {

/// A robot whose answers the test sets, and which records every call.
class ScriptedRobot final : public mrpt::nav::CRobot2NavInterface {
 public:
  mrpt::math::TPose2D pose{0, 0, 0}, odometry{0, 0, 0};
  bool pose_ok = true, speeds_ok = true;
  std::vector<Twist2> sent;
  int pose_calls = 0, stops = 0, emergency_stops = 0;

  bool getCurrentPoseAndSpeeds(mrpt::math::TPose2D& curPose,
                               mrpt::math::TTwist2D& curVel,
                               mrpt::system::TTimeStamp& timestamp,
                               mrpt::math::TPose2D& curOdometry,
                               std::string& frame_id) override {
    (void)frame_id;
    ++pose_calls;
    curPose = pose;
    curOdometry = odometry;
    curVel = {0, 0, 0};
    timestamp = mrpt::Clock::now();
    return pose_ok;
  }
  bool changeSpeeds(const mrpt::kinematics::CVehicleVelCmd& c) override {
    const auto& dd =
        dynamic_cast<const mrpt::kinematics::CVehicleVelCmd_DiffDriven&>(c);
    sent.push_back({dd.lin_vel, dd.ang_vel});
    return speeds_ok;
  }
  bool stop(bool emergency) override {
    ++(emergency ? emergency_stops : stops);
    return true;
  }
  mrpt::kinematics::CVehicleVelCmd::Ptr getEmergencyStopCmd() override {
    return getStopCmd();
  }
  mrpt::kinematics::CVehicleVelCmd::Ptr getStopCmd() override {
    return std::make_shared<mrpt::kinematics::CVehicleVelCmd_DiffDriven>();
  }
  bool senseObstacles(mrpt::maps::CSimplePointsMap&,
                      mrpt::system::TTimeStamp&) override {
    return false;
  }
};

follower::FollowerComponent makeComponent(
    mrpt::nav::CRobot2NavInterface& robot, const follower::FollowerConfig& cfg,
    const std::string& estimator = "raw",
    const std::string& controller = "lyapunov") {
  const formation::ParamBook book;
  follower::CommandFilters filters;
  filters.push_back(formation::commandFilters().make("saturation", book));
  return follower::FollowerComponent(
      robot, cfg, formation::estimators().make(estimator, book),
      formation::controllers().make(controller, book), std::move(filters));
}

formation::LeaderMeasurement leaderAt(double t, Pose2 p, Twist2 u) {
  formation::LeaderMeasurement m;
  m.stamp_s = t;
  m.state.pose = p;
  m.state.twist = u;
  return m;
}

}  // namespace

TEST(FollowerComponent, SendsNothingBeforeTheFirstLeaderMessage) {
  ScriptedRobot robot;
  auto c = makeComponent(robot, {});
  for (int k = 0; k < 5; ++k) {
    const auto st = c.step(0.01 * k, nullptr);
    EXPECT_FALSE(st.estimate_valid);
    EXPECT_FALSE(st.command_sent);
  }
  EXPECT_TRUE(robot.sent.empty());
  EXPECT_EQ(robot.pose_calls, 5);  // it keeps reading its pose
}

TEST(FollowerComponent, SendsTheSaturatedControlLawOfTheSlotError) {
  ScriptedRobot robot;
  robot.pose = {-1.0, 0.4, 0.3};
  follower::FollowerConfig cfg;
  cfg.slot.separation_m = 1.2;
  cfg.slot.bearing_rad = 0.8 * kPi;
  auto c = makeComponent(robot, cfg, "raw", "lyapunov");
  const Pose2 X_WL{0.5, 0.2, -0.2};
  const Twist2 u_L{0.15, 0.1};
  const auto m = leaderAt(0.0, X_WL, u_L);
  const auto st = c.step(0.0, &m);
  ASSERT_TRUE(st.command_sent);
  ASSERT_EQ(robot.sent.size(), 1u);

  // The same law, computed directly.
  const formation::SaturationParams sat;
  const Pose2 X_WF{-1.0, 0.4, 0.3};
  const auto e = formation::trackingError(X_WL, u_L, X_WF, cfg.slot);
  const Twist2 want = formation::saturate(
      formation::lyapunovLaw(e, formation::LyapunovParams{}), sat);
  EXPECT_NEAR(robot.sent[0].v, want.v, 1e-12);
  EXPECT_NEAR(robot.sent[0].w, want.w, 1e-12);
  EXPECT_NEAR(c.lastInput().error.x_e, e.x_e, 1e-12);
  EXPECT_NEAR(c.lastInput().error.y_e, e.y_e, 1e-12);
  // The law's own command is kept beside the filtered one.
  const Twist2 raw = formation::lyapunovLaw(e, formation::LyapunovParams{});
  EXPECT_NEAR(st.law_command.v, raw.v, 1e-12);
  EXPECT_NEAR(st.law_command.w, raw.w, 1e-12);
  // The Burger limits hold.
  EXPECT_LE(std::abs(robot.sent[0].v), sat.max_v_mps + 1e-12);
  EXPECT_LE(std::abs(robot.sent[0].w), sat.max_w_radps + 1e-12);
}

TEST(FollowerComponent, ControlsOnOdometryWhenConfigured) {
  ScriptedRobot robot;
  robot.pose = {5.0, 5.0, 1.0};  // localisation (ignored here)
  follower::FollowerConfig cfg;
  cfg.pose_source = PoseSource::odometry;
  auto c = makeComponent(robot, cfg);
  // Leader at rest at the origin, the slot 1.5 m behind; the follower's
  // offset point (0.2 m ahead) sits on the slot when it is at -1.7.
  robot.odometry = {-1.5 - cfg.slot.offset_m, 0.0, 0.0};
  const auto m = leaderAt(0.0, {0, 0, 0}, {0, 0});
  const auto st = c.step(0.0, &m);
  (void)st;
  EXPECT_NEAR(c.lastInput().pose.x, robot.odometry.x, 1e-15);
  EXPECT_NEAR(c.lastInput().error.norm(), 0.0, 1e-12);
  ASSERT_EQ(robot.sent.size(), 1u);
  EXPECT_NEAR(robot.sent[0].v, 0.0, 1e-12);
  EXPECT_NEAR(robot.sent[0].w, 0.0, 1e-12);
}

TEST(FollowerComponent, EmergencyStopsWhenTheRobotCannotReportItsPose) {
  ScriptedRobot robot;
  auto c = makeComponent(robot, {});
  const auto m = leaderAt(0.0, {1, 0, 0}, {0.1, 0});
  robot.pose_ok = false;
  const auto st = c.step(0.0, &m);
  EXPECT_FALSE(st.robot_ok);
  EXPECT_FALSE(st.command_sent);
  EXPECT_TRUE(robot.sent.empty());
  EXPECT_EQ(robot.emergency_stops, 1);
  EXPECT_EQ(c.robotFailures(), 1u);
  // It recovers as soon as the robot answers again.
  robot.pose_ok = true;
  EXPECT_TRUE(c.step(0.01, nullptr).command_sent);
  robot.speeds_ok = false;
  EXPECT_FALSE(c.step(0.02, nullptr).robot_ok);
  EXPECT_EQ(c.robotFailures(), 2u);
  c.stop();
  EXPECT_EQ(robot.stops, 1);
}

TEST(FollowerComponent, RejectsAMissingEstimatorOrController) {
  ScriptedRobot robot;
  EXPECT_THROW(follower::FollowerComponent(
                   robot, {}, nullptr,
                   formation::controllers().make("lyapunov", {}), {}),
               std::invalid_argument);
}

namespace {
/// A filter that records what it saw and adds a constant.
class AddFilter final : public formation::CommandFilter {
 public:
  AddFilter(double dv, std::vector<double>* seen) : dv_(dv), seen_(seen) {}
  Twist2 filter(const formation::ControlInput& in, const Twist2& u) override {
    seen_->push_back(u.v);
    seen_->push_back(in.t_s);
    return {u.v + dv_, u.w};
  }
  const char* name() const override { return "add"; }

 private:
  double dv_;
  std::vector<double>* seen_;
};
}  // namespace

TEST(FollowerComponent, CommandFiltersRunInOrderOnTheLawsCommand) {
  ScriptedRobot robot;
  robot.pose = {-1.7, 0.0, 0.0};  // on the slot of a leader at rest
  std::vector<double> seen;
  follower::CommandFilters filters;
  filters.push_back(std::make_unique<AddFilter>(0.01, &seen));
  filters.push_back(std::make_unique<AddFilter>(0.02, &seen));
  const formation::ParamBook book;
  follower::FollowerComponent c(
      robot, {}, formation::estimators().make("raw", book),
      formation::controllers().make("lyapunov", book), std::move(filters));
  const auto m = leaderAt(2.0, {0, 0, 0}, {0, 0});
  const auto st = c.step(2.5, &m);
  ASSERT_TRUE(st.command_sent);
  ASSERT_EQ(seen.size(), 4u);
  EXPECT_NEAR(seen[0], 0.0, 1e-12);   // the law's command first
  EXPECT_NEAR(seen[2], 0.01, 1e-12);  // then the first filter's
  EXPECT_EQ(seen[1], 2.5);            // both see the input's time
  EXPECT_NEAR(robot.sent[0].v, 0.03, 1e-12);
  // What the law saw: time, age of the estimate, the estimate.
  const formation::ControlInput& in = c.lastInput();
  EXPECT_EQ(in.t_s, 2.5);
  EXPECT_EQ(in.dt_s, 0.0);  // the first step
  EXPECT_TRUE(in.leader.valid);
  EXPECT_NEAR(in.leader.age_s, 0.5, 1e-12);
  EXPECT_FALSE(in.second.valid);
  c.step(2.6, nullptr);
  EXPECT_NEAR(c.lastInput().dt_s, 0.1, 1e-12);
  EXPECT_NEAR(c.lastInput().leader.age_s, 0.6, 1e-12);
}

TEST(FollowerComponent, TwoLeaderLawGetsBothEstimates) {
  ScriptedRobot robot;
  robot.pose = {-1.0, -1.0, 0.0};
  follower::FollowerConfig cfg;
  cfg.slot.separation_m = 1.5;
  cfg.second_separation_m = 1.2;
  const formation::ParamBook book;
  follower::FollowerComponent c(
      robot, cfg, formation::estimators().make("raw", book),
      formation::controllers().make("separation_separation", book), {},
      formation::estimators().make("raw", book));
  const auto m1 = leaderAt(0.0, {0, 0, 0}, {0.1, 0});
  const auto m2 = leaderAt(0.0, {-1.0, 0.5, 0}, {0.1, 0});
  const auto st = c.step(0.0, {&m1, 1}, {&m2, 1});
  ASSERT_TRUE(st.command_sent);
  EXPECT_TRUE(c.lastInput().second.valid);
  EXPECT_EQ(c.lastInput().second.pose.x, -1.0);
  EXPECT_EQ(c.lastInput().second_separation_m, 1.2);
  EXPECT_NE(robot.sent[0].v, 0.0);
}

/// MRPT's adapter for its simulator leaves obstacle sensing to the user.
class MrptSimRobot final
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

// Closed loop on a robot formsim does not simulate: MRPT's
// CVehicleSimul_DiffDriven behind MRPT's own CRobot2NavInterface adapter.
// The leader drives a known arc; the follower starts off its slot and must
// settle on it with both controllers.
class OnMrptSimulator : public ::testing::TestWithParam<const char*> {};

TEST_P(OnMrptSimulator, FollowerSettlesOnItsSlot) {
  mrpt::kinematics::CVehicleSimul_DiffDriven vehicle;
  vehicle.setDelayModelParams(0.0, 0.0);
  vehicle.setCurrentGTPose({-2.0, 0.8, 0.5});
  MrptSimRobot robot(vehicle);
  follower::FollowerConfig cfg;
  cfg.slot.separation_m = 1.0;
  cfg.slot.bearing_rad = 0.75 * kPi;
  auto c = makeComponent(robot, cfg, "svsf", GetParam());

  const Twist2 u_L{0.12, 0.03};
  const double dt = 0.01;
  double err = 1e9;
  for (int k = 0; k <= 6000; ++k) {
    const double t = k * dt;
    // Leader on a constant-twist arc from the origin (closed form).
    const double th = u_L.w * t, r = u_L.v / u_L.w;
    const Pose2 X_WL{r * std::sin(th), r * (1.0 - std::cos(th)), th};
    const auto m = leaderAt(t, X_WL, u_L);
    const bool send = k % 5 == 0;  // a 20 Hz link
    const auto st = c.step(t, send ? &m : nullptr);
    ASSERT_TRUE(st.robot_ok);
    // Ground-truth slot error of the MRPT vehicle.
    const auto gt = vehicle.getCurrentGTPose();
    err = formation::trackingError(X_WL, u_L, {gt.x, gt.y, gt.phi}, cfg.slot)
              .norm();
    vehicle.simulateOneTimeStep(dt);
  }
  EXPECT_LT(err, 0.01) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Controllers, OnMrptSimulator,
                         ::testing::Values("lyapunov",
                                           "feedback_linearization"));
