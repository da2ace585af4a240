// Robustness of the formation to a bad link and plant faults (issue #5),
// through the library as a user runs it: a scenario from .ini text with
// overrides, sim::Simulation, an Observer checking every tick.
//
// The scenario: the rounded (stadium) leader at 0.12 m/s, three followers
// of the thesis's table 4.1 slots starting in their slots, Lyapunov
// k1 = 5, k2 = 1.5, saturated, kinematic (the dynamics do not matter to
// the link; slip needs ODE and gets it), 100 Hz control, 20 Hz broadcast,
// followers on their own odometry (the default). Starting in the slots
// keeps the initial transient out of the error statistics, so what they
// measure is the link and the faults. Seeds are fixed: every figure below
// is deterministic, the tolerances leave room for the code to change
// without the claim changing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"

using namespace formsim;

namespace {

const char* kSlots = R"(
[scenario]
name       = robustness
duration_s = 60
followers  = fol1 fol2 fol3
[leader]
driver        = rounded
v_mps         = 0.12
turn_radius_m = 2.5
straight_m    = 3
// In their slots at t = 0: p_F = c - d (cos 0, sin 0), c = l (cos psi, sin psi).
[fol1]
x_m          = -1.5514533
y_m          = -0.6508256
separation_m = 1.5
bearing_rad  = 3.5903916041026207
[fol2]
x_m          = -0.2
y_m          = -1.5
separation_m = 1.5
bearing_rad  = 4.71238898038469
[fol3]
x_m          = -0.2
y_m          = 1.5
separation_m = 1.5
bearing_rad  = 1.5707963267948966
[lyapunov]
k1 = 5
k2 = 1.5
[saturation]
enabled = true
// Noise-free encoders (as the thesis configs): these tests measure the
// link, the estimators and the plant faults, not the Burger's odometry
// drift (docs/odometry.md), which would swamp a 5 cm broadcast noise.
[odometry]
noise_model = none
heading     = wheels
)";

sim::Scenario load(const std::vector<std::string>& sets,
                   std::int64_t seed = 1) {
  auto doc = config::IniDocument::fromString(kSlots, "robustness.ini");
  for (const auto& s : sets) doc.applyOverride(s);
  sim::Scenario sc = sim::loadScenario(doc);
  std::vector<std::string> known = sim::scenarioSections();
  for (const auto& f : sc.followers) known.push_back(f.name);
  doc.checkAllConsumed(known);
  sc.scenario.seed = seed;
  return sc;
}

std::vector<std::string> withEstimator(std::vector<std::string> sets,
                                       const std::string& est) {
  for (const char* f : {"fol1", "fol2", "fol3"})
    sets.push_back(std::string(f) + ".estimator=" + est);
  return sets;
}

/// The command filters of every follower (empty: the scenario's
/// saturation) and, with an avoidance filter, a laser on every robot, so
/// that the filter has both its sources (its scan, the link's neighbours).
std::vector<std::string> withFilters(std::vector<std::string> sets,
                                     const std::string& filters) {
  if (filters.empty()) return sets;
  for (const char* f : {"fol1", "fol2", "fol3"})
    sets.push_back(std::string(f) + ".filters=" + filters);
  sets.push_back("laser.carriers=all");
  return sets;
}

bool finite(double v) { return std::isfinite(v); }
bool finite(const Pose2& p) {
  return finite(p.x) && finite(p.y) && finite(p.theta);
}
bool finite(const Twist2& u) { return finite(u.v) && finite(u.w); }

/// Checks at every tick that nothing is NaN or infinite (poses, twists,
/// odometry, errors, commands, estimates), and keeps each follower's error
/// series and every robot's true and odometry pose.
class Watch final : public sim::Observer {
 public:
  void onTick(const sim::TickView& v) override {
    t.push_back(v.t_s);
    bool ok = finite(v.t_s);
    for (const Pose2& p : *v.poses) ok = ok && finite(p);
    for (const Twist2& u : *v.twists) ok = ok && finite(u);
    for (const Pose2& p : *v.odometry) ok = ok && finite(p);
    std::vector<double> e;
    for (const auto& s : *v.followers) {
      ok = ok && finite(s.x_e_m) && finite(s.y_e_m) && finite(s.error_m) &&
           finite(s.separation_m) && finite(s.bearing_rad) && finite(s.command);
      if (s.estimate_valid)
        ok = ok && finite(s.estimate.pose) && finite(s.estimate.twist);
      e.push_back(s.error_m);
    }
    err.push_back(e);
    truth.push_back(*v.poses);
    odo.push_back(*v.odometry);
    if (!ok && first_bad < 0) first_bad = v.t_s;
  }
  std::vector<double> t;
  std::vector<std::vector<double>> err;        ///< [tick][follower]
  std::vector<std::vector<Pose2>> truth, odo;  ///< [tick][robot]
  double first_bad = -1.0;  ///< time of the first non-finite tick, or -1

