// formsim nav: the simulated Burger behind MRPT's CRobot2NavInterface, sim
// time on MRPT's clock, and the leader on MRPT's reactive navigator.
#include <gtest/gtest.h>
#include <mrpt/kinematics/CVehicleVelCmd_DiffDriven.h>
#include <mrpt/kinematics/CVehicleVelCmd_Holo.h>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/math/TPose2D.h>
#include <mrpt/math/TTwist2D.h>
#include <mrpt/system/datetime.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "formsim/core/angles.h"
#include "formsim/core/error.h"
#include "formsim/core/rng.h"
#include "formsim/nav/reactive_leader.h"
#include "formsim/nav/sim_clock.h"
#include "formsim/nav/simulated_robot.h"
#include "formsim/physics/kinematic.h"
#include "formsim/sensors/laser.h"
#include "formsim/sensors/odometry.h"
#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"
#include "test_util.h"

using namespace formsim;
using Loc = PoseSource;

TEST(SimClock, StampsAreSimTimeAfterTheEpochAndRoundTrip) {
  for (double t : {0.0, 0.01, 37.41, 3600.0}) {
    EXPECT_NEAR(nav::simSeconds(nav::simStamp(t)), t, 1e-6);
  }
  EXPECT_NE(nav::simStamp(0.0), mrpt::Clock::time_point{});
}

TEST(SimClock, ScopedClockDrivesMrptNowAndRestoresIt) {
  const auto before = mrpt::Clock::getActiveClock();
  {
    nav::ScopedSimClock clock(12.5);
    EXPECT_EQ(mrpt::Clock::getActiveClock(), mrpt::Clock::Simulated);
    EXPECT_NEAR(nav::simSeconds(mrpt::system::now()), 12.5, 1e-6);
    clock.set(13.0);
    EXPECT_NEAR(nav::simSeconds(mrpt::Clock::now()), 13.0, 1e-6);
  }
  EXPECT_EQ(mrpt::Clock::getActiveClock(), before);
}

namespace {
struct Rig {
  physics::KinematicBackend backend;
  sensors::OdometryParams op;
  double t = 0.0;
  std::size_t robot = 0;
  std::unique_ptr<sensors::WheelOdometry> odo;
  Rig() {
    robot = backend.addRobot({1.0, 2.0, 0.5});
    odo = std::make_unique<sensors::WheelOdometry>(op, Pose2{1.0, 2.0, 0.5},
                                                   Rng::stream(1, "odo"));
  }
};
}  // namespace

TEST(SimulatedRobot, ReportsGroundTruthOrOdometryAsItsPose) {
  Rig rig;
  nav::SimulatedRobot gt(rig.backend, rig.robot, rig.odo.get(),
                         Loc::ground_truth, &rig.t);
  nav::SimulatedRobot od(rig.backend, rig.robot, rig.odo.get(), Loc::odometry,
                         &rig.t);
  // Drive 1 s at (0.2, 0.3); the odometry is not updated, so it stays at
  // the start: the two localisations must differ by exactly that.
  rig.backend.setCommand(rig.robot, {0.2, 0.3});
  rig.backend.advance(1.0);
  rig.t = 1.0;
  mrpt::math::TPose2D p, o;
  mrpt::math::TTwist2D v;
  mrpt::system::TTimeStamp ts;
  std::string frame = "map";
  ASSERT_TRUE(gt.getCurrentPoseAndSpeeds(p, v, ts, o, frame));
  const Pose2 truth = rig.backend.pose(rig.robot);
  EXPECT_DOUBLE_EQ(p.x, truth.x);
  EXPECT_DOUBLE_EQ(p.phi, truth.theta);
  EXPECT_DOUBLE_EQ(o.x, 1.0);  // odometry: the start pose
  // Global velocity: v along the heading, w.
  EXPECT_NEAR(v.vx, 0.2 * std::cos(truth.theta), 1e-12);
  EXPECT_NEAR(v.vy, 0.2 * std::sin(truth.theta), 1e-12);
  EXPECT_NEAR(v.omega, 0.3, 1e-12);
  EXPECT_NEAR(nav::simSeconds(ts), 1.0, 1e-6);
  EXPECT_EQ(frame, "map");
  ASSERT_TRUE(od.getCurrentPoseAndSpeeds(p, v, ts, o, frame));
  EXPECT_DOUBLE_EQ(p.x, 1.0);
  EXPECT_DOUBLE_EQ(p.y, 2.0);
}

