// Localization: MRPT's particle filter on the map (libs/localization) and
// what the simulation makes of it (truth beside belief). The acceptance
// runs are on the campus floor (worlds/campus.ini, 64 x 64 m, corridors,
// rooms, 2-4 m passages) and on the shipped office world, with a Burger's
// default odometry (true wheels off the nominal ones, heading from the
// gyro): tests/data/campus_leader.ini and config/campus_column.ini.
#include <gtest/gtest.h>
#include <mrpt/maps/COccupancyGridMap2D.h>

#include <cmath>
#include <string>
#include <vector>

#include "formsim/core/error.h"
#include "formsim/localization/particle_filter.h"
#include "formsim/run/run.h"
#include "formsim/sensors/laser.h"
#include "formsim/sim/simulation.h"
#include "formsim/world/world.h"

using namespace formsim;

namespace {

std::string data(const std::string& name) {
  return std::string(FORMSIM_SOURCE_DIR) + "/tests/data/" + name;
}
std::string shipped(const std::string& name) {
  return std::string(FORMSIM_SOURCE_DIR) + "/config/" + name;
}

/// Every robot's truth and estimate, every 10th tick.
struct Judge final : sim::Observer {
  std::vector<std::vector<Pose2>> truth, belief;
  std::vector<double> t;
  std::size_t ticks = 0;
  void onTick(const sim::TickView& v) override {
    if (ticks++ % 10 != 0) return;
    t.push_back(v.t_s);
    truth.push_back(*v.poses);
    belief.push_back(*v.estimates);
  }
};

sim::Result runConfig(const std::string& path,
                      const std::vector<std::string>& sets,
                      std::int64_t seed = 1, sim::Observer* obs = nullptr) {
  const run::RunConfig cfg = run::loadRunConfig(path, sets, &seed);
  sim::Simulation s(cfg.scenario);
  if (obs) s.addObserver(obs);
  return s.run();
}

const sim::LocalizationResult* locOf(const sim::Result& r,
                                     const std::string& robot) {
  for (const auto& l : r.localization)
    if (l.robot == robot) return &l;
  return nullptr;
}

}  // namespace

// ------------------------------------------- acceptance: the campus floor

// The leader alone over 65 m of corridors, rooms and a 2 m passage on its
// drifting odometry: without a localizer it misses a door (measured: 4 of
// 7 waypoints, 1.4 m off by the end of corridor C3); with the particle
// filter, RMS <= 5 cm, max <= 15 cm, every waypoint truly reached.
TEST(CampusLocalization, LeaderRouteIsTrulyDriven) {
  const sim::Result r = runConfig(data("campus_leader.ini"), {});
  const auto* l = locOf(r, "leader");
  ASSERT_NE(l, nullptr);
  EXPECT_EQ(l->method, "pf");
  std::printf(
      "leader: rms %.4f m, max %.4f m, heading rms %.4f rad, mean "
      "%.0f particles over %zu updates\n",
      l->rms_m, l->max_m, l->rms_heading_rad, l->mean_particles, l->updates);
  EXPECT_LE(l->rms_m, 0.05);
  EXPECT_LE(l->max_m, 0.15);
  EXPECT_EQ(l->lost, 0u);
  EXPECT_GE(r.leader.path_length_m, 60.0);
  EXPECT_TRUE(r.leader.navigation_finished);
  EXPECT_FALSE(r.leader.navigation_failed) << r.leader.navigation_failure;
  EXPECT_EQ(r.leader.waypoints_reached_truth, r.leader.waypoints_total);
  EXPECT_EQ(r.leader.waypoints_total, 7u);
}

TEST(CampusLocalization, OdometryAloneDoesNotMakeIt) {
  const sim::Result r =
      runConfig(data("campus_leader.ini"), {"leader.localization=odometry"});
  const auto* l = locOf(r, "leader");
  ASSERT_NE(l, nullptr);
  EXPECT_EQ(l->method, "odometry");
  // It drifts beyond the lost threshold and says so.
  EXPECT_GT(l->max_m, 0.3);
  EXPECT_GE(l->lost, 1u);
  EXPECT_LT(r.leader.waypoints_reached_truth, r.leader.waypoints_total);
}