  /// Largest error of follower f over t in [t0, t1].
  double maxError(std::size_t f, double t0, double t1 = 1e300) const {
    double m = 0.0;
    for (std::size_t k = 0; k < t.size(); ++k)
      if (t[k] >= t0 - 1e-9 && t[k] <= t1 + 1e-9) m = std::max(m, err[k][f]);
    return m;
  }
  /// RMS error of follower f over t >= t0.
  double rmsError(std::size_t f, double t0 = 0.0) const {
    double s = 0.0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < t.size(); ++k)
      if (t[k] >= t0 - 1e-9) {
        s += err[k][f] * err[k][f];
        ++n;
      }
    return std::sqrt(s / static_cast<double>(n));
  }
};

struct Outcome {
  sim::Result result;
  Watch watch;
};

Outcome simulate(const sim::Scenario& sc) {
  Outcome r;
  sim::Simulation s(sc);
  s.addObserver(&r.watch);
  r.result = s.run();
  return r;
}

double meanRms(const sim::Result& r) {
  double s = 0.0;
  for (const auto& f : r.followers) s += f.rms_error_m;
  return s / static_cast<double>(r.followers.size());
}

/// Two-sided 95 % Student t quantile for n - 1 degrees of freedom.
double t975(std::size_t n) {
  static const double q[] = {0,     0,     12.706, 4.303, 3.182, 2.776,
                             2.571, 2.447, 2.365,  2.306, 2.262, 2.228,
                             2.201, 2.179, 2.160,  2.145, 2.131};
  return n < sizeof(q) / sizeof(q[0]) ? q[n] : 1.96;
}

struct PairedCi {
  double mean = 0.0, lo = 0.0, hi = 0.0, ratio = 0.0;
};

/// Paired comparison over seeds of the run-mean RMS formation error with
/// estimator `a` against `raw` (same seed: the same broadcast noise, since
/// the noise stream depends on the seed and the follower only). d = raw - a.
PairedCi pairedAgainstRaw(const std::vector<std::string>& sets,
                          const std::string& a, std::size_t n_seeds) {
  std::vector<double> d, ratio;
  for (std::size_t s = 1; s <= n_seeds; ++s) {
    const auto seed = static_cast<std::int64_t>(s);
    const double raw =
        meanRms(sim::Simulation(load(withEstimator(sets, "raw"), seed)).run());
    const double est =
        meanRms(sim::Simulation(load(withEstimator(sets, a), seed)).run());
    d.push_back(raw - est);
    ratio.push_back(est / raw);
  }
  const double n = static_cast<double>(n_seeds);
  PairedCi ci;
  ci.mean = std::accumulate(d.begin(), d.end(), 0.0) / n;
  double ss = 0.0;
  for (double x : d) ss += (x - ci.mean) * (x - ci.mean);
  const double half = t975(n_seeds) * std::sqrt(ss / (n - 1.0) / n);
  ci.lo = ci.mean - half;
  ci.hi = ci.mean + half;
  ci.ratio = std::accumulate(ratio.begin(), ratio.end(), 0.0) / n;
  return ci;
}

}  // namespace

// ------------------------------------------------ filtering the noise ----

