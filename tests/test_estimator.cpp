// libs/formation estimators: SVSF convergence and chattering, noisy-data
// accuracy against the raw broadcast, the step() timing contract (predict
// only, late and out-of-order messages, initialisation), angle wrapping and
// the EKF covariance.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/core/rng.h"
#include "formsim/core/unicycle.h"
#include "formsim/formation/estimator.h"
#include "formsim/formation/registry.h"

namespace formsim::formation {
namespace {

Vec5 psiOf(const SvsfParams& p) {
  return {p.psi_x_m, p.psi_y_m, p.psi_theta_rad, p.psi_v_mps, p.psi_w_radps};
}

LeaderMeasurement exact(const LeaderState& s, double stamp_s) {
  LeaderMeasurement z;
  z.stamp_s = stamp_s;
  z.state = s;
  return z;
}

/// Position sigma 5 cm, heading 0.05 rad, v 0.02 m/s, w 0.05 rad/s (the
/// EkfParams defaults, i.e. the EKF is told the true noise).
struct Noise {
  double xy = 0.05, theta = 0.05, v = 0.02, w = 0.05;
};

LeaderMeasurement noisy(const LeaderState& s, double stamp_s, Rng& rng,
                        const Noise& n) {
  LeaderMeasurement z = exact(s, stamp_s);
  z.state.pose.x = rng.normal(s.pose.x, n.xy);
  z.state.pose.y = rng.normal(s.pose.y, n.xy);
  z.state.pose.theta = wrapToPi(rng.normal(s.pose.theta, n.theta));
  z.state.twist.v = rng.normal(s.twist.v, n.v);
  z.state.twist.w = rng.normal(s.twist.w, n.w);
  return z;
}

void expectStateNear(const LeaderState& a, const LeaderState& b, double tol) {
  const Vec5 d = innovation(a, b);  // heading difference wrapped
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(d[i], 0.0, tol) << "component " << i;
}

// ---------------------------------------------------- SVSF convergence ----

TEST(Svsf, ConvergesInsideTheBoundaryLayerOnAMovingLeader) {
  // Leader v = 0.15 m/s, w = 0.1 rad/s; exact broadcasts at 20 Hz, filter
  // stepped at 100 Hz (predict-only between messages). The first message is
  // off by 0.8 psi on every state (inside the layer, where the smoothed gain
  // is proportional and convergence is gradual).
  const SvsfParams p;
  const Vec5 psi = psiOf(p);
  SvsfEstimator est(p);
  LeaderState truth{{1.0, 2.0, 0.3}, {0.15, 0.1}};
  Vec5 z0 = toVec(truth);
  for (int i = 0; i < 5; ++i) z0[i] += (i % 2 ? -0.8 : 0.8) * psi[i];
  const LeaderMeasurement first{0.0, fromVec(z0)};
  est.step(0.0, &first);

  Vec5 max_after_first{}, max_first_10s{}, max_last_10s{};
  const double dt = 0.01;
  for (int k = 1; k <= 6000; ++k) {  // 60 s
    const double t = k * dt;
    truth = predictUnicycle(truth, dt);
    const LeaderMeasurement z = exact(truth, t);
    est.step(t, k % 5 == 0 ? &z : nullptr);
    const Vec5 e = innovation(truth, est.state());
    for (int i = 0; i < 5; ++i) {
      const double a = std::abs(e[i]);
      if (k >= 5) max_after_first[i] = std::max(max_after_first[i], a);
      if (t <= 10.0 && k >= 5) max_first_10s[i] = std::max(max_first_10s[i], a);
      if (t >= 50.0) max_last_10s[i] = std::max(max_last_10s[i], a);
    }
  }
  for (int i = 0; i < 5; ++i) {
    // Stays inside the layer from the first correction on (measured: at
    // most 0.17 psi), and keeps falling: over the last 10 s below 2 % of
    // psi (measured 0.6 %), and at least 10x below its first-10-s maximum.
    EXPECT_LT(max_after_first[i], 0.5 * psi[i]) << "state " << i;
    EXPECT_LT(max_last_10s[i], 0.02 * psi[i]) << "state " << i;
    EXPECT_LT(max_last_10s[i], 0.1 * max_first_10s[i]) << "state " << i;
  }
}

TEST(Svsf, OneExactMeasurementPullsLargeErrorsIntoTheLayer) {
  // Outside the layer the gain saturates: x+ = x- + (|e-| + gamma |e+_old|)
  // sign(e-), i.e. the a-posteriori error is gamma |e+_old| = 0 after the
  // first message. The first message here is 3 psi off on every state.
  const SvsfParams p;
  const Vec5 psi = psiOf(p);
  SvsfEstimator est(p);
  LeaderState truth{{-2.0, 0.5, -1.0}, {0.15, 0.1}};
  Vec5 z0 = toVec(truth);
  for (int i = 0; i < 5; ++i) z0[i] += (i % 2 ? 3.0 : -3.0) * psi[i];
  const LeaderMeasurement first{0.0, fromVec(z0)};
  est.step(0.0, &first);
  const Vec5 e0 = innovation(truth, est.state());
  for (int i = 0; i < 5; ++i) ASSERT_GT(std::abs(e0[i]), psi[i]);

  truth = predictUnicycle(truth, 0.05);
  const LeaderMeasurement z = exact(truth, 0.05);
  est.step(0.05, &z);
  const Vec5 e1 = innovation(truth, est.state());
  // 1e-12: the correction lands on z up to the rounding of x- + |e-|.
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(e1[i], 0.0, 1e-12) << i;
}

TEST(Svsf, UpdateMatchesTheGainFormulaStepByStep) {
  // A leader at rest (prediction is the identity) and hand-computed updates
  // of the x component with gamma = 0.1, psi_x = 0.1:
  //   K = (gamma |e_{k|k}| + |e_{k+1|k}|) sat(e_{k+1|k} / psi).
  SvsfParams p;
  ASSERT_EQ(p.gamma, 0.1);
  p.psi_x_m = 0.1;
  SvsfEstimator est(p);
  LeaderState s{{0.0, 0.0, 0.0}, {0.0, 0.0}};
  LeaderMeasurement z = exact(s, 0.0);
  est.step(0.0, &z);  // x = 0, e_{0|0} = 0
  // 1) inside the layer, no memory yet: e- = 0.05, K = 0.05 * 0.5.
  z.stamp_s = 1.0;
  z.state.pose.x = 0.05;
  est.step(1.0, &z);
  EXPECT_NEAR(est.state().pose.x, 0.025, 1e-15);
  // 2) e- = 0.025, e_{k|k} = 0.025: K = (0.0025 + 0.025) * 0.25.
  z.stamp_s = 2.0;
  est.step(2.0, &z);
  EXPECT_NEAR(est.state().pose.x, 0.025 + 0.006875, 1e-15);
  // 3) outside the layer: the estimate overshoots z by gamma |e_{k|k}| with
  //    e_{k|k} = 0.05 - 0.031875 = 0.018125.
  z.stamp_s = 3.0;
  z.state.pose.x = 0.5;
  est.step(3.0, &z);
  EXPECT_NEAR(est.state().pose.x, 0.5 + 0.1 * 0.018125, 1e-15);
  // Untouched components stay exactly at their (exact) measurement.
  EXPECT_EQ(est.state().pose.y, 0.0);
  EXPECT_EQ(est.state().twist.v, 0.0);
}

// ------------------------------------------------------- SVSF chattering ----

TEST(Svsf, SignGainReproducesNoiseFreeMeasurementsExactly) {
  // With H = I and e_{0|0} = 0 the switching gain gives |e_{k|k}| = gamma
  // |e_{k-1|k-1}| = 0: the estimate *is* the measurement at every message.
  // So with noise-free data there is nothing to chatter about, even when
  // the leader's twist changes between messages (model mismatch): the
  // chattering of eq. 3-24 is a response to measurement noise (next test).
  SvsfParams p;
  p.gain = "sign";
  SvsfEstimator est(p);
  LeaderState truth{{0.0, 0.0, 0.0}, {0.15, 0.0}};
  for (int k = 0; k <= 2000; ++k) {
    const double t = k * 0.01;
    truth.twist.w = 0.3 * std::sin(0.5 * t);  // not the filter's model
    const LeaderMeasurement z = exact(truth, t);
    est.step(t, &z);
    const Vec5 e = innovation(z.state, est.state());
    for (int i = 0; i < 5; ++i) ASSERT_NEAR(e[i], 0.0, 1e-12) << k << " " << i;
    truth = predictUnicycle(truth, 0.01);
  }
}

struct Chatter {
  double total_variation_m = 0.0;  ///< sum |e_k - e_{k-1}| of x error
  int sign_changes = 0;            ///< of the x estimate error
};

/// Small noise (1 cm, 0.01 rad, 5 mm/s, 0.01 rad/s; all 5-10x inside the
/// default boundary layers) at 100 Hz on a moving unicycle; the first 5 s
/// are skipped so that the state is inside the layer when counting.
Chatter chatter(const std::string& gain, std::uint64_t seed) {
  SvsfParams p;
  p.gain = gain;
  SvsfEstimator est(p);
  Rng rng(seed);
  const Noise n{0.01, 0.01, 0.005, 0.01};
  LeaderState truth{{1.0, 2.0, 0.3}, {0.15, 0.1}};
  Chatter c;
  double prev = 0.0;
  for (int k = 0; k <= 3000; ++k) {
    const double t = k * 0.01;
    const LeaderMeasurement z = noisy(truth, t, rng, n);
    est.step(t, &z);
    const double err = est.state().pose.x - truth.pose.x;
    if (k > 500) {
      c.total_variation_m += std::abs(err - prev);
      c.sign_changes += (err > 0) != (prev > 0);
    }
    prev = err;
    truth = predictUnicycle(truth, 0.01);
  }
  return c;
}

TEST(Svsf, SignGainChattersFarMoreThanSaturatedGain) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const Chatter sat = chatter("sat", seed), sign = chatter("sign", seed);
    // Measured over seeds 1-6: total-variation ratio 9.3-9.7, sign-change
    // ratio 3.5-3.9 (1220-1280 vs 320-375 over 2500 steps). Assert 5x and
    // 2x: clear, with room for a different but equivalent noise sequence.
    EXPECT_GT(sign.total_variation_m, 5.0 * sat.total_variation_m) << seed;
    EXPECT_GT(sign.sign_changes, 2 * sat.sign_changes) << seed;
    // The switching estimate flips on about half the steps (white noise).
    EXPECT_GT(sign.sign_changes, 1000) << seed;
  }
}

