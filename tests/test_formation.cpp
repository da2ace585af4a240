// libs/formation: slot geometry, tracking error and its dynamics, the two
// control laws, saturation, closed-loop runs of the thesis's MATLAB case and
// the by-name factories.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/core/pose.h"
#include "formsim/core/rng.h"
#include "formsim/core/unicycle.h"
#include "formsim/formation/controller.h"
#include "formsim/formation/estimator.h"
#include "formsim/formation/registry.h"
#include "formsim/formation/slot.h"

namespace formsim::formation {
namespace {

// A random but well-conditioned configuration of leader, follower and slot.
struct RandomCase {
  Pose2 X_WL, X_WF;
  Twist2 u_L, u_F;
  Slot slot;
};

RandomCase randomCase(Rng& r) {
  RandomCase c;
  c.X_WL = {r.uniform(-5, 5), r.uniform(-5, 5), r.uniform(-kPi, kPi)};
  c.X_WF = {r.uniform(-5, 5), r.uniform(-5, 5), r.uniform(-kPi, kPi)};
  c.u_L = {r.uniform(-0.5, 1.5), r.uniform(-1.0, 1.0)};
  c.u_F = {r.uniform(-0.5, 1.5), r.uniform(-2.0, 2.0)};
  c.slot = {r.uniform(0.3, 3.0), r.uniform(-kPi, kPi), r.uniform(0.05, 0.5)};
  return c;
}

/// The follower pose whose offset point sits exactly on the slot's desired
/// point, for any follower heading thF.
Pose2 followerInPlace(const Pose2& X_WL, const Slot& slot, double thF) {
  const Point2 c = desiredPoint_W(X_WL, slot);
  return {c.x - slot.offset_m * std::cos(thF),
          c.y - slot.offset_m * std::sin(thF), thF};
}

// ------------------------------------------------------------ geometry ----

TEST(SlotGeometry, BearingPiIsStraightBehind) {
  const Pose2 X_WL{1.0, 2.0, 0.6};
  const Slot slot{1.5, kPi, 0.2};
  const Point2 c = desiredPoint_W(X_WL, slot);
  // 1.5 m behind along the heading; 1e-12 m: one rotation of O(1) numbers.
  EXPECT_NEAR(c.x, 1.0 - 1.5 * std::cos(0.6), 1e-12);
  EXPECT_NEAR(c.y, 2.0 - 1.5 * std::sin(0.6), 1e-12);
}

TEST(SlotGeometry, BearingHalfPiIsOnTheLeft) {
  const Pose2 X_WL{-1.0, 0.5, -2.0};
  const Slot slot{2.0, kPi / 2, 0.2};
  const Point2 c = desiredPoint_W(X_WL, slot);
  // The leader's left is its heading turned +90 deg: (-sin th, cos th).
  EXPECT_NEAR(c.x, -1.0 - 2.0 * std::sin(-2.0), 1e-12);
  EXPECT_NEAR(c.y, 0.5 + 2.0 * std::cos(-2.0), 1e-12);
  // Cross product heading x (c - p_L) > 0 means left.
  const double cross =
      std::cos(-2.0) * (c.y - 0.5) - std::sin(-2.0) * (c.x + 1);
  EXPECT_GT(cross, 1.9);
}

TEST(SlotGeometry, ThesisBearingIsBehindRight) {
  // psi = 7 pi / 6 (thesis): x_d = 1.5 cos 210 deg < 0, y_d = -0.75 < 0.
  const Point2 p = Slot{1.5, 7 * kPi / 6, 0.2}.p_L();
  EXPECT_NEAR(p.x, -1.5 * std::sqrt(3.0) / 2, 1e-12);
  EXPECT_NEAR(p.y, -0.75, 1e-12);
}

TEST(SlotGeometry, OffsetPointIsAheadOfTheAxle) {
  const Point2 o = offsetPoint_W({1.0, 1.0, kPi / 2}, 0.2);
  EXPECT_NEAR(o.x, 1.0, 1e-15);
  EXPECT_NEAR(o.y, 1.2, 1e-15);
}

TEST(TrackingErrorTest, ZeroWhenTheOffsetPointIsOnTheDesiredPoint) {
  Rng r(101);
  for (int i = 0; i < 1000; ++i) {
    const RandomCase c = randomCase(r);
    const Pose2 X_WF = followerInPlace(c.X_WL, c.slot, c.X_WF.theta);
    const TrackingError e = trackingError(c.X_WL, c.u_L, X_WF, c.slot);
    // Positions up to ~8 m: the residual is rounding, a few 1e-15 m.
    ASSERT_NEAR(e.x_e, 0.0, 1e-12) << i;
    ASSERT_NEAR(e.y_e, 0.0, 1e-12) << i;
    ASSERT_NEAR(e.norm(), 0.0, 1e-12) << i;
  }
}

TEST(TrackingErrorTest, MeasureSlotReturnsTheSlotWhenInPlace) {
  Rng r(102);
  for (int i = 0; i < 1000; ++i) {
    const RandomCase c = randomCase(r);
    const Pose2 X_WF = followerInPlace(c.X_WL, c.slot, c.X_WF.theta);
    const SlotMeasure m = measureSlot(c.X_WL, X_WF, c.slot.offset_m);
    // l >= 0.3 m here, so the bearing is well defined; 1e-12 as above.
    ASSERT_NEAR(m.separation_m, c.slot.separation_m, 1e-12) << i;
    ASSERT_NEAR(wrapToPi(m.bearing_rad - c.slot.bearing_rad), 0.0, 1e-12) << i;
    ASSERT_GT(m.bearing_rad, -kPi);
    ASSERT_LE(m.bearing_rad, kPi);
  }
}

TEST(TrackingErrorTest, EqualsRotatedDifferenceAndFeedForwardTerms) {
  Rng r(103);
  for (int i = 0; i < 1000; ++i) {
    const RandomCase c = randomCase(r);
    const TrackingError e = trackingError(c.X_WL, c.u_L, c.X_WF, c.slot);
    const Point2 cW = desiredPoint_W(c.X_WL, c.slot);
    const Point2 oW = offsetPoint_W(c.X_WF, c.slot.offset_m);
    // e = R(thF)^T (c - o_F), computed here as a rotation by -thF.
    const Point2 ref = rotate({cW.x - oW.x, cW.y - oW.y}, -c.X_WF.theta);
    ASSERT_NEAR(e.x_e, ref.x, 1e-12) << i;
    ASSERT_NEAR(e.y_e, ref.y, 1e-12) << i;
    ASSERT_NEAR(e.alpha, wrapToPi(c.X_WL.theta - c.X_WF.theta), 1e-15) << i;
    ASSERT_GT(e.alpha, -kPi);
    ASSERT_LE(e.alpha, kPi);
    const Point2 pd = c.slot.p_L();
    ASSERT_NEAR(e.a, c.u_L.v - pd.y * c.u_L.w, 1e-15) << i;
    ASSERT_NEAR(e.b, pd.x * c.u_L.w, 1e-15) << i;
    ASSERT_EQ(e.d, c.slot.offset_m);
    ASSERT_NEAR(e.norm(), std::hypot(ref.x, ref.y), 1e-12);
  }
}

TEST(TrackingErrorTest, UsesFollowerHeadingNotLeaderHeading) {
  // Thesis eq. 2-13 prints R(thL); with the leader turned 90 deg and the
  // follower not, the error must still be expressed in F.
  const Pose2 X_WL{0.0, 0.0, kPi / 2};
  const Pose2 X_WF{-0.2, -3.0, 0.0};  // o_F = (0, -3)
  const Slot slot{1.0, kPi, 0.2};     // c = (0, -1)
  const TrackingError e = trackingError(X_WL, {}, X_WF, slot);
  EXPECT_NEAR(e.x_e, 0.0, 1e-12);
  EXPECT_NEAR(e.y_e, 2.0, 1e-12);  // c is 2 m to the follower's left
}

// ------------------------------------------------------ error dynamics ----

/// Tracking error with both robots moved as unicycles for t seconds.
TrackingError errorAt(const RandomCase& c, double t) {
  return trackingError(integrateUnicycle(c.X_WL, c.u_L, t), c.u_L,
                       integrateUnicycle(c.X_WF, c.u_F, t), c.slot);
}

/// Central difference of (x_e, y_e). With h = 1e-5 s the truncation error is
/// h^2/6 |e'''| ~ 1e-10 and the rounding eps |e| / h ~ 5e-10 for |e| ~ 20 m.
Point2 numericalRate(const RandomCase& c, double h = 1e-5) {
  const TrackingError ep = errorAt(c, h), em = errorAt(c, -h);
  return {(ep.x_e - em.x_e) / (2 * h), (ep.y_e - em.y_e) / (2 * h)};
}

constexpr double kRateTol = 1e-7;  // ~100x the expected FD error above

TEST(ErrorRate, MatchesFiniteDifferenceOfTrackingError) {
  Rng r(201);
  for (int i = 0; i < 2000; ++i) {
    const RandomCase c = randomCase(r);
    const TrackingError e = errorAt(c, 0.0);
    const Point2 analytic = errorRate(e, c.u_F);
    const Point2 numeric = numericalRate(c);
    ASSERT_NEAR(analytic.x, numeric.x, kRateTol) << i;
    ASSERT_NEAR(analytic.y, numeric.y, kRateTol) << i;
  }
}

TEST(ErrorRate, ThesisPrintedSignsDoNotMatch) {
  // Thesis eq. 2-14 as printed: ydot = a sin(alpha) - b cos(alpha) - ...
  // (xdot is printed correctly). It differs from the truth by 2 b cos(alpha),
  // so wherever that is not tiny the printed model must disagree with the
  // finite difference by far more than kRateTol.
  Rng r(202);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const RandomCase c = randomCase(r);
    const TrackingError e = errorAt(c, 0.0);
    const double b_cos = e.b * std::cos(e.alpha);
    if (std::abs(b_cos) < 1e-2) continue;  // w_L x_d cos(alpha) ~ 0
    ++checked;
    const double ydot_thesis =
        e.a * std::sin(e.alpha) - b_cos - c.u_F.w * (e.d + e.x_e);
    const Point2 numeric = numericalRate(c);
    ASSERT_NEAR(std::abs(ydot_thesis - numeric.y), 2 * std::abs(b_cos),
                kRateTol)
        << i;
    ASSERT_GT(std::abs(ydot_thesis - numeric.y), 1e3 * kRateTol) << i;
  }
  EXPECT_GT(checked, 1000);  // the filter must not have skipped everything
}

TEST(ErrorRate, ThesisPrintedSignsAgreeWhenLeaderDoesNotTurn) {
  // With w_L = 0 the b terms vanish and the printed 2-14 is right: this
  // pins the difference above on the b terms alone.
  Rng r(203);
  for (int i = 0; i < 200; ++i) {
    RandomCase c = randomCase(r);
    c.u_L.w = 0.0;
    const TrackingError e = errorAt(c, 0.0);
    ASSERT_EQ(e.b, 0.0);
    const double ydot_thesis = e.a * std::sin(e.alpha) -
                               e.b * std::cos(e.alpha) -
                               c.u_F.w * (e.d + e.x_e);
    ASSERT_NEAR(ydot_thesis, numericalRate(c).y, kRateTol) << i;
  }
}

// ------------------------------------------------------------ Lyapunov ----

/// Scale of the terms that cancel in Vdot, for a relative tolerance that is
/// meaningful when the result itself is small.
double vdotScale(const TrackingError& e, const Twist2& u) {
  return (std::abs(e.x_e) + std::abs(e.y_e)) *
         (std::abs(e.a) + std::abs(e.b) + std::abs(u.v) +
          std::abs(u.w) * (e.d + std::abs(e.x_e) + std::abs(e.y_e)));
}

TEST(LyapunovLaw, VdotIsMinusK1Xe2MinusK2Ye2) {
  Rng r(301);
  for (int i = 0; i < 5000; ++i) {
    const RandomCase c = randomCase(r);
    const LyapunovParams p{r.uniform(0.1, 20.0), r.uniform(0.1, 20.0)};
    const TrackingError e = trackingError(c.X_WL, c.u_L, c.X_WF, c.slot);
    const Twist2 u = lyapunovLaw(e, p);
    const Point2 ed = errorRate(e, u);
    const double vdot = e.x_e * ed.x + e.y_e * ed.y;
    const double expected = -p.k1 * e.x_e * e.x_e - p.k2 * e.y_e * e.y_e;
    // Relative 1e-9 of the largest of |expected| and the cancelling terms.
    ASSERT_NEAR(vdot, expected,
                1e-9 * std::max(std::abs(expected), vdotScale(e, u)))
        << i;
    ASSERT_LT(vdot, 0.0) << i;  // strictly negative off the origin
  }
}

TEST(LyapunovLaw, ThesisPrintedLawDoesNotGiveTheDecay) {
  // Thesis 3-18 as printed: v_F = a cos(alpha) + b sin(alpha) + k1 x_e. Under
  // the true dynamics Vdot picks up -2 b sin(alpha) x_e.
  Rng r(302);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const RandomCase c = randomCase(r);
    const LyapunovParams p{10.0, 10.0};
    const TrackingError e = trackingError(c.X_WL, c.u_L, c.X_WF, c.slot);
    const double extra = -2 * e.b * std::sin(e.alpha) * e.x_e;
    if (std::abs(extra) < 1e-2) continue;
    ++checked;
    Twist2 u = lyapunovLaw(e, p);
    u.v += 2 * e.b * std::sin(e.alpha);  // turn the corrected law into 3-18
    const Point2 ed = errorRate(e, u);
    const double vdot = e.x_e * ed.x + e.y_e * ed.y;
    const double expected = -p.k1 * e.x_e * e.x_e - p.k2 * e.y_e * e.y_e;
    ASSERT_NEAR(vdot - expected, extra, 1e-9 * vdotScale(e, u)) << i;
  }
  EXPECT_GT(checked, 1000);
}