// Every robustness claim below holds with avoidance on too (no
// regression): each runs with the scenario's saturation, with every
// follower on cbf, and on apf + saturation, each follower with its laser
// and the others as link neighbours. In this formation (slots 1.5 m from
// the leader, open space) no robot comes within either filter's reach
// (cbf's range_m 1 m beyond the footprints, apf's 0.4 m), so what this
// shows is that the filters stay out of the way under a bad link: with
// cbf the runs are the saturation runs to the bit (cbf without a barrier
// in range is the saturation filter), with apf too (its weight is 0).
//
// The same claims with the slots at 0.6 m instead of 1.5 m ("tight"): every
// robot then is within cbf's reach of its neighbours (0.63-1.2 m apart),
// so the filters are in play (the runs differ from saturation's: SVSF
// lowers the mean RMS error by 12.80 mm on saturation, 12.45 mm on cbf,
// 14.05 mm on apf) and the claims must hold through them.
struct FilterCase {
  const char* filters;  ///< every follower's chain ("": the scenario's)
  bool tight;           ///< slots at 0.6 m
};
class Robustness : public ::testing::TestWithParam<FilterCase> {
 protected:
  std::vector<std::string> sets(std::vector<std::string> s) const {
    if (GetParam().tight)
      for (const char* k :
           {"fol1.separation_m=0.6", "fol1.x_m=-0.7405813",
            "fol1.y_m=-0.2603302", "fol2.separation_m=0.6", "fol2.y_m=-0.6",
            "fol3.separation_m=0.6", "fol3.y_m=0.6"})
        s.push_back(k);
    return withFilters(std::move(s), GetParam().filters);
  }
};

// 10 seeds of 60 s (a third of a lap, straight and turn): 20 runs of 6000
// ticks, about a second in all. The per-seed ratios are tight (SVSF
// 0.46-0.50, EKF 0.24-0.29 x raw), so 10 seeds put the 95 % CI of the
// difference far from zero; the ratio bounds catch a filter that merely
// stops being worse.
TEST_P(Robustness, SvsfLowersTheErrorUnder5cmBroadcastNoise) {
  const PairedCi ci =
      pairedAgainstRaw(sets({"link.position_noise_m=0.05"}), "svsf", 10);
  std::printf(
      "svsf: raw - svsf = %.2f mm, 95%% CI [%.2f, %.2f] mm, "
      "ratio %.3f\n",
      1e3 * ci.mean, 1e3 * ci.lo, 1e3 * ci.hi, ci.ratio);
  EXPECT_GT(ci.lo, 0.0);
  EXPECT_LT(ci.ratio, 0.6);  // measured 0.48
}

TEST_P(Robustness, EkfLowersTheErrorUnder5cmBroadcastNoise) {
  const PairedCi ci =
      pairedAgainstRaw(sets({"link.position_noise_m=0.05"}), "ekf", 10);
  std::printf(
      "ekf: raw - ekf = %.2f mm, 95%% CI [%.2f, %.2f] mm, "
      "ratio %.3f\n",
      1e3 * ci.mean, 1e3 * ci.lo, 1e3 * ci.hi, ci.ratio);
  EXPECT_GT(ci.lo, 0.0);
  EXPECT_LT(ci.ratio, 0.4);  // measured 0.26
}

// ----------------------------------------------------- a lossy link ----

TEST_P(Robustness, HalfTheMessagesLostNoFollowerDiverges) {
  // 50 % independent loss, 1 cm noise (the thesis's), 5 seeds x 3
  // estimators. The filters predict through the gaps: every follower
  // stays within the 5 cm settle threshold all run (measured max 36.6 mm
  // for both, seed 5, at the leader's straight-to-turn transition); raw
  // holds stale messages twice as long (measured max 64.4 mm): bounded by
  // 15 cm.
  for (const char* est : {"svsf", "ekf", "raw"}) {
    const double bound = std::string(est) == "raw" ? 0.15 : 0.05;
    for (std::int64_t seed = 1; seed <= 5; ++seed) {
      Outcome r = simulate(load(
          withEstimator(
              sets({"link.drop_probability=0.5", "link.position_noise_m=0.01"}),
              est),
          seed));
      ASSERT_LT(r.watch.first_bad, 0.0);
      for (std::size_t f = 0; f < 3; ++f) {
        EXPECT_LT(r.watch.maxError(f, 0.0), bound)
            << est << " seed " << seed << " follower " << f;
      }
    }
  }
}