// --------------------------------------------- noisy data vs raw broadcast
// ----

struct Rmse {
  double svsf = 0.0, svsf_narrow = 0.0, ekf = 0.0, raw = 0.0;
  double ekf_theta = 0.0, raw_theta = 0.0;
};

/// 60 s of noisy broadcasts at 20 Hz of a unicycle at v = 0.15, w = 0.1.
/// Position RMSE over t >= 10 s (after the filters' transients).
Rmse noisyRun(std::uint64_t seed) {
  const SvsfParams svsf_p;  // defaults
  const EkfParams ekf_p;
  SvsfParams narrow = svsf_p;
  // The layer at 2 sigma of position (the pre-issue-5 default).
  narrow.psi_x_m = narrow.psi_y_m = 0.1;
  SvsfEstimator svsf(svsf_p), svsf_narrow(narrow);
  EkfEstimator ekf(ekf_p);
  RawEstimator raw;
  std::array<LeaderEstimator*, 4> all{&svsf, &svsf_narrow, &ekf, &raw};
  std::array<double, 4> sum_sq{}, sum_sq_theta{};
  Rng rng = Rng::stream(seed, "test/estimator/noise");
  LeaderState truth{{0.0, 0.0, 0.3}, {0.15, 0.1}};
  int n = 0;
  const double dt = 0.05;
  for (int k = 0; k <= 1200; ++k) {
    const double t = k * dt;
    const LeaderMeasurement z = noisy(truth, t, rng, Noise{});
    for (LeaderEstimator* e : all) e->step(t, &z);
    if (t >= 10.0) {
      for (std::size_t i = 0; i < all.size(); ++i) {
        const Vec5 d = innovation(all[i]->state(), truth);
        sum_sq[i] += d[0] * d[0] + d[1] * d[1];
        sum_sq_theta[i] += d[2] * d[2];
      }
      ++n;
    }
    truth = predictUnicycle(truth, dt);
  }
  Rmse r;
  r.svsf = std::sqrt(sum_sq[0] / n);
  r.svsf_narrow = std::sqrt(sum_sq[1] / n);
  r.ekf = std::sqrt(sum_sq[2] / n);
  r.raw = std::sqrt(sum_sq[3] / n);
  r.ekf_theta = std::sqrt(sum_sq_theta[2] / n);
  r.raw_theta = std::sqrt(sum_sq_theta[3] / n);
  return r;
}