// ------------------------------------------------ feedback linearisation ----

TEST(FeedbackLinearizationLaw, ErrorDecaysExactlyLinearly) {
  Rng r(401);
  int checked = 0;
  for (int i = 0; i < 5000; ++i) {
    const RandomCase c = randomCase(r);
    const FeedbackLinearizationParams p{r.uniform(0.1, 5.0), 0.02};
    const TrackingError e = trackingError(c.X_WL, c.u_L, c.X_WF, c.slot);
    if (std::abs(e.d + e.x_e) < p.min_denominator_m) continue;
    ++checked;
    const Twist2 u = feedbackLinearizationLaw(e, p);
    const Point2 ed = errorRate(e, u);
    // 1e-9 absolute, relative to the size of the command (|w| can reach
    // |a sin + b cos + alpha0 y_e| / 0.02 ~ 1e3 rad/s near the clamp).
    const double tol = 1e-9 * std::max(1.0, std::abs(u.v) + std::abs(u.w));
    ASSERT_NEAR(ed.x, -p.alpha0 * e.x_e, tol) << i;
    ASSERT_NEAR(ed.y, -p.alpha0 * e.y_e, tol) << i;
  }
  EXPECT_GT(checked, 4500);
}

TEST(FeedbackLinearizationLaw, ExactAtTheClampBoundary) {
  // |d + x_e| == min_denominator_m exactly, both sides: still exact decay.
  const FeedbackLinearizationParams p{1.0, 0.02};
  for (double side : {+1.0, -1.0}) {
    TrackingError e;
    e.d = 0.25;
    e.x_e = -e.d + side * 0.02;
    e.y_e = 0.3;
    e.setAlpha(0.4);
    e.a = 0.8;
    e.b = -0.3;
    const Point2 ed = errorRate(e, feedbackLinearizationLaw(e, p));
    EXPECT_NEAR(ed.x, -p.alpha0 * e.x_e, 1e-9);
    EXPECT_NEAR(ed.y, -p.alpha0 * e.y_e, 1e-9);
  }
}