TEST(SimulatedRobot, ForwardsDiffDriveCommandsAndRejectsOthers) {
  Rig rig;
  nav::SimulatedRobot r(rig.backend, rig.robot, nullptr, Loc::ground_truth,
                        &rig.t);
  mrpt::kinematics::CVehicleVelCmd_DiffDriven dd;
  dd.lin_vel = 0.1;
  dd.ang_vel = -0.4;
  ASSERT_TRUE(r.changeSpeeds(dd));
  EXPECT_DOUBLE_EQ(rig.backend.twist(rig.robot).v, 0.1);
  EXPECT_DOUBLE_EQ(rig.backend.twist(rig.robot).w, -0.4);
  mrpt::kinematics::CVehicleVelCmd_Holo holo;
  EXPECT_FALSE(r.changeSpeeds(holo));  // a Burger cannot strafe
  dd.lin_vel = std::nan("");
  EXPECT_FALSE(r.changeSpeeds(dd));
  EXPECT_DOUBLE_EQ(r.lastCommand().v, 0.1);  // unchanged by rejects
  ASSERT_TRUE(r.stop(true));
  EXPECT_DOUBLE_EQ(rig.backend.twist(rig.robot).v, 0.0);
  ASSERT_TRUE(r.getStopCmd());
  EXPECT_DOUBLE_EQ(r.getStopCmd()->getVelCmdElement(0), 0.0);
}

TEST(SimulatedRobot, SensesTheScanHitsInTheRobotFrame) {
  Rig rig;
  nav::SimulatedRobot r(rig.backend, rig.robot, nullptr, Loc::ground_truth,
                        &rig.t);
  mrpt::maps::CSimplePointsMap pts;
  mrpt::system::TTimeStamp ts;
  EXPECT_FALSE(r.senseObstacles(pts, ts));  // no scan yet
  sensors::LaserParams lp;
  lp.beams = 4;
  lp.fov_rad = 1.5 * kPi;  // beams at -135, -45, 45, 135 deg
  sensors::LaserScan s;
  s.t_s = 2.4;
  s.ranges = {1.0f, 2.0f, 3.5f, 0.5f};
  s.valid = {1, 1, 0, 1};  // the third hit nothing
  r.setScan(&s, &lp);
  ASSERT_TRUE(r.senseObstacles(pts, ts));
  ASSERT_EQ(pts.size(), 3u);
  const double a[] = {-0.75 * kPi, -0.25 * kPi, 0.75 * kPi};
  const double rr[] = {1.0, 2.0, 0.5};
  for (std::size_t i = 0; i < 3; ++i) {
    float x, y, z;
    pts.getPoint(i, x, y, z);
    EXPECT_NEAR(x, lp.mount_x_m + rr[i] * std::cos(a[i]), 1e-6);
    EXPECT_NEAR(y, lp.mount_y_m + rr[i] * std::sin(a[i]), 1e-6);
  }
  EXPECT_NEAR(nav::simSeconds(ts), 2.4, 1e-6);
}

TEST(SimulatedRobot, RecordsEventsAndKeepsNavigationTimeOnTheSimClock) {
  Rig rig;
  nav::SimulatedRobot r(rig.backend, rig.robot, nullptr, Loc::ground_truth,
                        &rig.t);
  rig.t = 3.0;
  r.resetNavigationTimer();
  r.sendNavigationStartEvent();
  rig.t = 5.5;
  EXPECT_DOUBLE_EQ(r.getNavigationTime(), 2.5);
  r.sendWaypointReachedEvent(0, true);
  r.sendWaypointReachedEvent(1, false);
  r.sendWaySeemsBlockedEvent();
  r.sendApparentCollisionEvent();
  ASSERT_EQ(r.events().size(), 5u);
  EXPECT_EQ(r.events()[1].type, nav::NavEvent::Type::waypoint_reached);
  EXPECT_EQ(r.events()[1].waypoint, 0);
  EXPECT_DOUBLE_EQ(r.events()[1].t_s, 5.5);
  EXPECT_EQ(r.count(nav::NavEvent::Type::waypoint_skipped), 1u);
  EXPECT_EQ(r.count(nav::NavEvent::Type::apparent_collision), 1u);
  EXPECT_STREQ(nav::toString(nav::NavEvent::Type::way_seems_blocked),
               "way_seems_blocked");
}

// --------------------------------------------------- the reactive leader --