TEST(NoisyMeasurements, FiltersBeatTheRawBroadcast) {
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    const Rmse r = noisyRun(seed);
    // The raw estimate's position RMSE is sqrt(2) * 5 cm = 7.07 cm; 20 %
    // either way is a sanity check on the harness itself.
    EXPECT_NEAR(r.raw, 0.0707, 0.014) << seed;
    // EKF (told the true noise): measured 0.16-0.19 x raw. Assert < 0.3.
    EXPECT_LT(r.ekf, 0.3 * r.raw) << seed;
    EXPECT_LT(r.ekf_theta, 0.5 * r.raw_theta) << seed;
    // SVSF with the default layers (psi_xy = 0.3 m = 6 sigma): measured
    // 0.45-0.48 x raw; assert < 0.55 x raw.
    EXPECT_LT(r.svsf, 0.55 * r.raw) << seed;
    // The layer at 2 sigma (psi_xy = 0.1, the default before issue 5)
    // filters weakly: measured 0.91-0.92 x raw; < 0.95.
    EXPECT_LT(r.svsf_narrow, 0.95 * r.raw) << seed;
    EXPECT_LT(r.svsf, 0.6 * r.svsf_narrow) << seed;
  }
}

// ------------------------------------------------------ timing contract ----

std::vector<std::unique_ptr<LeaderEstimator>> allEstimators() {
  std::vector<std::unique_ptr<LeaderEstimator>> v;
  for (const std::string& name : estimators().names())
    v.push_back(estimators().make(name, ParamBook{}));
  return v;
}