TrackingError nearSingular(double den) {
  TrackingError e;
  e.d = 0.2;
  e.x_e = -e.d + den;  // d + x_e == den (exactly for den == 0)
  e.y_e = 0.5;
  e.setAlpha(0.3);
  e.a = 1.0;
  e.b = 0.4;
  return e;
}

TEST(FeedbackLinearizationLaw, FiniteBoundedAndSignRuleAtSingularity) {
  const FeedbackLinearizationParams p{1.0, 0.02};
  const TrackingError e0 = nearSingular(0.0);
  ASSERT_EQ(e0.d + e0.x_e, 0.0);
  const double num =
      e0.a * std::sin(e0.alpha) + e0.b * std::cos(e0.alpha) + p.alpha0 * e0.y_e;
  ASSERT_GT(num, 0.5);  // a clearly non-zero numerator for the sign checks
  // Bound: |w| <= |num| / min_denominator_m, |v| <= |a| + |b| + alpha0 |x_e|
  // + |w| |y_e|; 1e-12 relative slack for rounding.
  const double w_bound = std::abs(num) / p.min_denominator_m * (1 + 1e-12);
  for (double den :
       {0.0, 1e-15, -1e-15, 1e-6, -1e-6, 0.01, -0.01, 0.0199, -0.0199}) {
    const TrackingError e = nearSingular(den);
    const Twist2 u = feedbackLinearizationLaw(e, p);
    ASSERT_TRUE(std::isfinite(u.v) && std::isfinite(u.w)) << den;
    EXPECT_LE(std::abs(u.w), w_bound) << den;
    EXPECT_LE(std::abs(u.v),
              (std::abs(e.a) + std::abs(e.b) + p.alpha0 * std::abs(e.x_e) +
               std::abs(u.w) * std::abs(e.y_e)) *
                  (1 + 1e-12))
        << den;
    // Sign rule (header): the denominator becomes sign(d + x_e) * min, with
    // + for exactly 0, so w = num / (+-min) inside the clamp.
    const double expected_den =
        (e.d + e.x_e) < 0.0 ? -p.min_denominator_m : p.min_denominator_m;
    EXPECT_NEAR(u.w, num / expected_den, 1e-12 * std::abs(num / expected_den))
        << den;
  }
  EXPECT_GT(feedbackLinearizationLaw(nearSingular(0.0), p).w, 0.0);
  EXPECT_LT(feedbackLinearizationLaw(nearSingular(-1e-15), p).w, 0.0);
}

