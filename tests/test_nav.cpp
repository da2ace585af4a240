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
/// Bound on the leader's weave on a straight empty road [m] (measured:
/// docs/navigation.md).
constexpr double kStraightRoadLateralBound_m = 0.05;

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
  sc.localization.method = "odometry";  // what is tested is the reporting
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

// ------------------------------------- navigation that reports the truth --

namespace {
/// The office scenario with a first waypoint inside the column (x
/// -9.8..-8.8, y -3..-1.6) and a reachable second one.
sim::Scenario columnScenario(bool skip) {
  sim::Scenario sc = navScenario();
  sc.world_path = std::string(FORMSIM_SOURCE_DIR) + "/worlds/office.ini";
  sc.leader.start = {-7.0, 0.0, 0.0};
  sc.followers[0].start = {-7.7, 0.0, 0.0};
  sc.leader.nav.waypoints_m = {-9.3, -2.3, -4.0, 0.0};
  sc.leader.nav.skip_unreachable = skip;
  sc.scenario.duration_s = 120.0;
  // The kinematic backend lets a robot into an obstacle: on drifting
  // odometry the leader can end up inside the column, where MRPT sees only
  // "apparent collisions". What is tested here is the reporting.
  sc.odometry.noise_model = "none";
  sc.odometry.heading = "wheels";
  sc.localization.method = "odometry";
  return sc;
}

/// Records the leader's ground-truth poses.
struct LeaderTrack final : sim::Observer {
  std::vector<Pose2> poses;
  void onTick(const sim::TickView& t) override {
    poses.push_back((*t.poses)[0]);
  }
};

/// A walled world of type = empty, `w` x `h` m centred on the origin.
std::string emptyWorld(const std::string& name, double w, double h) {
  const auto p = formsim::test::scratch(name + ".ini");
  std::ofstream(p) << "[world]\ntype = empty\nwidth_m = " << w
                   << "\nheight_m = " << h
                   << "\nresolution_m = 0.05\nwall_height_m = 0.5\n"
                      "border_walls = true\n";
  return p.string();
}

/// A 60 m x 60 m map (ROS map_saver format, 0.1 m cells) with boxes beside
/// the legs of bigWorldLegs(), walled.
std::string bigWorld() {
  const auto dir = formsim::test::scratch("big60");
  std::filesystem::create_directories(dir);
  const int n = 600;
  std::vector<unsigned char> img(static_cast<std::size_t>(n) * n, 254);
  // Boxes [x0, x1] x [y0, y1] in W (origin -30, -30): near the legs, never
  // on them.
  const double boxes[][4] = {{-15, -13, -23.5, -22}, {-5, -3, -28, -26.6},
                             {1.5, 3, -15, -13},     {-2.5, -1.2, -8, -6},
                             {4, 6, 6.5, 8},         {12, 14, 10, 12},
                             {-20, -10, 5, 6},       {15, 25, -10, -9}};
  for (const auto& b : boxes)
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) {
        const double x = -30 + (c + 0.5) * 0.1, y = 30 - (r + 0.5) * 0.1;
        if (x >= b[0] && x <= b[1] && y >= b[2] && y <= b[3])
          img[static_cast<std::size_t>(r) * n + c] = 0;
      }
  {
    std::ofstream f(dir / "big60.pgm", std::ios::binary);
    f << "P5\n" << n << " " << n << "\n255\n";
    f.write(reinterpret_cast<const char*>(img.data()),
            static_cast<std::streamsize>(img.size()));
  }
  std::ofstream(dir / "big60.yaml")
      << "image: big60.pgm\nresolution: 0.1\norigin: [-30.0, -30.0, 0.0]\n"
         "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  std::ofstream(dir / "big60.ini")
      << "[world]\ntype = ros_yaml\nfile = big60.yaml\n"
         "occupied_threshold = 0.5\nwall_height_m = 0.5\nborder_walls = true\n";
  return (dir / "big60.ini").string();
}

/// Legs of 25 m, 25 m and 28.3 m across bigWorld().
sim::Scenario bigWorldScenario() {
  sim::Scenario sc = navScenario();
  sc.world_path = bigWorld();
  sc.leader.start = {-25.0, -25.0, 0.0};
  sc.followers[0].start = {-25.7, -25.0, 0.0};
  sc.leader.nav.waypoints_m = {0.0, -25.0, 0.0, 0.0, 20.0, 20.0};
  sc.leader.nav.tolerance_m = 0.3;
  sc.scenario.duration_s = 480.0;
  return sc;
}