TEST(CampusLocalization, ThreeCbfFollowersKeepTheColumnThroughEveryDoor) {
  const sim::Result r = runConfig(shipped("campus_column.ini"), {});
  EXPECT_EQ(r.collisions, 0u);
  EXPECT_EQ(r.leader.waypoints_reached_truth, r.leader.waypoints_total);
  ASSERT_EQ(r.followers.size(), 3u);
  for (const auto& f : r.followers) {
    std::printf("%s: final %.4f m, rms %.4f m\n", f.name.c_str(),
                f.final_error_m, f.rms_error_m);
    EXPECT_LE(f.final_error_m, 0.10) << f.name;
    EXPECT_EQ(f.collisions, 0u) << f.name;
  }
  for (const auto& l : r.localization) {
    EXPECT_EQ(l.method, "pf") << l.robot;
    EXPECT_EQ(l.lost, 0u) << l.robot;
  }
}

// 20 seeds (each its own wheels, gyro, scans and particles): never lost.
class CampusSeeds : public ::testing::TestWithParam<int> {};
TEST_P(CampusSeeds, LocalizationIsNeverLost) {
  for (int k = 0; k < 10; ++k) {
    const std::int64_t seed = GetParam() * 10 + k + 1;
    const sim::Result r = runConfig(data("campus_leader.ini"), {}, seed);
    const auto* l = locOf(r, "leader");
    ASSERT_NE(l, nullptr);
    EXPECT_EQ(l->lost, 0u) << "seed " << seed;
    EXPECT_LE(l->max_m, 0.15) << "seed " << seed;
    EXPECT_EQ(r.leader.waypoints_reached_truth, r.leader.waypoints_total)
        << "seed " << seed;
  }
}
INSTANTIATE_TEST_SUITE_P(Seeds1To20, CampusSeeds, ::testing::Values(0, 1));

// A wrong initial guess: the filter converges, or the run says the robot
// is lost; at no tick is the estimate farther than lost_error_m from the
// truth outside a lost spell the events report.
TEST(CampusLocalization, AWrongGuessConvergesOrIsReportedNeverSilentlyWrong) {
  struct Guess {
    double dx, dy, dth;
  };
  for (const Guess g : {Guess{0.5, 0.0, 0.0}, Guess{0.0, -0.5, 0.0},
                        Guess{0.35, 0.35, 0.1}, Guess{1.5, 0.0, 0.0}}) {
    Judge j;
    const std::vector<std::string> sets{
        "localization.initial_error_x_m=" + std::to_string(g.dx),
        "localization.initial_error_y_m=" + std::to_string(g.dy),
        "localization.initial_error_theta_rad=" + std::to_string(g.dth),
        "scenario.duration_s=60"};
    const sim::Result r = runConfig(data("campus_leader.ini"), sets, 1, &j);
    const auto* l = locOf(r, "leader");
    ASSERT_NE(l, nullptr);
    const double lost_error = 0.30;  // [localization] lost_error_m default
    bool converged = true;
    for (std::size_t k = 0; k < j.t.size(); ++k) {
      const Pose2& a = j.truth[k][0];
      const Pose2& b = j.belief[k][0];
      const double e = std::hypot(a.x - b.x, a.y - b.y);
      if (j.t[k] > 10.0 && e > 0.05) converged = false;
      if (e <= lost_error) continue;
      // Beyond the threshold: a lost event at or before this tick, not
      // recovered since.
      bool lost = false;
      for (const auto& ev : r.localization_events)
        if (ev.robot == "leader" && ev.t_s <= j.t[k] + 1e-9) lost = ev.lost;
      EXPECT_TRUE(lost) << "silently " << e << " m off at t = " << j.t[k]
                        << " (guess off by " << g.dx << ", " << g.dy << ")";
      if (!lost) break;
    }
    std::printf("guess off by (%.2f, %.2f, %.2f): %s, lost %zu times\n", g.dx,
                g.dy, g.dth, converged ? "converged" : "not converged",
                l->lost);
    EXPECT_TRUE(converged || l->lost > 0);
    if (std::hypot(g.dx, g.dy) <= 0.5) {
      EXPECT_TRUE(converged);
    }
  }
}