TEST(FeedbackLinearizationLaw, ContinuousFromEitherSideOfTheClamp) {
  // At |d + x_e| = min the clamped and unclamped formulas meet: approaching
  // from outside and inside gives the same command to O(step). The step is
  // 1e-12 m, so 1e-8 (relative to |w| ~ 60 rad/s) is loose but still far
  // below the jump a wrong clamp value would make.
  const FeedbackLinearizationParams p{1.0, 0.02};
  for (double side : {+1.0, -1.0}) {
    const Twist2 out =
        feedbackLinearizationLaw(nearSingular(side * (0.02 + 1e-12)), p);
    const Twist2 in =
        feedbackLinearizationLaw(nearSingular(side * (0.02 - 1e-12)), p);
    EXPECT_NEAR(out.w, in.w, 1e-8 * std::abs(in.w)) << side;
    EXPECT_NEAR(out.v, in.v, 1e-8 * std::abs(in.v)) << side;
  }
  // Within the clamp on one side, w is constant and v moves only through
  // alpha0 x_e: den = 0 and den = 1e-15 give the same command.
  const Twist2 at0 = feedbackLinearizationLaw(nearSingular(0.0), p);
  const Twist2 at_plus = feedbackLinearizationLaw(nearSingular(1e-15), p);
  EXPECT_NEAR(at0.w, at_plus.w, 1e-12 * std::abs(at0.w));
  EXPECT_NEAR(at0.v, at_plus.v, 1e-12);
}