/// Largest |lateral deviation| of `track` from the line y = y0 [m].
double maxLateral(const std::vector<Pose2>& track, double y0) {
  double worst = 0.0;
  for (const auto& p : track) worst = std::max(worst, std::abs(p.y - y0));
  return worst;
}
}  // namespace

TEST(ReactiveLeader, UnreachableWaypointFailsTheNavigationWithItsReason) {
  const sim::Scenario sc = columnScenario(/*skip=*/false);
  sim::Simulation s(sc);
  const sim::Result r = s.run();
  EXPECT_EQ(r.leader.waypoints_total, 2u);
  EXPECT_EQ(r.leader.waypoints_reached, 0u);
  EXPECT_EQ(r.leader.waypoints_skipped, 0u);
  EXPECT_TRUE(r.leader.navigation_failed);
  EXPECT_TRUE(r.leader.navigation_finished);
  EXPECT_NE(r.leader.navigation_failure.find("waypoint 0 (-9.3 -2.3)"),
            std::string::npos)
      << r.leader.navigation_failure;
  // Every event names the waypoint it is about (none says -1 but the
  // start): the error is about waypoint 0, the later one is never tried.
  for (const auto& e : r.leader.events) {
    if (e.type != nav::NavEvent::Type::navigation_start) {
      EXPECT_EQ(e.waypoint, 0) << nav::toString(e.type) << " at " << e.t_s;
    }
  }
  EXPECT_EQ(
      nav::countEvents(r.leader.events, nav::NavEvent::Type::navigation_error),
      1u);
}

TEST(ReactiveLeader, UnreachableWaypointIsSkippedWhenAllowed) {
  const sim::Scenario sc = columnScenario(/*skip=*/true);
  sim::Simulation s(sc);
  const sim::Result r = s.run();
  EXPECT_FALSE(r.leader.navigation_failed) << r.leader.navigation_failure;
  EXPECT_TRUE(r.leader.navigation_finished);
  EXPECT_EQ(r.leader.waypoints_reached, 1u);
  EXPECT_EQ(r.leader.waypoints_skipped, 1u);
  ASSERT_FALSE(r.leader.events.empty());
  EXPECT_EQ(r.leader.events.back().type, nav::NavEvent::Type::navigation_end);
  std::size_t skipped0 = 0, reached1 = 0;
  for (const auto& e : r.leader.events) {
    skipped0 +=
        e.type == nav::NavEvent::Type::waypoint_skipped && e.waypoint == 0;
    reached1 +=
        e.type == nav::NavEvent::Type::waypoint_reached && e.waypoint == 1;
  }
  EXPECT_EQ(skipped0, 1u);
  EXPECT_EQ(reached1, 1u);
}

TEST(ReactiveLeader, WaypointNotReachedInTimeIsReportedAndFails) {
  // A 4 m leg at <= 0.2 m/s cannot be driven in 8 s.
  sim::Scenario sc = navScenario();
  sc.leader.nav.waypoints_m = {4.0, 0.0, 4.0, 2.0};
  sc.leader.nav.waypoint_timeout_s = 8.0;
  sc.scenario.duration_s = 20.0;
  sim::Simulation s(sc);
  const sim::Result r = s.run();
  EXPECT_TRUE(r.leader.navigation_failed);
  EXPECT_EQ(r.leader.waypoints_reached, 0u);
  EXPECT_NE(r.leader.navigation_failure.find("not reached within 8 s"),
            std::string::npos)
      << r.leader.navigation_failure;
  ASSERT_EQ(
      nav::countEvents(r.leader.events, nav::NavEvent::Type::waypoint_timeout),
      1u);
  for (const auto& e : r.leader.events)
    if (e.type == nav::NavEvent::Type::waypoint_timeout) {
      EXPECT_EQ(e.waypoint, 0);
      EXPECT_NEAR(e.t_s, 8.1, 0.11);
    }
  // It stopped where it gave up.
  EXPECT_LT(r.leader.path_length_m, 8.2 * 0.2);
}

TEST(ReactiveLeader, LegsOf25mAcrossA60mWorldAreReached) {
  sim::Scenario sc = bigWorldScenario();
  sim::Simulation s(sc);
  const sim::Result r = s.run();
  EXPECT_FALSE(r.leader.navigation_failed) << r.leader.navigation_failure;
  EXPECT_EQ(r.leader.waypoints_reached, 3u);
  std::printf("60 m world: %zu of 3 reached, %.2f m driven, done at %.1f s\n",
              r.leader.waypoints_reached, r.leader.path_length_m,
              r.leader.events.empty() ? 0.0 : r.leader.events.back().t_s);
  // 25 + 25 + 28.3 = 78.3 m of straight lines.
  EXPECT_LT(r.leader.path_length_m, 78.3 * 1.05);
}