// --------------------------------------------- the shipped office world

TEST(OfficeLocalization, TheLeaderNavigatesTheOfficeOnItsFilter) {
  // office_nav's route (12 waypoints, 5 doors) as a Burger is: the default
  // odometry and localization (the shipped config keeps the thesis's
  // exact encoders and odometry-only set-up).
  const sim::Result r =
      runConfig(shipped("office_nav.ini"),
                {"odometry.noise_model=burger", "odometry.heading=imu",
                 "localization.method=auto"});
  const auto* l = locOf(r, "leader");
  ASSERT_NE(l, nullptr);
  EXPECT_EQ(l->method, "pf");
  std::printf("office leader: rms %.4f m, max %.4f m\n", l->rms_m, l->max_m);
  EXPECT_LE(l->rms_m, 0.05);
  EXPECT_LE(l->max_m, 0.15);
  EXPECT_EQ(l->lost, 0u);
  EXPECT_EQ(r.leader.waypoints_reached_truth, r.leader.waypoints_total);
}

// ------------------------------------------------- the checks use truth

// office_wedge on a Burger's drifting odometry without a localizer: the
// navigator believes every waypoint reached, ground truth shows the last
// one missed, and [checks] navigation says so.
TEST(TruthChecks, NavigationFailsOnAWaypointOnlyBelievedReached) {
  const std::int64_t seed = 1;
  const run::RunConfig cfg = run::loadRunConfig(
      shipped("office_wedge.ini"),
      {"odometry.noise_model=burger", "odometry.heading=imu"}, &seed);
  const sim::Result r = sim::Simulation(cfg.scenario).run();
  EXPECT_EQ(r.leader.waypoints_reached, r.leader.waypoints_total);
  EXPECT_LT(r.leader.waypoints_reached_truth, r.leader.waypoints_total);
  bool failed = false;
  for (const auto& c : run::evaluateChecks(cfg.checks, cfg.scenario, r))
    if (c.name == "navigation") {
      failed = !c.passed;
      EXPECT_NE(c.reason.find("ground truth: waypoint"), std::string::npos)
          << c.reason;
    }
  EXPECT_TRUE(failed);
}

// -------------------------------------------------------------- bad input

TEST(LocalizationInput, PfNeedsALaserAndAMapAndOrderedBounds) {
  const auto fails = [](const std::string& path,
                        const std::vector<std::string>& sets,
                        const std::string& says) {
    try {
      runConfig(path, sets);
      ADD_FAILURE() << "accepted: " << says;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos)
          << e.what();
    }
  };
  // Only the leader and f1 carry a laser here (f2 and f3 on saturation).
  fails(shipped("campus_column.ini"),
        {"laser.carriers=leader f1", "f2.filters=saturation",
         "f3.filters=saturation", "f2.localization=pf"},
        "robot 'f2': it carries no laser");
  // The thesis's scenarios have no map.
  fails(shipped("seed_matlab_lyapunov.ini"),
        {"localization.method=pf", "laser.carriers=all"},
        "the world has no map");
  fails(data("campus_leader.ini"),
        {"localization.min_particles=600", "localization.max_particles=500"},
        "at most max_particles = 500");
  fails(data("campus_leader.ini"), {"leader.localization=amcl"},
        "auto, pf, odometry or ground_truth");
  fails(data("campus_leader.ini"), {"localization.sigma_hit_m=0"},
        "sigma_hit_m");
}

// A Scenario built in code skips the loader's checks: the simulation still
// refuses a filter it cannot run.
TEST(LocalizationInput, ASimulationRefusesAFilterWithoutLaserOrMap) {
  const std::int64_t seed = 1;
  run::RunConfig cfg = run::loadRunConfig(data("campus_leader.ini"), {}, &seed);
  cfg.scenario.laser.carriers.clear();
  cfg.scenario.localization.method = "pf";
  EXPECT_THROW(sim::Simulation{cfg.scenario}, InputError);
  cfg.scenario.laser.carriers = {"leader"};
  cfg.scenario.world.reset();
  cfg.scenario.world_path.clear();
  EXPECT_THROW(sim::Simulation{cfg.scenario}, InputError);
}