TEST_P(Robustness, With150msLatencyTheErrorStaysBounded) {
  // Late messages are brought forward by their stamps. 150 ms fixed, and
  // 150 ms + 100 ms jitter (messages overtake each other), 1 cm noise.
  // The worst moment is the start: nothing arrives for 150 ms (up to
  // 250 ms) while the leader drives off (measured max 32 mm without jitter,
  // 45 mm with, at t < 0.5 s); after the first second the worst is the
  // straight-to-turn transition, noticed 150 ms late (measured max 22.6 mm
  // filtered, 30.4 mm raw with jitter). RMS measured 2.6-6.1 mm filtered,
  // up to 9.8 mm raw. Bounds: 6 cm, 3.5 cm after 1 s, RMS 1.2 cm.
  for (const char* est : {"svsf", "ekf", "raw"}) {
    for (const char* jitter : {"link.jitter_s=0", "link.jitter_s=0.1"}) {
      Outcome r = simulate(load(withEstimator(
          sets({"link.latency_s=0.15", jitter, "link.position_noise_m=0.01"}),
          est)));
      ASSERT_LT(r.watch.first_bad, 0.0);
      for (std::size_t f = 0; f < 3; ++f) {
        EXPECT_LT(r.watch.maxError(f, 0.0), 0.06) << est << jitter << f;
        EXPECT_LT(r.watch.maxError(f, 1.0), 0.035) << est << jitter << f;
        EXPECT_LT(r.result.followers[f].rms_error_m, 0.012)
            << est << jitter << f;
      }
    }
  }
}