TEST(EstimatorContract, UninitialisedUntilTheFirstMeasurement) {
  for (auto& est : allEstimators()) {
    for (int k = 0; k < 10; ++k) est->step(0.1 * k, nullptr);
    EXPECT_FALSE(est->initialized()) << est->name();
    const LeaderState s{{1.0, -2.0, 0.5}, {0.1, -0.2}};
    const LeaderMeasurement z = exact(s, 1.0);
    est->step(1.0, &z);
    EXPECT_TRUE(est->initialized()) << est->name();
    // The first measurement initialises the state, exactly.
    expectStateNear(est->state(), s, 0.0);
  }
}

TEST(EstimatorContract, PredictOnlyFollowsTheUnicycleExactly) {
  const LeaderState s0{{1.0, 2.0, 2.9}, {0.2, 0.7}};  // crosses +-pi too
  for (const char* name : {"svsf", "ekf"}) {
    auto est = estimators().make(name, ParamBook{});
    const LeaderMeasurement z = exact(s0, 0.0);
    est->step(0.0, &z);
    for (int k = 1; k <= 500; ++k) {
      const double t = 0.01 * k;
      est->step(t, nullptr);
      // Exact arcs compose: 500 steps of 10 ms equal one 5 s arc to a few
      // ulps per step (1e-12).
      expectStateNear(est->state(), predictUnicycle(s0, t), 1e-12);
      ASSERT_FALSE(::testing::Test::HasFailure()) << name << " t=" << t;
    }
  }
  // The raw estimator holds its last message instead.
  RawEstimator raw;
  const LeaderMeasurement z = exact(s0, 0.0);
  raw.step(0.0, &z);
  raw.step(3.0, nullptr);
  expectStateNear(raw.state(), s0, 0.0);
}