// ---------------------------------------------------------- saturation ----

double wheelSpeed(const Twist2& u, const SaturationParams& p, double sign) {
  return std::abs(u.v + sign * u.w * 0.5 * p.wheel_separation_m) /
         p.wheel_radius_m;
}

TEST(Saturate, KeepsCurvatureAndRespectsEveryLimit) {
  Rng r(501);
  const SaturationParams p;  // Burger defaults
  for (int i = 0; i < 10000; ++i) {
    const Twist2 u{r.uniform(-2.0, 2.0), r.uniform(-10.0, 10.0)};
    const Twist2 s = saturate(u, p);
    // Limits, with 1e-12 relative slack for the scaling multiplication.
    const double slack = 1 + 1e-12;
    ASSERT_LE(std::abs(s.v), p.max_v_mps * slack) << i;
    ASSERT_LE(std::abs(s.w), p.max_w_radps * slack) << i;
    ASSERT_LE(wheelSpeed(s, p, +1), p.max_wheel_radps * slack) << i;
    ASSERT_LE(wheelSpeed(s, p, -1), p.max_wheel_radps * slack) << i;
    // Same direction of motion and turn, same curvature: s = k u, k in (0,1].
    ASSERT_EQ(std::signbit(s.v), std::signbit(u.v)) << i;
    ASSERT_EQ(std::signbit(s.w), std::signbit(u.w)) << i;
    ASSERT_NEAR(s.v * u.w - s.w * u.v, 0.0, 1e-12 * std::abs(u.v * u.w) + 1e-15)
        << i;
    const double k = s.v / u.v;
    ASSERT_GT(k, 0.0);
    ASSERT_LE(k, 1.0);
    // Not over-conservative: if anything was violated, the binding limit is
    // met with equality (the largest admissible common factor).
    const double worst =
        std::max({std::abs(u.v) / p.max_v_mps, std::abs(u.w) / p.max_w_radps,
                  wheelSpeed(u, p, +1) / p.max_wheel_radps,
                  wheelSpeed(u, p, -1) / p.max_wheel_radps});
    if (worst > 1.0) {
      ASSERT_NEAR(k, 1.0 / worst, 1e-12) << i;
    }
  }
}