TEST(ReactiveLeader, AnUnsplit25mLegIsWhatFailsInMrpt) {
  // The cause the splitting works around, kept measured: MRPT's PTGs reach
  // 3.5 m (refDistance); a 25 m target makes the navigator circle until
  // its "not approaching" alarm.
  sim::Scenario sc = bigWorldScenario();
  sc.leader.nav.max_leg_m = 0.0;
  sc.scenario.duration_s = 60.0;
  sim::Simulation s(sc);
  LeaderTrack track;
  s.addObserver(&track);
  const sim::Result r = s.run();
  EXPECT_EQ(r.leader.waypoints_reached, 0u);
  // It drove, but circled near its start instead of closing in: a
  // straight drive would end 25 - 0.2 * 60 = 13 m from the target.
  const Pose2& end = track.poses.back();
  EXPECT_GT(r.leader.path_length_m, 5.0);
  EXPECT_GT(std::hypot(end.x - 0.0, end.y + 25.0), 20.0);
}

TEST(ReactiveLeader, DrivesStraightOnAnEmptyRoad) {
  // A 15 m leg along y = 0 on a 10 m wide empty road. Before legs were
  // split (nav_max_leg_m = 0) the leader wove up to 3.3 m off the line.
  sim::Scenario sc = navScenario();
  sc.world_path = emptyWorld("road", 30.0, 10.0);
  sc.leader.start = {-10.0, 0.0, 0.0};
  sc.followers[0].start = {-10.7, 0.0, 0.0};
  sc.leader.nav.waypoints_m = {5.0, 0.0};
  sc.scenario.duration_s = 90.0;
  // The navigator's weave alone: on noise-free odometry (with the default
  // drift the leader follows its odometry's curve; docs/navigation.md).
  sc.odometry.noise_model = "none";
  for (double leg : {0.0, 2.0}) {
    sc.leader.nav.max_leg_m = leg;
    sim::Simulation s(sc);
    LeaderTrack track;
    s.addObserver(&track);
    const sim::Result r = s.run();
    if (leg > 0.0) {
      EXPECT_EQ(r.leader.waypoints_reached, 1u);
    }
    const double lat = maxLateral(track.poses, 0.0);
    std::printf("max_leg_m %.1f: max lateral deviation %.4f m over %.2f m\n",
                leg, lat, r.leader.path_length_m);
    if (leg > 0.0)
      EXPECT_LT(lat, kStraightRoadLateralBound_m);
    else
      EXPECT_GT(lat, 1.0);  // the weave the splitting removes
  }
}

// ------------------------------------------------------ the path driver --