TEST(EstimatorContract, LateMessageIsExtrapolatedToTheTick) {
  const LeaderState s{{0.5, 0.5, 1.0}, {0.22, -0.8}};
  // First message late by 0.3 s, for every estimator: the initial state is
  // the message brought forward to t.
  for (auto& est : allEstimators()) {
    const LeaderMeasurement z = exact(s, 0.7);
    est->step(1.0, &z);
    expectStateNear(est->state(), predictUnicycle(s, 0.3), 1e-12);
  }
  // Raw: a later late message replaces the state by its extrapolation.
  RawEstimator raw;
  const LeaderMeasurement z1 = exact(s, 0.0);
  raw.step(0.0, &z1);
  const LeaderState s2{{3.0, -1.0, -2.0}, {0.1, 0.3}};
  const LeaderMeasurement z2 = exact(s2, 1.5);
  raw.step(2.0, &z2);
  expectStateNear(raw.state(), predictUnicycle(s2, 0.5), 1e-12);

  // SVSF with the switching gain lands exactly on the fused measurement, so
  // it shows the extrapolation directly: a stale fix 0.4 s old must put the
  // estimate where the leader is now, not where it was.
  SvsfParams p;
  p.gain = "sign";
  SvsfEstimator svsf(p);
  const LeaderMeasurement z3 = exact(s, 0.0);
  svsf.step(0.0, &z3);
  const LeaderState moved{{0.9, 0.3, 0.8}, {0.2, -0.5}};
  const LeaderMeasurement z4 = exact(moved, 0.6);
  svsf.step(1.0, &z4);
  expectStateNear(svsf.state(), predictUnicycle(moved, 0.4), 1e-12);

  // EKF on the true trajectory: a late but exact message has zero
  // innovation once extrapolated, so the estimate stays on the truth.
  EkfEstimator ekf{EkfParams{}};
  const LeaderMeasurement z5 = exact(s, 0.0);
  ekf.step(0.0, &z5);
  const LeaderMeasurement z6 = exact(predictUnicycle(s, 0.8), 0.8);
  ekf.step(1.2, &z6);
  expectStateNear(ekf.state(), predictUnicycle(s, 1.2), 1e-12);
}

TEST(EstimatorContract, OutOfOrderAndDuplicateMessagesAreIgnored) {
  const LeaderState s{{0.0, 0.0, 0.0}, {0.1, 0.1}};
  const LeaderState bogus{{9.0, 9.0, 3.0}, {-1.0, 2.0}};
  for (auto& est : allEstimators()) {
    const LeaderMeasurement z = exact(s, 1.0);
    est->step(1.0, &z);
    const LeaderMeasurement older = exact(bogus, 0.9);
    est->step(1.1, &older);  // older than the newest fused: ignored
    const LeaderMeasurement dup = exact(bogus, 1.0);
    est->step(1.2, &dup);  // same stamp as the newest fused: ignored
    // Raw holds, the model-based filters predict: either way no trace of
    // the bogus content.
    const LeaderState expected =
        std::string(est->name()) == "raw" ? s : predictUnicycle(s, 0.2);
    expectStateNear(est->state(), expected, 1e-12);
    // A newer message is fused again.
    const LeaderMeasurement newer = exact(bogus, 1.3);
    est->step(1.3, &newer);
    EXPECT_GT(std::abs(est->state().pose.x), 0.5) << est->name();
  }
}

// ------------------------------------------------------- angle wrapping ----

TEST(EstimatorAngles, NoTwoPiJumpWhenTheLeaderCrossesPi) {
  // Leader heading 3.0 rad turning left at 0.5 rad/s: crosses +pi -> -pi at
  // t = 0.28 s and again every 12.6 s. Exact broadcasts at 20 Hz, filters at
  // 100 Hz, 30 s.
  for (auto& est : allEstimators()) {
    LeaderState truth{{0.0, 0.0, 3.0}, {0.2, 0.5}};
    double prev_theta = truth.pose.theta;
    for (int k = 0; k <= 3000; ++k) {
      const double t = 0.01 * k;
      const LeaderMeasurement z = exact(truth, t);
      est->step(t, k % 5 == 0 ? &z : nullptr);
      const double th = est->state().pose.theta;
      ASSERT_GT(th, -kPi) << est->name();
      ASSERT_LE(th, kPi) << est->name();
      // Follows the truth (raw holds a message for up to 40 ms: 0.02 rad).
      const double tol = std::string(est->name()) == "raw" ? 0.021 : 1e-9;
      ASSERT_LT(std::abs(wrapToPi(th - truth.pose.theta)), tol)
          << est->name() << " t=" << t;
      ASSERT_LT(std::abs(est->state().pose.x - truth.pose.x), 0.01);
      // Never a 2 pi jump: one step turns by at most w * 50 ms.
      if (k > 0) {
        ASSERT_LE(std::abs(wrapToPi(th - prev_theta)), 0.5 * 0.05 + 1e-9)
            << est->name() << " t=" << t;
      }
      prev_theta = th;
      truth = predictUnicycle(truth, 0.01);
    }
  }
}