TEST_P(Robustness, AfterA2sBlackoutEveryFollowerResettlesWithin5s) {
  // The blackout spans the leader's straight-to-turn transition at 25 s,
  // the worst place for it (the estimators predict a straight line while
  // the leader turns). Settle threshold 5 cm; 3 seeds, 1 cm noise.
  // Measured: max 67-74 mm in the blackout, at most 7.7 mm from 31 s on
  // (SVSF), 5.5 mm (EKF). Raw, holding the last message, is not asked to
  // (it needs up to 10 s).
  for (const char* est : {"svsf", "ekf"}) {
    for (std::int64_t seed = 1; seed <= 3; ++seed) {
      Outcome r = simulate(load(
          withEstimator(
              sets({"link.blackouts=24:2", "link.position_noise_m=0.01"}), est),
          seed));
      ASSERT_LT(r.watch.first_bad, 0.0);
      for (std::size_t f = 0; f < 3; ++f) {
        // It did disturb the formation (less with the tight slots, which
        // the leader's turn moves less: measured 24-29 mm there)...
        EXPECT_GT(r.watch.maxError(f, 24.0, 31.0),
                  GetParam().tight ? 0.02 : 0.03)
            << est << f;
        // ... and from 5 s after the blackout on, it stays settled.
        EXPECT_LT(r.watch.maxError(f, 31.0), 0.05) << est << f;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Filters, Robustness,
                         ::testing::Values(FilterCase{"", false},
                                           FilterCase{"cbf", false},
                                           FilterCase{"apf saturation", false},
                                           FilterCase{"", true},
                                           FilterCase{"cbf", true},
                                           FilterCase{"apf saturation", true}),
                         [](const ::testing::TestParamInfo<FilterCase>& i) {
                           const std::string f = i.param.filters;
                           return (f.empty() ? std::string("saturation")
                                             : f.substr(0, f.find(' '))) +
                                  (i.param.tight ? "_tight" : "");
                         });

// ------------------------------------------------------------ faults ----

TEST(Faults, OdometryNoiseReachesTheFormationOnlyThroughOdometry) {
  // MRPT's Gaussian motion model, ten times its default per-metre spread,
  // on every robot. Followers control on their odometry and the leader
  // broadcasts its own: the drift on both sides shows in the true error.
  const std::vector<std::string> noisy{
      "odometry.noise_model=gaussian", "odometry.gaussian_a1=0.1",
      "odometry.gaussian_a3=0.1", "odometry.gaussian_a4=0.2"};
  const sim::Result clean = sim::Simulation(load({})).run();
  const sim::Result drift = sim::Simulation(load(noisy)).run();
  // Measured RMS: 2.3-2.6 mm clean, 10-17 mm with the noise.
  for (std::size_t f = 0; f < 3; ++f)
    EXPECT_GT(drift.followers[f].rms_error_m,
              3.0 * clean.followers[f].rms_error_m)
        << f;
  // With the followers on ground truth and the leader broadcasting its
  // ground truth, nothing reads the odometry: bit-identical to no noise.
  std::vector<std::string> gt{"link.state_source=ground_truth"};
  for (const char* f : {"fol1", "fol2", "fol3"})
    gt.push_back(std::string(f) + ".pose_source=ground_truth");
  std::vector<std::string> gt_noisy = gt;
  gt_noisy.insert(gt_noisy.end(), noisy.begin(), noisy.end());
  const sim::Result a = sim::Simulation(load(gt)).run();
  const sim::Result b = sim::Simulation(load(gt_noisy)).run();
  for (std::size_t f = 0; f < 3; ++f)
    EXPECT_EQ(a.followers[f].rms_error_m, b.followers[f].rms_error_m);
}

TEST(Faults, WheelRadiusMismatchMakesTheOdometryBelieveTheCommand) {
  // The leader's drive and odometry believe r (1 + 5 %): it truly drives
  // 1/1.05 of the commanded speed, and its odometry reports the commanded
  // path. So its odometry in the faulty run is where the fault-free leader
  // truly is (up to encoder quantisation), and its true pose lags.
  const Outcome ok = simulate(load({}));
  const Outcome bad = simulate(load(
      {"faults.wheel_radius_error=0.05", "faults.mismatch_robots=leader"}));
  ASSERT_LT(bad.watch.first_bad, 0.0);
  const Pose2& odo_bad = bad.watch.odo.back()[0];
  const Pose2& true_ok = ok.watch.truth.back()[0];
  const Pose2& true_bad = bad.watch.truth.back()[0];
  const double believed =
      std::hypot(odo_bad.x - true_ok.x, odo_bad.y - true_ok.y);
  const double lag = std::hypot(true_bad.x - true_ok.x, true_bad.y - true_ok.y);
  // Measured: believed < 0.1 mm (quantisation), lag 0.238 m: 60 s at
  // 0.12 m/s is 7.2 m of path, 1/1.05 of it 0.34 m short, 0.24 m apart
  // in a straight line on the turn.
  EXPECT_LT(believed, 1e-3);
  EXPECT_GT(lag, 0.2);
}

TEST(Faults, WheelModelMismatchOnFollowers) {
  // Followers whose wheel model is 5 % off in radius and 10 % in track:
  // on their own odometry they believe they hold the slot while the truth
  // drifts away; on ground truth the controller corrects the plant's
  // deviation and they stay settled.
  const std::vector<std::string> mm{"faults.wheel_radius_error=0.05",
                                    "faults.wheel_separation_error=-0.1",
                                    "faults.mismatch_robots=fol1 fol2 fol3"};
  const Outcome odo = simulate(load(mm));
  std::vector<std::string> gt = mm;
  for (const char* f : {"fol1", "fol2", "fol3"})
    gt.push_back(std::string(f) + ".pose_source=ground_truth");
  const Outcome truth = simulate(load(gt));
  ASSERT_LT(odo.watch.first_bad, 0.0);
  ASSERT_LT(truth.watch.first_bad, 0.0);
  // Measured final error on odometry 147-625 mm, growing; on ground
  // truth max 8-14 mm, final 1-2 mm.
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_GT(odo.result.followers[f].final_error_m, 0.1) << f;
    EXPECT_LT(truth.watch.maxError(f, 0.0), 0.03) << f;
    EXPECT_LT(truth.result.followers[f].final_error_m, 0.005) << f;
  }
}

TEST(Faults, StalledFollowerIsHeldThenRecovers) {
  // fol1 stuck from 10 s to 15 s: its plant ignores the commands, it does
  // not move; its controller keeps running and the error grows as the
  // leader drives on (0.12 m/s x 5 s = 0.6 m); after the stall it
  // catches up. The other followers do not notice: bit-identical errors.
  const Outcome ok = simulate(load({}));
  const Outcome st =
      simulate(load({"faults.stall_robots=fol1", "faults.stall_start_s=10",
                     "faults.stall_duration_s=5"}));
  ASSERT_LT(st.watch.first_bad, 0.0);
  const auto& w = st.watch;
  for (std::size_t k = 0; k < w.t.size(); ++k) {
    if (w.t[k] >= 10.0 && w.t[k] <= 15.0) {
      EXPECT_EQ(w.truth[k][1].x, w.truth[1000][1].x) << w.t[k];
      EXPECT_EQ(w.truth[k][1].y, w.truth[1000][1].y) << w.t[k];
    }
    EXPECT_EQ(w.err[k][1], ok.watch.err[k][1]);
    EXPECT_EQ(w.err[k][2], ok.watch.err[k][2]);
  }
  // Measured: 0.601 m at the end of the stall; it catches up at the
  // Burger's 0.22 m/s, 0.1 m/s faster than the leader: 0.40 m left after
  // 2 s, 0.10 m after 5 s, 10 mm from 10 s after, 1.7 mm from 20 s.
  EXPECT_GT(w.maxError(0, 10, 15), 0.55);
  EXPECT_LT(w.maxError(0, 25.0), 0.05);
  EXPECT_LT(w.maxError(0, 35.0), 0.005);
}

TEST(Faults, WheelSlipOnOde) {
  // ODE Burgers; fol1 (behind and to the right, on the outside of the
  // leader's left turn) hits ice in the leader's first turn: its
  // wheel-ground friction is 0 instead of 1 from 27 s to 32 s. It slides
  // on straight while its wheels turn as commanded, so its true error
  // grows and its encoders count motion that did not happen. (The Burger's
  // gentle motions, under 0.2 m/s^2, slip only on near-zero friction:
  // mu = 0.02 changes the error by under 5 mm.)
  const std::vector<std::string> base{"scenario.backend=ode",
                                      "scenario.duration_s=45"};
  std::vector<std::string> slip = base;
  for (const char* s : {"faults.slip_robots=fol1", "faults.slip_start_s=27",
                        "faults.slip_duration_s=5", "faults.slip_mu=0"})
    slip.push_back(s);
  const Outcome ok = simulate(load(base));
  const Outcome sl = simulate(load(slip));
  std::vector<std::string> slip_gt = slip;
  slip_gt.push_back("fol1.pose_source=ground_truth");
  const Outcome gt = simulate(load(slip_gt));
  ASSERT_LT(sl.watch.first_bad, 0.0);
  ASSERT_LT(gt.watch.first_bad, 0.0);
  const auto drift = [](const Outcome& o, std::size_t k, std::size_t robot) {
    const Pose2& a = o.watch.truth[k][robot];
    const Pose2& b = o.watch.odo[k][robot];
    return std::hypot(a.x - b.x, a.y - b.y);
  };
  const std::size_t end = 3200;  // t = 32 s
  ASSERT_DOUBLE_EQ(sl.watch.t[end], 32.0);
  // Measured: error max 10.4 mm without slip, 112 mm in it; odometry off
  // by 40 mm at its end (on dry ground, fol2 and fol1 without ice:
  // 1.1-1.2 mm, the creep of ODE's soft contacts).
  EXPECT_LT(ok.watch.maxError(0, 27, 32), 0.02);
  EXPECT_GT(sl.watch.maxError(0, 27, 32), 0.08);
  EXPECT_GT(drift(sl, end, 1), 0.02);
  EXPECT_LT(drift(sl, end, 2), 5e-3);
  EXPECT_LT(drift(ok, end, 1), 5e-3);
  // Afterwards, on its drifted odometry fol1 stays off (measured final
  // 1.12 m: the heading error turns into a growing position error); on
  // ground truth it is back in its slot (measured 2.8 mm from 40 s), so
  // the grip did come back.
  EXPECT_GT(sl.result.followers[0].final_error_m, 0.2);
  EXPECT_LT(gt.watch.maxError(0, 40.0), 0.01);
}

// Every fault and link knob, alone and together, with an Observer checking
// every tick for NaN and infinities: kinematic 20 s, ODE 10 s.
struct FaultCase {
  const char* name;
  std::vector<std::string> sets;
};
void PrintTo(const FaultCase& c, std::ostream* os) { *os << c.name; }

class NoNan : public ::testing::TestWithParam<FaultCase> {};

TEST_P(NoNan, AtAnyTick) {
  std::vector<std::string> sets = GetParam().sets;
  const bool ode =
      std::find(sets.begin(), sets.end(), "scenario.backend=ode") != sets.end();
  sets.push_back(ode ? "scenario.duration_s=10" : "scenario.duration_s=20");
  for (const char* est : {"svsf", "ekf", "raw"}) {
    Outcome o = simulate(load(withEstimator(sets, est), 3));
    EXPECT_LT(o.watch.first_bad, 0.0) << est << ": first non-finite tick";
    EXPECT_EQ(o.watch.t.size(), o.result.ticks);
    for (const auto& f : o.result.followers) {
      EXPECT_TRUE(std::isfinite(f.rms_error_m)) << est << f.name;
      EXPECT_TRUE(std::isfinite(f.max_error_m)) << est << f.name;
    }
  }
}

const std::vector<std::string> kEverything{"link.position_noise_m=0.1",
                                           "link.heading_noise_rad=0.2",
                                           "link.v_noise_mps=0.1",
                                           "link.w_noise_radps=0.5",
                                           "link.latency_s=0.3",
                                           "link.jitter_s=0.5",
                                           "link.drop_probability=0.5",
                                           "link.burst_probability=0.1",
                                           "link.burst_mean_length=20",
                                           "link.blackouts=0:3, 8:4",
                                           "odometry.noise_model=thrun",
                                           "faults.wheel_radius_error=0.2",
                                           "faults.wheel_separation_error=-0.3",
                                           "faults.stall_robots=all",
                                           "faults.stall_start_s=5",
                                           "faults.stall_duration_s=3",
                                           "laser.carriers=all"};

std::vector<std::string> plus(std::vector<std::string> a,
                              const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

INSTANTIATE_TEST_SUITE_P(
    Faults, NoNan,
    ::testing::Values(
        FaultCase{"heavy_noise",
                  {"link.position_noise_m=0.2", "link.heading_noise_rad=0.5",
                   "link.v_noise_mps=0.2", "link.w_noise_radps=1"}},
        FaultCase{"late_and_reordered",
                  {"link.latency_s=0.5", "link.jitter_s=1"}},
        FaultCase{"loss_90", {"link.drop_probability=0.9"}},
        FaultCase{"loss_all", {"link.drop_probability=1"}},
        FaultCase{"bursts",
                  {"link.burst_probability=0.2", "link.burst_mean_length=40"}},
        FaultCase{"blackout_from_start", {"link.blackouts=0:5, 10:8"}},
        FaultCase{"odometry_gaussian", {"odometry.noise_model=gaussian"}},
        FaultCase{"odometry_thrun", {"odometry.noise_model=thrun"}},
        FaultCase{"mismatch",
                  {"faults.wheel_radius_error=0.2",
                   "faults.wheel_separation_error=-0.3"}},
        FaultCase{"stall_one",
                  {"faults.stall_robots=fol2", "faults.stall_start_s=2",
                   "faults.stall_duration_s=10"}},
        FaultCase{"stall_leader",
                  {"faults.stall_robots=leader", "faults.stall_start_s=0",
                   "faults.stall_duration_s=10"}},
        FaultCase{"everything", kEverything},
        FaultCase{"ode_slip",
                  {"scenario.backend=ode", "faults.slip_robots=all",
                   "faults.slip_start_s=1", "faults.slip_duration_s=5",
                   "faults.slip_mu=0"}},
        FaultCase{"ode_everything",
                  plus(kEverything,
                       {"scenario.backend=ode", "faults.slip_robots=fol1 fol3",
                        "faults.slip_start_s=2", "faults.slip_duration_s=4",
                        "faults.slip_mu=0.01"})}),
    [](const ::testing::TestParamInfo<FaultCase>& i) {
      return std::string(i.param.name);
    });

TEST(Faults, BadFaultAndLinkInputIsAnInputError) {
  const auto expectError = [](const std::vector<std::string>& sets,
                              const std::string& key) {
    try {
      load(sets);
      ADD_FAILURE() << key << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.key(), key) << e.what();
      EXPECT_FALSE(e.expected().empty());
    }
  };
  expectError({"link.blackouts=10"}, "blackouts");
  expectError({"link.blackouts=10:0"}, "blackouts");
  expectError({"link.drop_probability=1.1"}, "drop_probability");
  expectError({"link.burst_probability=-0.1"}, "burst_probability");
  expectError({"link.burst_mean_length=0.9"}, "burst_mean_length");
  expectError({"link.latency_s=-0.01"}, "latency_s");
  expectError({"link.jitter_s=-1"}, "jitter_s");
  expectError({"link.state_source=gps"}, "state_source");
  expectError({"faults.wheel_radius_error=0.5"}, "wheel_radius_error");
  expectError({"faults.stall_robots=fol9"}, "stall_robots");
  expectError({"faults.mismatch_robots=nobody"}, "mismatch_robots");
  expectError({"faults.slip_robots=fol1"}, "slip_robots");  // kinematic
  expectError({"faults.slip_mu=-1"}, "slip_mu");
  expectError({"fol1.pose_source=gps"}, "pose_source");
}
