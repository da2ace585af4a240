// The orchestrator: ordering, chains, determinism and the metrics it reports.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "formsim/run/run.h"
#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"

using namespace formsim;

namespace {

sim::Scenario baseScenario() {
  sim::Scenario sc;
  sc.scenario.duration_s = 60.0;
  sc.scenario.control_rate_hz = 100.0;
  sc.scenario.followers.clear();
  sc.leader.trajectory.driver = "rounded";
  // The convergence figures below are on noise-free encoders (the default
  // odometry drifts like a Burger's, docs/odometry.md).
  sc.odometry.noise_model = "none";
  return sc;
}

sim::FollowerParams makeFollower(const std::string& name,
                                 const std::string& leader, double x, double y,
                                 double bearing) {
  sim::FollowerParams f;
  f.name = name;
  f.leader = leader;
  f.start = {x, y, 0.0};
  f.slot.separation_m = 1.0;
  f.slot.bearing_rad = bearing;
  return f;
}

/// Records every follower's error so that tests can look at the series.
class Recorder final : public sim::Observer {
 public:
  void onTick(const sim::TickView& tick) override {
    t.push_back(tick.t_s);
    std::vector<double> e;
    for (const auto& s : *tick.followers) e.push_back(s.error_m);
    err.push_back(e);
    for (const auto& s : *tick.followers)
      for (double v : {s.x_e_m, s.y_e_m, s.command.v, s.command.w})
        finite = finite && std::isfinite(v);
  }
  std::vector<double> t;
  std::vector<std::vector<double>> err;
  bool finite = true;
};

}  // namespace

TEST(Simulation, ChainOfFollowersConverges) {
  // leader <- a <- b <- c: each follows the one before, 1 m behind.
  sim::Scenario sc = baseScenario();
  sc.followers = {makeFollower("a", "leader", -1.5, 0.3, kPi),
                  makeFollower("c", "b", -4.0, -0.5, kPi),
                  makeFollower("b", "a", -2.5, 0.2, kPi)};
  for (auto& f : sc.followers) sc.scenario.followers.push_back(f.name);
  sim::Simulation s(sc);
  Recorder rec;
  s.addObserver(&rec);
  const sim::Result r = s.run();
  ASSERT_EQ(r.followers.size(), 3u);
  for (const auto& f : r.followers) {
    ASSERT_TRUE(f.settle_time_s) << f.name;
    EXPECT_LT(*f.settle_time_s, 45.0) << f.name;  // c, last of the chain: ~32 s
    EXPECT_LT(f.final_error_m, 0.02) << f.name;
  }
  EXPECT_TRUE(rec.finite);
  EXPECT_EQ(rec.t.size(), r.ticks);
  EXPECT_DOUBLE_EQ(rec.t.back(), 60.0);
}

// Two formations in one world: an extra leader drives a robot of its own
// (after the followers in the robot order) and its follower keeps its slot
// behind it, not behind [leader]; the leaders' results are reported apart.
TEST(Simulation, ExtraLeaderLeadsAFormationOfItsOwn) {
  sim::Scenario sc = baseScenario();
  sc.scenario.duration_s = 40.0;
  sc.leader.trajectory.driver = "constant";
  sc.leader.trajectory.v_mps = 0.1;
  sc.leader.trajectory.w_radps = 0.0;
  sim::ExtraLeader head;
  head.name = "head";
  head.params.start = {0.0, 5.0, kPi / 2};
  head.params.trajectory.driver = "constant";
  head.params.trajectory.v_mps = 0.15;
  head.params.trajectory.w_radps = 0.0;
  sc.extra_leaders = {head};
  sc.scenario.extra_leaders = {"head"};
  sc.followers = {makeFollower("a", "leader", -1.3, 0.2, kPi),
                  makeFollower("b", "head", 0.3, 3.8, kPi)};
  sc.followers[1].start.theta = kPi / 2;
  for (auto& f : sc.followers) sc.scenario.followers.push_back(f.name);

  struct Last final : sim::Observer {
    std::vector<Pose2> poses;
    void onTick(const sim::TickView& t) override { poses = *t.poses; }
  } last;
  sim::Simulation s(sc);
  s.addObserver(&last);
  EXPECT_EQ(s.robotNames(),
            (std::vector<std::string>{"leader", "a", "b", "head"}));
  const sim::Result r = s.run();
  ASSERT_EQ(last.poses.size(), 4u);
  // The extra leader drove its own line: north from (0, 5) at 0.15 m/s.
  EXPECT_NEAR(last.poses[3].x, 0.0, 1e-6);
  EXPECT_NEAR(last.poses[3].y, 5.0 + 0.15 * 40.0, 0.02);
  // b's control point (offset_m ahead of its axle) is 1 m behind head
  // (south of it), a's 1 m behind the leader.
  const double d = sc.followers[1].slot.offset_m;
  EXPECT_NEAR(last.poses[2].x, last.poses[3].x, 0.03);
  EXPECT_NEAR(last.poses[2].y + d, last.poses[3].y - 1.0, 0.03);
  EXPECT_NEAR(last.poses[1].x + d, last.poses[0].x - 1.0, 0.03);
  for (const auto& f : r.followers) {
    ASSERT_TRUE(f.settle_time_s) << f.name;
    EXPECT_LT(f.final_error_m, 0.02) << f.name;
  }
  EXPECT_EQ(r.followers[1].leader, "head");
  ASSERT_EQ(r.extra_leaders.size(), 1u);
  EXPECT_EQ(r.extra_leaders[0].name, "head");
  EXPECT_NEAR(r.extra_leaders[0].path_length_m, 0.15 * 40.0, 0.02);
  EXPECT_NEAR(r.leader.path_length_m, 0.1 * 40.0, 0.02);
}