TEST(Saturate, ClosedFormBurgerValues) {
  const SaturationParams p;
  // Straight: v limit 0.22 (also the wheel limit 6.667 * 0.033).
  EXPECT_NEAR(saturate({1.0, 0.0}, p).v, 0.22, 1e-12);
  // Pure spin: the wheel limit binds before max_w: w = 0.22 / 0.08 = 2.75.
  const Twist2 spin = saturate({0.0, -10.0}, p);
  EXPECT_EQ(spin.v, 0.0);
  EXPECT_NEAR(spin.w, -2.75, 1e-12);
}

TEST(Saturate, IdentityWithinLimitsOrDisabled) {
  const SaturationParams p;
  // Well within every limit: bit-identical.
  for (const Twist2 u : {Twist2{0.1, 0.5}, Twist2{-0.05, -1.0}, Twist2{0, 0},
                         Twist2{0.22, 0.0}}) {
    const Twist2 s = saturate(u, p);
    EXPECT_EQ(s.v, u.v);
    EXPECT_EQ(s.w, u.w);
  }
  SaturationParams off;
  off.enabled = false;
  const Twist2 big{16.5, 209.9};  // the thesis's first Lyapunov command
  EXPECT_EQ(saturate(big, off).v, big.v);
  EXPECT_EQ(saturate(big, off).w, big.w);
}

// ---------------------------------------------------------- closed loop ----

struct LoopResult {
  double initial_error_m = 0.0;
  double settle_time_s = -1.0;  ///< first t after which error < threshold
  double final_error_m = 0.0;
};

enum class Law { kLyapunov, kFeedbackLinearization, kThesisLyapunov };

/// The thesis's MATLAB case: both robots integrated exactly along their arcs
/// at 1 ms with the command held over each step (zero-order hold).
LoopResult runThesisCase(Law law, double threshold_m, double duration_s) {
  Pose2 X_WL{0, 0, 0}, X_WF{-3, -5, 0};
  const Twist2 u_L{1.25, 0.4};
  const Slot slot{1.5, 7 * kPi / 6, 0.2};
  const LyapunovParams lp{10.0, 10.0};
  const FeedbackLinearizationParams fp{1.0, 0.02};
  const double dt = 1e-3;
  const auto n = static_cast<int>(std::lround(duration_s / dt));
  LoopResult res;
  double last_above = -1.0;
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt;
    const TrackingError e = trackingError(X_WL, u_L, X_WF, slot);
    if (k == 0) res.initial_error_m = e.norm();
    if (!(e.norm() < threshold_m)) last_above = t;
    res.final_error_m = e.norm();
    Twist2 u;
    switch (law) {
      case Law::kLyapunov:
        u = lyapunovLaw(e, lp);
        break;
      case Law::kFeedbackLinearization:
        u = feedbackLinearizationLaw(e, fp);
        break;
      case Law::kThesisLyapunov:  // 3-18 as printed: + b sin(alpha) in v_F
        u = lyapunovLaw(e, lp);
        u.v += 2 * e.b * std::sin(e.alpha);
        break;
    }
    X_WL = integrateUnicycle(X_WL, u_L, dt);
    X_WF = integrateUnicycle(X_WF, u, dt);
  }
  res.settle_time_s = last_above < 0 ? 0.0 : last_above + dt;
  if (last_above >= duration_s) res.settle_time_s = -1.0;  // never settled
  return res;
}