TEST(PathDriver, ParsesSegmentsAndNamesTheBadOne) {
  const auto s = nav::parsePath("line 2.0; arc 0.5 1.5708; turn -1.5708;");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].kind, nav::PathSegment::Kind::line);
  EXPECT_DOUBLE_EQ(s[0].length_m, 2.0);
  EXPECT_EQ(s[1].kind, nav::PathSegment::Kind::arc);
  EXPECT_DOUBLE_EQ(s[1].radius_m, 0.5);
  EXPECT_DOUBLE_EQ(s[1].angle_rad, 1.5708);
  EXPECT_EQ(s[2].kind, nav::PathSegment::Kind::turn);
  EXPECT_DOUBLE_EQ(s[2].angle_rad, -1.5708);
  const auto message = [](const std::string& text) {
    try {
      nav::parsePath(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message("line 1; arc 0.5").find("segment 2 'arc 0.5'"),
            std::string::npos)
      << message("line 1; arc 0.5");
  EXPECT_NE(message("line 1; line 2; spin 3").find("segment 3"),
            std::string::npos);
  EXPECT_NE(message("line x").find("'x' is not a finite number"),
            std::string::npos);
  EXPECT_NE(message("line 1;; turn 1").find("segment 2 is empty"),
            std::string::npos);
  EXPECT_NE(message("arc -1 1").find("radius R > 0"), std::string::npos);
  EXPECT_NE(message("").find("no segment"), std::string::npos);
}

TEST(PathDriver, TwistsAndDurationFollowTheSegments) {
  nav::TrajectoryParams p;
  p.driver = nav::kPathDriver;
  p.path = "line 1.0; arc 0.5 -1.0; turn 2.0; line -0.3";
  p.path_v_mps = 0.2;
  p.path_w_radps = 0.25;  // the arc: v = min(0.2, 0.25 * 0.5) = 0.125
  // 5 s + 0.5 / 0.125 = 4 s + 8 s + 1.5 s
  EXPECT_NEAR(nav::pathDuration(p), 18.5, 1e-12);
  const auto at = [&](double t) { return nav::trajectoryTwist(p, t); };
  EXPECT_EQ(at(2.0).v, 0.2);
  EXPECT_EQ(at(2.0).w, 0.0);
  EXPECT_NEAR(at(7.0).v, 0.125, 1e-12);
  EXPECT_NEAR(at(7.0).w, -0.25, 1e-12);
  EXPECT_EQ(at(12.0).v, 0.0);
  EXPECT_EQ(at(12.0).w, 0.25);
  EXPECT_EQ(at(18.0).v, -0.2);
  EXPECT_EQ(at(19.0).v, 0.0);  // done: it stands still
  EXPECT_EQ(at(19.0).w, 0.0);
}

TEST(PathDriver, StraightThenQuarterTurnEndsAtTheClosedFormPose) {
  // 2 m at 0.2 m/s (10 s), then +90 deg in place at pi/4 rad/s (2 s), on
  // the kinematic backend: from (1, 2, 0.5) the end pose is the start
  // moved 2 m along its heading, turned by pi/2.
  sim::Scenario sc;
  sc.scenario.duration_s = 15.0;
  sc.scenario.followers = {"f"};
  sim::FollowerParams f;
  f.name = "f";
  f.start = {0.3, 2.0, 0.5};
  sc.followers = {f};
  sc.leader.start = {1.0, 2.0, 0.5};
  sc.leader.trajectory.driver = nav::kPathDriver;
  sc.leader.trajectory.path = "line 2.0; turn 1.5707963267948966";
  sc.leader.trajectory.path_v_mps = 0.2;
  sc.leader.trajectory.path_w_radps = kPi / 4.0;
  sc.odometry.noise_model = "none";  // the nominal wheels
  sim::Simulation s(sc);
  LeaderTrack track;
  s.addObserver(&track);
  const sim::Result r = s.run();
  const Pose2& end = track.poses.back();
  EXPECT_NEAR(end.x, 1.0 + 2.0 * std::cos(0.5), 1e-6);
  EXPECT_NEAR(end.y, 2.0 + 2.0 * std::sin(0.5), 1e-6);
  EXPECT_NEAR(wrapToPi(end.theta - (0.5 + kPi / 2.0)), 0.0, 1e-6);
  EXPECT_NEAR(r.leader.path_length_m, 2.0, 1e-6);
}

TEST(ReactiveLeader, StreamsEventsAsTheyHappenWithRepeatsCollapsed) {
  // A waypoint in the corridor's south wall: MRPT says it cannot get
  // closer, again and again, until it gives up.
  sim::Scenario sc = columnScenario(/*skip=*/false);
  sc.leader.nav.waypoints_m = {-5.0, -1.5, -4.0, 0.0};
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  nav::streamEventsTo(f);
  sim::Result r;
  {
    sim::Simulation s(sc);
    r = s.run();
  }
  nav::streamEventsTo(nullptr);
  std::rewind(f);
  std::vector<std::string> lines;
  char buf[512];
  while (std::fgets(buf, sizeof buf, f)) lines.emplace_back(buf);
  std::fclose(f);
  const std::size_t blocked = nav::countEvents(
      r.leader.events,
      nav::NavEvent::Type::cannot_get_closer_to_blocked_target);
  ASSERT_GT(blocked, 10u);
  EXPECT_TRUE(r.leader.navigation_failed);
  // One line for the first, one with the count of the rest.
  std::size_t blocked_lines = 0, with_count = 0;
  for (const auto& l : lines) {
    EXPECT_EQ(l.rfind("[", 0), 0u) << l;
    EXPECT_NE(l.find("] leader: "), std::string::npos) << l;
    if (l.find("cannot_get_closer_to_blocked_target (waypoint 0 of 2") !=
        std::string::npos) {
      ++blocked_lines;
      if (l.find("(repeated " + std::to_string(blocked - 1) + " more times") !=
          std::string::npos)
        ++with_count;
    }
  }
  EXPECT_EQ(blocked_lines, 2u);
  EXPECT_EQ(with_count, 1u);
  EXPECT_LT(lines.size(), 20u);
}