TEST(Simulation, SettleTimeIsFirstTimeErrorStaysBelowThreshold) {
  sim::Scenario sc = baseScenario();
  sc.followers = {makeFollower("a", "leader", -3.0, 1.0, kPi)};
  sc.scenario.followers = {"a"};
  sim::Simulation s(sc);
  Recorder rec;
  s.addObserver(&rec);
  const sim::Result r = s.run();
  const double thr = sc.metrics.settle_threshold_m;
  // Recompute from the series: last sample above the threshold + 1.
  std::size_t first_settled = 0;
  double sum_sq = 0.0, max_e = 0.0;
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    const double e = rec.err[k][0];
    if (e >= thr) first_settled = k + 1;
    sum_sq += e * e;
    max_e = std::max(max_e, e);
  }
  ASSERT_LT(first_settled, rec.t.size());
  ASSERT_TRUE(r.followers[0].settle_time_s);
  EXPECT_DOUBLE_EQ(*r.followers[0].settle_time_s, rec.t[first_settled]);
  EXPECT_NEAR(r.followers[0].rms_error_m,
              std::sqrt(sum_sq / double(rec.t.size())), 1e-12);
  EXPECT_DOUBLE_EQ(r.followers[0].max_error_m, max_e);
  EXPECT_DOUBLE_EQ(r.followers[0].final_error_m, rec.err.back()[0]);
}

TEST(Simulation, NeverSettledIsReportedAsNone) {
  sim::Scenario sc = baseScenario();
  sc.scenario.duration_s = 2.0;
  sc.followers = {makeFollower("a", "leader", -30.0, 10.0, kPi)};
  sc.scenario.followers = {"a"};
  const sim::Result r = sim::Simulation(sc).run();
  EXPECT_FALSE(r.followers[0].settle_time_s.has_value());
  EXPECT_TRUE(std::isnan(r.followers[0].steady_rms_error_m));
}

TEST(Simulation, SameSeedSameNumbersOtherSeedOtherNumbers) {
  sim::Scenario sc = baseScenario();
  sc.scenario.duration_s = 20.0;
  sc.link.position_noise_m = 0.05;
  sc.followers = {makeFollower("a", "leader", -1.0, 0.5, kPi),
                  makeFollower("b", "leader", -1.0, -1.5, 5 * kPi / 4)};
  sc.scenario.followers = {"a", "b"};
  const auto run = [&](std::int64_t seed) {
    sim::Scenario s2 = sc;
    s2.scenario.seed = seed;
    return sim::Simulation(s2).run();
  };
  const auto r1 = run(7), r2 = run(7), r3 = run(8);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(r1.followers[i].rms_error_m, r2.followers[i].rms_error_m);
    EXPECT_EQ(r1.followers[i].final_error_m, r2.followers[i].final_error_m);
    EXPECT_NE(r1.followers[i].rms_error_m, r3.followers[i].rms_error_m);
  }
}