TEST(ClosedLoop, ThesisMatlabCaseLyapunov) {
  const LoopResult r = runThesisCase(Law::kLyapunov, 0.02, 10.0);
  // docs/control_laws.md: initial error ~4.51 m (+-0.01), under 2 cm from ~0.54
  // s
  // (+-0.04 s covers the 1 ms sampling and the thesis's "0.53 s").
  EXPECT_NEAR(r.initial_error_m, 4.51, 0.01);
  EXPECT_NEAR(r.settle_time_s, 0.54, 0.04);
  // And it keeps converging: exp(-10 t) leaves nothing after 10 s.
  EXPECT_LT(r.final_error_m, 1e-6);
}

TEST(ClosedLoop, ThesisMatlabCaseFeedbackLinearization) {
  const LoopResult r = runThesisCase(Law::kFeedbackLinearization, 0.01, 20.0);
  // Under 1 cm from ~6.1 s (+-0.2 s): 4.51 exp(-t) = 0.01 at t = 6.11 s.
  EXPECT_NEAR(r.initial_error_m, 4.51, 0.01);
  EXPECT_NEAR(r.settle_time_s, 6.1, 0.2);
  // Exact exponential decay: 4.507 exp(-20) = 9.3e-9 m; the 1 ms hold adds
  // an O(dt) relative error, so allow a factor 2.
  EXPECT_LT(r.final_error_m, 2 * 4.51 * std::exp(-20.0));
}

TEST(ClosedLoop, ThesisPrintedLyapunovLawLeavesAResidual) {
  // With 3-18's sign slip the follower settles ~3.9 cm off (x_e = -2 b
  // sin(alpha) / k1 with b = -0.52 m/s, alpha = 0.38 rad): never under 2 cm.
  const LoopResult r = runThesisCase(Law::kThesisLyapunov, 0.02, 10.0);
  EXPECT_LT(r.settle_time_s, 0.0);
  EXPECT_NEAR(r.final_error_m, 0.0387, 0.002);
}

TEST(ClosedLoop, SaturatedLyapunovFollowsASlowLeader) {
  // Burger limits on, default gains (k1 = 5, k2 = 1.5), a leader at 0.1 m/s
  // well inside them: the error goes from 0.83 m to below 1 mm in 30 s.
  Pose2 X_WL{0, 0, 0}, X_WF{-1.5, 0.6, 0.3};
  const Twist2 u_L{0.1, 0.05};
  const Slot slot{0.8, kPi, 0.2};
  const SaturationParams sat;
  const LyapunovParams lp;
  double max_v = 0.0, err = 0.0;
  for (int k = 0; k <= 30000; ++k) {
    const TrackingError e = trackingError(X_WL, u_L, X_WF, slot);
    err = e.norm();
    const Twist2 u = saturate(lyapunovLaw(e, lp), sat);
    max_v = std::max(max_v, std::abs(u.v));
    X_WL = integrateUnicycle(X_WL, u_L, 1e-3);
    X_WF = integrateUnicycle(X_WF, u, 1e-3);
  }
  EXPECT_LT(err, 1e-3);
  EXPECT_LE(max_v, sat.max_v_mps * (1 + 1e-12));
}

// ------------------------------------------------------------ factories ----

TEST(Factory, ControllersByName) {
  const std::vector<std::string> expected{"lyapunov", "feedback_linearization",
                                          "kanayama", "separation_separation"};
  EXPECT_EQ(controllers().names(), expected);
  ParamBook p;
  p.get<LyapunovParams>("lyapunov") = {3.0, 7.0};
  p.get<FeedbackLinearizationParams>("feedback_linearization") = {2.5, 0.05};
  ControlInput in;
  TrackingError& e = in.error;
  e.x_e = 0.3;
  e.y_e = -0.4;
  e.setAlpha(0.2);
  e.a = 0.5;
  e.b = 0.1;
  for (const std::string name : {"lyapunov", "feedback_linearization"}) {
    const auto c = controllers().make(name, p);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->name(), name);
    // The controller applies its own law with the parameters given.
    const Twist2 u = c->command(in);
    const Twist2 ref =
        name == "lyapunov"
            ? lyapunovLaw(e, p.get<LyapunovParams>("lyapunov"))
            : feedbackLinearizationLaw(e, p.get<FeedbackLinearizationParams>(
                                              "feedback_linearization"));
    EXPECT_EQ(u.v, ref.v) << name;
    EXPECT_EQ(u.w, ref.w) << name;
  }
  // Different parameters give a different command (the params are not
  // ignored).
  EXPECT_NE(controllers().make("lyapunov", p)->command(in).v,
            controllers().make("lyapunov", ParamBook{})->command(in).v);
}