TEST(EstimatorAngles, CorrectionAcrossTheSeamMovesTheShortWay) {
  // Estimate at pi - 0.01, a measurement at -pi + 0.01: it is 0.02 rad
  // *ahead*, so the estimate must move forward by at most 0.02 rad (not
  // back by 2 pi - 0.02).
  SvsfParams sign_p;
  sign_p.gain = "sign";
  std::vector<std::unique_ptr<LeaderEstimator>> ests = allEstimators();
  ests.push_back(std::make_unique<SvsfEstimator>(sign_p));
  for (auto& est : ests) {
    const LeaderState s{{0.0, 0.0, kPi - 0.01}, {0.0, 0.0}};
    const LeaderMeasurement z0 = exact(s, 0.0);
    est->step(0.0, &z0);
    LeaderState across = s;
    across.pose.theta = -kPi + 0.01;
    const LeaderMeasurement z1 = exact(across, 0.05);
    est->step(0.05, &z1);
    const double moved = wrapToPi(est->state().pose.theta - (kPi - 0.01));
    EXPECT_GT(moved, 0.0) << est->name();
    EXPECT_LE(moved, 0.02 + 1e-12) << est->name();
    EXPECT_NEAR(est->state().pose.x, 0.0, 1e-12) << est->name();
  }
}

// ------------------------------------------------------ EKF covariance ----

TEST(Ekf, CovarianceGrowsInPredictionAndShrinksWithMeasurements) {
  const EkfParams p;
  EkfEstimator ekf(p);
  const LeaderState s{{0.0, 0.0, 0.4}, {0.15, 0.1}};
  const LeaderMeasurement z0 = exact(s, 0.0);
  ekf.step(0.0, &z0);
  // Initialised at the measurement covariance R.
  const Vec5 r2{p.r_xy_m * p.r_xy_m, p.r_xy_m * p.r_xy_m,
                p.r_theta_rad * p.r_theta_rad, p.r_v_mps * p.r_v_mps,
                p.r_w_radps * p.r_w_radps};
  for (int i = 0; i < 5; ++i)
    EXPECT_NEAR(ekf.covarianceDiagonal()[i], r2[i], 1e-15);

  // Prediction only: every variance strictly grows, by at least q dt.
  const Vec5 q{p.q_xy_m2ps, p.q_xy_m2ps, p.q_theta_rad2ps, p.q_v_m2ps3,
               p.q_w_rad2ps3};
  Vec5 prev = ekf.covarianceDiagonal();
  for (int k = 1; k <= 100; ++k) {
    ekf.step(0.01 * k, nullptr);
    const Vec5 now = ekf.covarianceDiagonal();
    for (int i = 0; i < 5; ++i)
      ASSERT_GE(now[i], prev[i] + q[i] * 0.01 * (1 - 1e-9)) << k << " " << i;
    prev = now;
  }

  // Each measurement shrinks every variance; repeated at 20 Hz they settle
  // below the measurement variance itself (the filter beats one message).
  LeaderState truth = predictUnicycle(s, 1.0);
  for (int k = 1; k <= 400; ++k) {
    const double t = 1.0 + 0.05 * k;
    truth = predictUnicycle(truth, 0.05);
    ekf.step(t, nullptr);  // predict to t
    const Vec5 before = ekf.covarianceDiagonal();
    const LeaderMeasurement z = exact(truth, t);
    ekf.step(t, &z);  // dt = 0: fuse only
    const Vec5 after = ekf.covarianceDiagonal();
    for (int i = 0; i < 5; ++i) ASSERT_LT(after[i], before[i]) << k << " " << i;
  }
  for (int i = 0; i < 5; ++i)
    EXPECT_LT(ekf.covarianceDiagonal()[i], r2[i]) << "component " << i;
}

}  // namespace
}  // namespace formsim::formation