TEST(Simulation, AddingAFollowerDoesNotChangeAnotherFollowersNoise) {
  // Noise streams are per link, derived from the follower's name.
  sim::Scenario sc = baseScenario();
  sc.scenario.duration_s = 10.0;
  sc.link.position_noise_m = 0.05;
  sc.followers = {makeFollower("a", "leader", -1.0, 0.5, kPi)};
  sc.scenario.followers = {"a"};
  const auto r1 = sim::Simulation(sc).run();
  sc.followers.push_back(makeFollower("z", "leader", -1.0, -2.5, 3 * kPi / 2));
  sc.scenario.followers.push_back("z");
  const auto r2 = sim::Simulation(sc).run();
  EXPECT_EQ(r1.followers[0].rms_error_m, r2.followers[0].rms_error_m);
}

TEST(Simulation, SaturatedCommandsRespectBurgerLimits) {
  sim::Scenario sc = baseScenario();
  sc.scenario.duration_s = 20.0;
  sc.followers = {makeFollower("a", "leader", -8.0, 6.0, kPi)};
  sc.scenario.followers = {"a"};
  sim::Simulation s(sc);
  struct Limits final : sim::Observer {
    double max_v = 0, max_w = 0;
    void onTick(const sim::TickView& t) override {
      for (const auto& f : *t.followers) {
        max_v = std::max(max_v, std::abs(f.command.v));
        max_w = std::max(max_w, std::abs(f.command.w));
      }
    }
  } lim;
  s.addObserver(&lim);
  s.run();
  EXPECT_LE(lim.max_v, 0.22 + 1e-12);
  EXPECT_LE(lim.max_w, 2.84 + 1e-12);
  EXPECT_GT(lim.max_v, 0.2);  // it did have to saturate
}

TEST(Simulation, OdeFormationInTheOpenRollsInClosedForm) {
  // The thesis's default scenario on ODE: nothing comes within the
  // hand-over margin and the followers' catch-up stays within the wheels'
  // grip, so no robot-step needs ODE (what makes it fast); with
  // free_rolling = ode every one does. The same followers settle.
  const std::string path =
      std::string(FORMSIM_SOURCE_DIR) + "/config/seed_rounded_lyapunov.ini";
  const auto run = [&](const char* free_rolling) {
    const run::RunConfig cfg =
        run::loadRunConfig(path,
                           {"scenario.duration_s=40",
                            std::string("ode.free_rolling=") + free_rolling},
                           nullptr);
    return sim::Simulation(cfg.scenario).run();
  };
  const sim::Result cf = run("closed_form"), ode = run("ode");
  EXPECT_EQ(cf.solver_share, 0.0);
  EXPECT_EQ(ode.solver_share, 1.0);
  ASSERT_EQ(cf.followers.size(), ode.followers.size());
  for (std::size_t i = 0; i < cf.followers.size(); ++i) {
    ASSERT_TRUE(cf.followers[i].settle_time_s &&
                ode.followers[i].settle_time_s);
    EXPECT_NEAR(*cf.followers[i].settle_time_s, *ode.followers[i].settle_time_s,
                0.011);
  }
}

TEST(Simulation, FreeRollingNeverTouchesABodyLeftWhereItLeftOde) {
  // A free robot's ODE body stays where the robot left ODE. In this layout
  // (random clutter, seed 247, cbf) f3 rolls freely 6.5 cm from f2 while
  // f2 is in ODE and f3's old body lies across f2's box: colliding the two
  // boxes there once kicked f2 to 17 rad/s, a collision that never was.
  // Boxes of robots more than the hand-over margin apart never touch.
  const std::string path =
      std::string(FORMSIM_SOURCE_DIR) + "/config/clutter_random.ini";
  for (const char* free_rolling : {"closed_form", "ode"}) {
    const run::RunConfig cfg = run::loadRunConfig(
        path,
        {"scenario.seed=247", "f1.filters=cbf", "f2.filters=cbf",
         "f3.filters=cbf", std::string("ode.free_rolling=") + free_rolling},
        nullptr);
    const sim::Result r = sim::Simulation(cfg.scenario).run();
    EXPECT_EQ(r.collisions, 0u) << free_rolling;
    EXPECT_GT(r.solver_share, 0.0) << free_rolling;  // ODE did step some
  }
}