TEST(Factory, UnknownControllerThrowsNamingIt) {
  try {
    controllers().make("pid", ParamBook{});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("'pid'"), std::string::npos)
        << ex.what();
  }
  EXPECT_THROW(controllers().make("Lyapunov", ParamBook{}),
               std::invalid_argument);  // names are exact
  EXPECT_THROW(controllers().make("", ParamBook{}), std::invalid_argument);
}

TEST(Factory, EstimatorsByName) {
  const std::vector<std::string> expected{"svsf", "ekf", "raw"};
  EXPECT_EQ(estimators().names(), expected);
  ParamBook p;
  p.get<EkfParams>("ekf").r_xy_m = 0.3;
  for (const std::string& name : estimators().names()) {
    const auto est = estimators().make(name, p);
    ASSERT_NE(est, nullptr);
    EXPECT_EQ(est->name(), name);
    EXPECT_FALSE(est->initialized());
  }
  // The EKF gets its parameters: after the first measurement P = R.
  auto ekf = estimators().make("ekf", p);
  LeaderMeasurement z;
  ekf->step(0.0, &z);
  const auto* typed = dynamic_cast<const EkfEstimator*>(ekf.get());
  ASSERT_NE(typed, nullptr);
  EXPECT_NEAR(typed->covarianceDiagonal()[0], 0.09, 1e-15);
}

TEST(Factory, UnknownEstimatorThrowsNamingIt) {
  try {
    estimators().make("ukf", ParamBook{});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("'ukf'"), std::string::npos)
        << ex.what();
  }
  EXPECT_THROW(estimators().make("SVSF", ParamBook{}), std::invalid_argument);
}

TEST(Factory, SaturationIsACommandFilter) {
  ParamBook p;
  const auto f = commandFilters().make("saturation", p);
  EXPECT_STREQ(f->name(), "saturation");
  const Twist2 u = f->filter(ControlInput{}, {1.0, 0.5});
  const Twist2 ref = saturate({1.0, 0.5}, SaturationParams{});
  EXPECT_EQ(u.v, ref.v);
  EXPECT_EQ(u.w, ref.w);
  EXPECT_NE(commandFilters().find("saturation"), nullptr);
  EXPECT_EQ(commandFilters().find("saturation")->section, "saturation");
}

TEST(Factory, EveryRegisteredSectionIsInTheBookOnce) {
  const ParamBook book;
  std::vector<std::string> expected;
  const auto add = [&expected](const auto& reg) {
    for (const auto& e : reg.entries())
      if (!e.section.empty() && std::find(expected.begin(), expected.end(),
                                          e.section) == expected.end())
        expected.push_back(e.section);
  };
  add(controllers());
  add(commandFilters());
  add(estimators());
  EXPECT_EQ(book.sections(), expected);
  for (const auto& s : book.sections()) EXPECT_NO_THROW(book.at(s)) << s;
  EXPECT_THROW(book.at("nope"), std::out_of_range);
  EXPECT_THROW(book.get<EkfParams>("svsf"), std::logic_error);
  // Copies are deep.
  ParamBook a;
  ParamBook b = a;
  b.get<LyapunovParams>("lyapunov").k1 = 42.0;
  EXPECT_NE(a.get<LyapunovParams>("lyapunov").k1, 42.0);
}

TEST(Factory, SvsfRejectsInvalidParameters) {
  SvsfParams p;
  p.gamma = 1.0;  // must be in (0, 1)
  EXPECT_THROW(SvsfEstimator{p}, std::invalid_argument);
  p.gamma = 0.0;
  EXPECT_THROW(SvsfEstimator{p}, std::invalid_argument);
  p = SvsfParams{};
  p.psi_theta_rad = 0.0;  // boundary layers must be > 0
  EXPECT_THROW(SvsfEstimator{p}, std::invalid_argument);
  EXPECT_NO_THROW(SvsfEstimator{SvsfParams{}});
}

}  // namespace
}  // namespace formsim::formation