namespace {
sim::Scenario navScenario() {
  sim::Scenario sc;
  sc.scenario.duration_s = 60.0;
  sc.scenario.followers = {"f"};
  sim::FollowerParams f;
  f.name = "f";
  f.start = {-0.7, 0.0, 0.0};
  f.slot.separation_m = 0.5;
  sc.followers = {f};
  sc.leader.trajectory.driver = nav::kReactiveNavDriver;
  sc.leader.nav.waypoints_m = {2.0, 0.0, 2.0, 2.0, 0.0, 2.0};
  sc.nav_config_path = nav::defaultNavConfigPath();
  return sc;
}
}  // namespace

TEST(ReactiveLeader, ReachesEveryWaypointOnAnOpenFloor) {
  sim::Scenario sc = navScenario();
  sim::Simulation s(sc);
  const sim::Result r = s.run();
  EXPECT_EQ(r.leader.waypoints_total, 3u);
  EXPECT_EQ(r.leader.waypoints_reached, 3u);
  EXPECT_TRUE(r.leader.navigation_finished);
  EXPECT_FALSE(r.leader.navigation_failed);
  // 2 + 2 + 2 m of straight legs, a little more with the turns, and less
  // than twice that.
  EXPECT_GT(r.leader.path_length_m, 5.0);
  EXPECT_LT(r.leader.path_length_m, 9.0);
  // Events: one start before the waypoints are reached in order, one end
  // last.
  ASSERT_FALSE(r.leader.events.empty());
  EXPECT_EQ(r.leader.events.back().type, nav::NavEvent::Type::navigation_end);
  int reached = -1, starts = 0;
  for (const auto& e : r.leader.events) {
    if (e.type == nav::NavEvent::Type::navigation_start) {
      EXPECT_EQ(reached, -1);
      ++starts;
    }
    if (e.type == nav::NavEvent::Type::waypoint_reached) {
      EXPECT_EQ(e.waypoint, reached + 1);
      reached = e.waypoint;
    }
  }
  EXPECT_EQ(starts, 1);
  EXPECT_EQ(reached, 2);
  // The follower keeps its slot once the leader stops.
  EXPECT_LT(r.followers[0].final_error_m, sc.metrics.settle_threshold_m);
}

TEST(ReactiveLeader, SameScenarioNavigatesIdentically) {
  const sim::Scenario sc = navScenario();
  sim::Simulation a(sc), b(sc);
  const sim::Result ra = a.run(), rb = b.run();
  ASSERT_EQ(ra.leader.events.size(), rb.leader.events.size());
  for (std::size_t i = 0; i < ra.leader.events.size(); ++i)
    EXPECT_EQ(ra.leader.events[i].t_s, rb.leader.events[i].t_s);
  EXPECT_EQ(ra.leader.path_length_m, rb.leader.path_length_m);
  EXPECT_EQ(ra.followers[0].rms_error_m, rb.followers[0].rms_error_m);
}

TEST(ReactiveLeader, RejectsAnMrptConfigItCannotUseNamingTheFile) {
  const auto p = formsim::test::scratch("bad_nav.ini");
  std::ofstream(p) << "[CReactiveNavigationSystem]\nPTG_COUNT = 1\n"
                      "PTG0_Type = CPTG_NoSuchThing\n";
  sim::Scenario sc = navScenario();
  sc.nav_config_path = p.string();
  try {
    sim::Simulation s(sc);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos)
        << e.what();
  }
  sc.nav_config_path = "/nonexistent/nav.ini";
  EXPECT_THROW(sim::Simulation{sc}, InputError);
}

TEST(ReactiveLeader, ReportsAnUnreachableWaypoint) {
  // A waypoint inside the office's column (x -9.8..-8.8, y -3..-1.6): MRPT
  // sees no way to it, says so, and ends in its error state; the run goes on.
  sim::Scenario sc = navScenario();
  sc.world_path = std::string(FORMSIM_SOURCE_DIR) + "/worlds/office.ini";
  sc.leader.start = {-7.0, 0.0, 0.0};
  sc.followers[0].start = {-7.7, 0.0, 0.0};
  sc.leader.nav.waypoints_m = {-9.3, -2.3};
  sc.scenario.duration_s = 80.0;
  sim::Simulation s(sc);
  const sim::Result r = s.run();
  EXPECT_EQ(r.leader.waypoints_total, 1u);
  EXPECT_EQ(r.leader.waypoints_reached, 0u);
  EXPECT_TRUE(r.leader.navigation_failed);
  EXPECT_GE(
      nav::countEvents(r.leader.events, nav::NavEvent::Type::way_seems_blocked),
      1u);
  EXPECT_EQ(
      nav::countEvents(r.leader.events, nav::NavEvent::Type::navigation_error),
      1u);
}
