// libs/formation: the Kanayama and separation-separation (l-l) laws, as
// their followers get them (a ControlInput), and the controller registry.
//
// - closed forms: what each law commands in states where the answer is
//   known by hand;
// - Lyapunov derivatives on random states, from the error dynamics written
//   out here and by central finite differences of exactly integrated arcs;
// - convergence from seeded random starts (exact unicycle arcs at 1 ms,
//   command held over each step, no saturation), including the residual
//   Kanayama's law keeps when the slot pose is not a unicycle path;
// - the registry and the parameter book.
// docs/control_laws.md derives the equations checked here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/core/params.h"
#include "formsim/core/pose.h"
#include "formsim/core/unicycle.h"
#include "formsim/formation/control.h"
#include "formsim/formation/controller.h"
#include "formsim/formation/kanayama.h"
#include "formsim/formation/registry.h"
#include "formsim/formation/separation_separation.h"
#include "formsim/formation/slot.h"

namespace formsim::formation {
namespace {

constexpr double kDt = 1e-3;  // integration and control period [s]

double uniform(std::mt19937& g, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(g);
}

LeaderEstimate estimateOf(const Pose2& X, const Twist2& u) {
  LeaderEstimate e;
  e.valid = true;
  e.pose = X;
  e.twist = u;
  e.cos_th = std::cos(X.theta);
  e.sin_th = std::sin(X.theta);
  return e;
}

/// The ControlInput a follower at X_WF assembles for `slot` behind `leader`
/// (and, for l-l, `second` at distance l2), as the follower component does.
ControlInput inputFor(const Pose2& X_WF, const LeaderEstimate& leader,
                      const Slot& slot,
                      const LeaderEstimate& second = LeaderEstimate{},
                      double l2 = 0.0) {
  ControlInput in;
  in.dt_s = kDt;
  in.pose = X_WF;
  in.cos_th = std::cos(X_WF.theta);
  in.sin_th = std::sin(X_WF.theta);
  in.leader = leader;
  in.second = second;
  in.second_separation_m = l2;
  in.slot = slot;
  in.p_L = slot.p_L();
  updateTrackingError(in);
  return in;
}

Point2 controlPoint(const Pose2& X, double d) {
  return {X.x + d * std::cos(X.theta), X.y + d * std::sin(X.theta)};
}

/// z component of a x b.
double cross(const Point2& a, const Point2& b) { return a.x * b.y - a.y * b.x; }
Point2 minus(const Point2& a, const Point2& b) {
  return {a.x - b.x, a.y - b.y};
}
double dist(const Point2& a, const Point2& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

// ============================================================ Kanayama ====

/// Kanayama's reference: the axle-centre pose r = c - d (cos thL, sin thL),
/// heading thL, written independently of kanayama.cpp.
Pose2 kanayamaReference(const Pose2& X_WL, const Slot& slot) {
  const Point2 c = desiredPoint_W(X_WL, slot);
  return {c.x - slot.offset_m * std::cos(X_WL.theta),
          c.y - slot.offset_m * std::sin(X_WL.theta), X_WL.theta};
}

/// The error dynamics of Kanayama's errors under command u (see
/// docs/control_laws.md): the reference moves at (v_r, b') in frame L and
/// turns at w_r.
struct KanayamaRate {
  double x, y, theta;
};
KanayamaRate kanayamaRate(const KanayamaError& e, const Twist2& u) {
  const double c = std::cos(e.theta_e), s = std::sin(e.theta_e);
  return {u.w * e.y_e - u.v + e.v_r * c - e.b * s,
          -u.w * e.x_e + e.v_r * s + e.b * c, e.w_r - u.w};
}

double kanayamaV(const KanayamaError& e, const KanayamaParams& p) {
  return 0.5 * (e.x_e * e.x_e + e.y_e * e.y_e) +
         (1.0 - std::cos(e.theta_e)) / p.k_y;
}

TEST(Kanayama, ZeroErrorGivesExactlyTheReferenceTwist) {
  const KanayamaParams p;
  std::mt19937 g(11);
  for (int i = 0; i < 50; ++i) {
    KanayamaError e;
    e.v_r = uniform(g, -1.0, 1.0);
    e.w_r = uniform(g, -1.0, 1.0);
    e.b = uniform(g, -1.0, 1.0);  // b' does not enter the law
    const Twist2 u = kanayamaLaw(e, p);
    EXPECT_EQ(u.v, e.v_r);
    EXPECT_EQ(u.w, e.w_r);
  }
}

TEST(Kanayama, PureErrorsGiveTheirOwnTerms) {
  KanayamaParams p;
  p.k_x = 1.7;
  p.k_y = 30.0;
  p.k_theta = 8.0;
  KanayamaError e;
  e.v_r = 0.4;
  e.w_r = -0.3;
  e.x_e = 0.25;  // along-track only: v = v_r + k_x x_e, w = w_r
  Twist2 u = kanayamaLaw(e, p);
  EXPECT_DOUBLE_EQ(u.v, 0.4 + 1.7 * 0.25);
  EXPECT_DOUBLE_EQ(u.w, -0.3);
  e.x_e = 0.0;
  e.y_e = -0.1;  // cross-track only: w = w_r + v_r k_y y_e
  u = kanayamaLaw(e, p);
  EXPECT_DOUBLE_EQ(u.v, 0.4);
  EXPECT_DOUBLE_EQ(u.w, -0.3 + 0.4 * 30.0 * -0.1);
  e.y_e = 0.0;
  e.theta_e = 0.3;  // heading only
  u = kanayamaLaw(e, p);
  EXPECT_DOUBLE_EQ(u.v, 0.4 * std::cos(0.3));
  EXPECT_DOUBLE_EQ(u.w, -0.3 + 0.4 * 8.0 * std::sin(0.3));
}

TEST(Kanayama, ErrorsAndFeedForwardFromTheControlInput) {
  std::mt19937 g(12);
  for (int i = 0; i < 200; ++i) {
    const Pose2 X_WL{uniform(g, -5, 5), uniform(g, -5, 5),
                     uniform(g, -kPi, kPi)};
    const Twist2 u_L{uniform(g, -0.5, 1.5), uniform(g, -1, 1)};
    const Pose2 X_WF{uniform(g, -5, 5), uniform(g, -5, 5),
                     uniform(g, -kPi, kPi)};
    const Slot slot{uniform(g, 0.3, 3), uniform(g, -kPi, kPi),
                    uniform(g, 0.05, 0.5)};
    const ControlInput in = inputFor(X_WF, estimateOf(X_WL, u_L), slot);
    const KanayamaError e = kanayamaError(in);
    const Pose2 rel = relative(X_WF, kanayamaReference(X_WL, slot));
    EXPECT_NEAR(e.x_e, rel.x, 1e-12);
    EXPECT_NEAR(e.y_e, rel.y, 1e-12);
    EXPECT_NEAR(e.theta_e, rel.theta, 1e-12);
    const Point2 pd = slot.p_L();
    EXPECT_NEAR(e.v_r, u_L.v - pd.y * u_L.w, 1e-15);
    EXPECT_EQ(e.w_r, u_L.w);
    EXPECT_NEAR(e.b, (pd.x - slot.offset_m) * u_L.w, 1e-15);
  }
}

TEST(Kanayama, OnTheReferenceTheControlPointIsOnTheSlotPoint) {
  // With the axle on r and the heading thL, the follower's control point is
  // the slot's desired point: the formation metrics measure the same thing
  // for every law. The command is then the reference twist.
  std::mt19937 g(13);
  const KanayamaParams p;
  for (int i = 0; i < 50; ++i) {
    const Pose2 X_WL{uniform(g, -5, 5), uniform(g, -5, 5),
                     uniform(g, -kPi, kPi)};
    const Twist2 u_L{uniform(g, 0, 1), uniform(g, -1, 1)};
    const Slot slot{uniform(g, 0.3, 3), uniform(g, -kPi, kPi), 0.2};
    const ControlInput in =
        inputFor(kanayamaReference(X_WL, slot), estimateOf(X_WL, u_L), slot);
    EXPECT_LT(in.error.norm(), 1e-12);
    const KanayamaError e = kanayamaError(in);
    const Twist2 u = KanayamaController(p).command(in);
    EXPECT_NEAR(u.v, e.v_r, 1e-10);
    EXPECT_NEAR(u.w, e.w_r, 1e-10);
  }
}

TEST(Kanayama, ErrorDynamicsMatchFiniteDifferencesOfExactArcs) {
  // The rates written in kanayamaRate (with b') against a central difference
  // of the errors when both robots move along their arcs for +-h.
  std::mt19937 g(14);
  const double h = 1e-5;
  for (int i = 0; i < 200; ++i) {
    const Pose2 X_WL{uniform(g, -5, 5), uniform(g, -5, 5), uniform(g, -3, 3)};
    const Twist2 u_L{uniform(g, -0.5, 1.5), uniform(g, -1, 1)};
    const Pose2 X_WF{uniform(g, -5, 5), uniform(g, -5, 5), uniform(g, -3, 3)};
    const Twist2 u_F{uniform(g, -0.5, 1.5), uniform(g, -2, 2)};
    const Slot slot{uniform(g, 0.3, 3), uniform(g, -kPi, kPi),
                    uniform(g, 0.05, 0.5)};
    const auto at = [&](double t) {
      return kanayamaError(
          inputFor(integrateUnicycle(X_WF, u_F, t),
                   estimateOf(integrateUnicycle(X_WL, u_L, t), u_L), slot));
    };
    const KanayamaError e0 = at(0.0), ep = at(h), em = at(-h);
    const KanayamaRate r = kanayamaRate(e0, u_F);
    EXPECT_NEAR((ep.x_e - em.x_e) / (2 * h), r.x, 1e-7);
    EXPECT_NEAR((ep.y_e - em.y_e) / (2 * h), r.y, 1e-7);
    EXPECT_NEAR(wrapToPi(ep.theta_e - em.theta_e) / (2 * h), r.theta, 1e-7);
  }
}

/// A random case whose reference is a unicycle path (b' = 0) with v_r >= 0:
/// half the time a straight leader, half a turning one with the reference
/// point abeam it (x_d = d).
struct KanayamaCase {
  Pose2 X_WL, X_WF;
  Twist2 u_L;
  Slot slot;
};
KanayamaCase unicyclePathCase(std::mt19937& g, int i) {
  KanayamaCase c;
  c.X_WL = {uniform(g, -5, 5), uniform(g, -5, 5), uniform(g, -kPi, kPi)};
  c.X_WF = {uniform(g, -5, 5), uniform(g, -5, 5), uniform(g, -kPi, kPi)};
  const double d = uniform(g, 0.05, 0.5), l = uniform(g, 0.6, 3.0);
  if (i % 2 == 0) {
    c.slot = {l, uniform(g, -kPi, kPi), d};
    c.u_L = {uniform(g, 0.0, 1.5), 0.0};
  } else {
    const double side = uniform(g, -1, 1) < 0 ? -1.0 : 1.0;
    c.slot = {l, side * std::acos(d / l), d};  // l cos(psi) = d
    const double w = uniform(g, -1, 1);
    // v_r = v_L - y_d w_L >= 0
    c.u_L = {std::max(0.0, c.slot.p_L().y * w) + uniform(g, 0.0, 1.0), w};
  }
  return c;
}

TEST(Kanayama, LyapunovDerivativeOnUnicyclePathReferences) {
  // V = (x_e^2 + y_e^2)/2 + (1 - cos theta_e)/k_y;
  // Vdot = -k_x x_e^2 - v_r k_theta sin^2(theta_e) / k_y <= 0 when b' = 0.
  std::mt19937 g(15);
  const double h = 1e-6;
  for (int i = 0; i < 400; ++i) {
    const KanayamaCase c = unicyclePathCase(g, i);
    KanayamaParams p;
    p.k_x = uniform(g, 0.2, 5);
    p.k_y = uniform(g, 1, 50);
    p.k_theta = uniform(g, 1, 20);
    const ControlInput in = inputFor(c.X_WF, estimateOf(c.X_WL, c.u_L), c.slot);
    const KanayamaError e = kanayamaError(in);
    ASSERT_LT(std::abs(e.b), 1e-12);
    ASSERT_GE(e.v_r, 0.0);
    const Twist2 u = KanayamaController(p).command(in);
    const KanayamaRate r = kanayamaRate(e, u);
    const double vdot =
        e.x_e * r.x + e.y_e * r.y + std::sin(e.theta_e) * r.theta / p.k_y;
    const double s = std::sin(e.theta_e);
    const double expected =
        -p.k_x * e.x_e * e.x_e - e.v_r * p.k_theta * s * s / p.k_y;
    EXPECT_NEAR(vdot, expected, 1e-12 * (1.0 + std::abs(expected)));
    EXPECT_LE(expected, 0.0);
    // The same from the simulated motion (both robots on exact arcs, the
    // command held): central difference of V.
    const auto V = [&](double t) {
      return kanayamaV(
          kanayamaError(inputFor(
              integrateUnicycle(c.X_WF, u, t),
              estimateOf(integrateUnicycle(c.X_WL, c.u_L, t), c.u_L), c.slot)),
          p);
    };
    // O(h^2) truncation; commands reach tens of m/s on these random states.
    EXPECT_NEAR((V(h) - V(-h)) / (2 * h), expected,
                1e-5 * (1.0 + std::abs(expected)));
  }
}

TEST(Kanayama, WithSidewaysReferenceMotionVdotIsNotSignDefinite) {
  // b' != 0 adds b' (y_e cos theta_e - x_e sin theta_e) to Vdot: some states
  // near the reference have Vdot > 0, so the guarantee above is lost.
  std::mt19937 g(16);
  const KanayamaParams p;
  const Slot slot{1.0, kPi, 0.2};  // straight behind: b' = -1.2 w_L
  const Twist2 u_L{0.5, 0.2};
  int positive = 0;
  for (int i = 0; i < 400; ++i) {
    const Pose2 X_WL{0, 0, 0};
    const Pose2 r = kanayamaReference(X_WL, slot);
    const Pose2 X_WF{r.x + uniform(g, -0.05, 0.05),
                     r.y + uniform(g, -0.05, 0.05), uniform(g, -0.2, 0.2)};
    const ControlInput in = inputFor(X_WF, estimateOf(X_WL, u_L), slot);
    const KanayamaError e = kanayamaError(in);
    const Twist2 u = kanayamaLaw(e, p);
    const KanayamaRate rt = kanayamaRate(e, u);
    const double vdot =
        e.x_e * rt.x + e.y_e * rt.y + std::sin(e.theta_e) * rt.theta / p.k_y;
    const double s = std::sin(e.theta_e), co = std::cos(e.theta_e);
    const double extra = e.b * (e.y_e * co - e.x_e * s);
    EXPECT_NEAR(
        vdot,
        -p.k_x * e.x_e * e.x_e - e.v_r * p.k_theta * s * s / p.k_y + extra,
        1e-12);
    if (vdot > 0.0) ++positive;
  }
  EXPECT_GT(positive, 0);
}

struct KanayamaRun {
  double pose_error_m = 0.0;        ///< max |(x_e, y_e)| over the last `tail_s`
  double heading_error_rad = 0.0;   ///< max |theta_e| over the tail
  double slot_error_m = 0.0;        ///< max |c - o_F| over the tail
  double pose_error_min_m = 1e300;  ///< min |(x_e, y_e)| over the tail
};

/// Follower on Kanayama's law behind a leader with a constant twist, both on
/// exact arcs at 1 ms, the command held over each step, no saturation.
KanayamaRun runKanayama(const Pose2& X_WL0, const Twist2& u_L, const Slot& slot,
                        const Pose2& X_WF0, double duration_s, double tail_s) {
  const KanayamaParams p;
  KanayamaController ctrl(p);
  Pose2 X_WL = X_WL0, X_WF = X_WF0;
  const auto n = static_cast<int>(std::lround(duration_s / kDt));
  const auto tail = static_cast<int>(std::lround(tail_s / kDt));
  KanayamaRun run;
  for (int k = 0; k <= n; ++k) {
    const ControlInput in = inputFor(X_WF, estimateOf(X_WL, u_L), slot);
    if (k >= n - tail) {
      const KanayamaError e = kanayamaError(in);
      run.pose_error_m = std::max(run.pose_error_m, std::hypot(e.x_e, e.y_e));
      run.pose_error_min_m =
          std::min(run.pose_error_min_m, std::hypot(e.x_e, e.y_e));
      run.heading_error_rad =
          std::max(run.heading_error_rad, std::abs(e.theta_e));
      run.slot_error_m = std::max(run.slot_error_m, in.error.norm());
    }
    const Twist2 u = ctrl.command(in);
    X_WL =
        integrateUnicycle(X_WL, in.leader.cos_th, in.leader.sin_th, u_L, kDt);
    X_WF = integrateUnicycle(X_WF, in.cos_th, in.sin_th, u, kDt);
  }
  return run;
}

/// A start around the reference: within +-1 m and +-pi/2 of heading.
Pose2 startNear(std::mt19937& g, const Pose2& r) {
  return {r.x + uniform(g, -1, 1), r.y + uniform(g, -1, 1),
          wrapToPi(r.theta + uniform(g, -kPi / 2, kPi / 2))};
}

TEST(KanayamaConvergence, StraightLeader) {
  std::mt19937 g(21);
  const Twist2 u_L{0.5, 0.0};
  for (int i = 0; i < 20; ++i) {
    const Pose2 X_WL{0, 0, uniform(g, -kPi, kPi)};
    const Slot slot{uniform(g, 0.8, 2.0), uniform(g, kPi / 2, 3 * kPi / 2),
                    0.2};
    const Pose2 X_WF = startNear(g, kanayamaReference(X_WL, slot));
    const KanayamaRun r = runKanayama(X_WL, u_L, slot, X_WF, 15.0, 1.0);
    EXPECT_LT(r.pose_error_m, 1e-3) << "start " << i;
    EXPECT_LT(r.heading_error_rad, 1e-3) << "start " << i;
    EXPECT_LT(r.slot_error_m, 1e-3) << "start " << i;
  }
}

TEST(KanayamaConvergence, CirclingLeaderAbeamSlot) {
  // x_d = d: the reference point is abeam the leader and moves with it on a
  // concentric circle, always along the leader's heading (b' = 0).
  std::mt19937 g(22);
  const Twist2 u_L{0.5, 0.2};
  for (int i = 0; i < 20; ++i) {
    const double l = 1.0, d = 0.2;
    const double side = i % 2 == 0 ? 1.0 : -1.0;  // left: v_r = 0.304 m/s
    const Slot slot{l, side * std::acos(d / l), d};
    const Pose2 X_WL{0, 0, uniform(g, -kPi, kPi)};
    const Pose2 X_WF = startNear(g, kanayamaReference(X_WL, slot));
    const KanayamaRun r = runKanayama(X_WL, u_L, slot, X_WF, 20.0, 1.0);
    EXPECT_LT(r.pose_error_m, 1e-3) << "start " << i;
    EXPECT_LT(r.heading_error_rad, 1e-3) << "start " << i;
    EXPECT_LT(r.slot_error_m, 1e-3) << "start " << i;
  }
}

TEST(KanayamaConvergence, SlotBehindACirclingLeaderKeepsAResidual) {
  // The honest limitation. Straight behind a circling leader (l = 1 m,
  // psi = pi, d = 0.2 m, v_L = 0.5 m/s, w_L = 0.2 rad/s) the reference
  // moves at (v_r, b') = (0.5, -0.24) m/s in L: partly sideways, which no
  // unicycle holding the heading thL can do. With the default gains the
  // follower settles on a fixed compromise, the same from every start
  // (measured over the last 5 s of 40 s, max and min agree to < 1e-9):
  //   pose error |(x_e, y_e)| = 0.1966 m, heading error 0.4739 rad,
  //   control point 0.1045 m from the slot point (the formation error).
  // It is the equilibrium of the error dynamics under the law: with
  // xdot = ydot = thetadot = 0, w = w_r, y_e = -(k_theta/k_y) sin(theta_e),
  // x_e = -sin(theta_e) (w_r k_theta/k_y + b') / k_x and
  // tan(theta_e) = -b' / (v_r + w_r (w_r k_theta/k_y + b') / k_x).
  // The Lyapunov and feedback-linearisation laws reach this slot exactly.
  const KanayamaParams p;
  const double v_r = 0.5, w_r = 0.2, b = (-1.0 - 0.2) * 0.2;
  const double th =
      std::atan(-b / (v_r + w_r * (w_r * p.k_theta / p.k_y + b) / p.k_x));
  const double ye = -p.k_theta / p.k_y * std::sin(th);
  const double xe = -std::sin(th) * (w_r * p.k_theta / p.k_y + b) / p.k_x;
  const double slot_err =
      std::hypot(xe + 0.2 * (std::cos(th) - 1.0), ye + 0.2 * std::sin(th));
  EXPECT_NEAR(std::hypot(xe, ye), 0.1966, 5e-5);
  EXPECT_NEAR(th, 0.4739, 5e-5);
  EXPECT_NEAR(slot_err, 0.1045, 5e-5);
  std::mt19937 g(23);
  const Twist2 u_L{0.5, 0.2};
  const Slot slot{1.0, kPi, 0.2};
  for (int i = 0; i < 20; ++i) {
    const Pose2 X_WL{0, 0, uniform(g, -kPi, kPi)};
    const Pose2 X_WF = startNear(g, kanayamaReference(X_WL, slot));
    const KanayamaRun r = runKanayama(X_WL, u_L, slot, X_WF, 40.0, 5.0);
    // Settled (not oscillating) on the closed-form equilibrium.
    EXPECT_LT(r.pose_error_m - r.pose_error_min_m, 1e-9) << "start " << i;
    EXPECT_NEAR(r.pose_error_m, std::hypot(xe, ye), 1e-6) << "start " << i;
    EXPECT_NEAR(r.heading_error_rad, th, 1e-6) << "start " << i;
    EXPECT_NEAR(r.slot_error_m, slot_err, 1e-6) << "start " << i;
  }
}

TEST(KanayamaConvergence, AReversingReferenceStaysStable) {
  // With the paper's v_r on the heading term, the y_e/theta_e
  // linearisation for a straight reference has the characteristic
  // polynomial s^2 + v_r k_theta s + v_r^2 k_y, whose damping changes sign
  // with v_r (measured: a 1 cm offset grew past 10 cm in 5 s at
  // v_r = -0.3 m/s). formsim uses |v_r| there: the damping stays, and a
  // leader backing up at 0.3 m/s is tracked.
  const Twist2 u_L{-0.3, 0.0};
  const Slot slot{1.0, kPi, 0.2};
  const Pose2 X_WL{0, 0, 0};
  Pose2 X_WF = kanayamaReference(X_WL, slot);
  X_WF.y += 0.01;
  const KanayamaRun r = runKanayama(X_WL, u_L, slot, X_WF, 20.0, 2.0);
  EXPECT_LT(r.pose_error_m, 1e-3);
}

// =============================================== separation-separation ====

/// The distances' rates rho_i dot = n_i . (M(thF) u - pdot_i) for command u.
struct LlRates {
  double rho1, rho2, rate1, rate2, det;
};
LlRates llRates(const Pose2& X_WF, double d, const Twist2& u,
                const LeaderEstimate& r1, const LeaderEstimate& r2) {
  const Point2 p = controlPoint(X_WF, d);
  const double c = std::cos(X_WF.theta), s = std::sin(X_WF.theta);
  const Point2 pdot{c * u.v - d * s * u.w, s * u.v + d * c * u.w};
  LlRates out{};
  const auto one = [&](const LeaderEstimate& r, double& rho, double& rate,
                       Point2& n) {
    n = minus(p, {r.pose.x, r.pose.y});
    rho = std::hypot(n.x, n.y);
    n = {n.x / rho, n.y / rho};
    const Point2 v{r.twist.v * std::cos(r.pose.theta),
                   r.twist.v * std::sin(r.pose.theta)};
    rate = n.x * (pdot.x - v.x) + n.y * (pdot.y - v.y);
  };
  Point2 n1, n2;
  one(r1, out.rho1, out.rate1, n1);
  one(r2, out.rho2, out.rate2, n2);
  out.det = cross(n1, n2);
  return out;
}

struct LlCase {
  Pose2 X_WF, X_1, X_2;
  Twist2 u_1, u_2;
  double l1, l2, d;
};
LlCase randomLlCase(std::mt19937& g) {
  LlCase c;
  c.X_1 = {uniform(g, -3, 3), uniform(g, -3, 3), uniform(g, -kPi, kPi)};
  c.X_2 = {uniform(g, -3, 3), uniform(g, -3, 3), uniform(g, -kPi, kPi)};
  c.X_WF = {uniform(g, -3, 3), uniform(g, -3, 3), uniform(g, -kPi, kPi)};
  c.u_1 = {uniform(g, -0.5, 1.5), uniform(g, -1, 1)};
  c.u_2 = {uniform(g, -0.5, 1.5), uniform(g, -1, 1)};
  c.l1 = uniform(g, 0.3, 3);
  c.l2 = uniform(g, 0.3, 3);
  c.d = uniform(g, 0.05, 0.5);
  return c;
}

SeparationSeparationParams llParams(double alpha) {
  SeparationSeparationParams p;
  p.alpha = alpha;
  return p;
}

Twist2 llCommand(const LlCase& c, const SeparationSeparationParams& p) {
  Slot slot;
  slot.separation_m = c.l1;
  slot.offset_m = c.d;
  const ControlInput in = inputFor(c.X_WF, estimateOf(c.X_1, c.u_1), slot,
                                   estimateOf(c.X_2, c.u_2), c.l2);
  return SeparationSeparationController(p).command(in);
}

TEST(SeparationSeparation, AtTheDesiredPointWithStaticRobotsCommandIsZero) {
  std::mt19937 g(31);
  for (int i = 0; i < 100; ++i) {
    LlCase c = randomLlCase(g);
    c.u_1 = c.u_2 = {0.0, 0.0};
    const Point2 q1{c.X_1.x, c.X_1.y}, q2{c.X_2.x, c.X_2.y};
    const double D = dist(q1, q2);
    if (D < 0.5) continue;
    // A proper triangle: an apex off the line q1 -> q2, its distances asked.
    const Point2 e{(q2.x - q1.x) / D, (q2.y - q1.y) / D};
    const double along = uniform(g, -0.5, 1.5) * D;
    const double across =
        (uniform(g, 0, 1) < 0.5 ? -1 : 1) * uniform(g, 0.2, 2);
    const Point2 apex{q1.x + along * e.x - across * e.y,
                      q1.y + along * e.y + across * e.x};
    c.l1 = dist(apex, q1);
    c.l2 = dist(apex, q2);
    const Point2 p = separationSeparationPoint(q1, c.l1, q2, c.l2, apex);
    ASSERT_NEAR(dist(p, apex), 0.0, 1e-9);
    const double th = c.X_WF.theta;
    c.X_WF = {p.x - c.d * std::cos(th), p.y - c.d * std::sin(th), th};
    const Twist2 u = llCommand(c, SeparationSeparationParams{});
    EXPECT_NEAR(u.v, 0.0, 1e-9);
    EXPECT_NEAR(u.w, 0.0, 1e-9);
  }
}

TEST(SeparationSeparation, DistanceRatesAreExactlyTheAskedDecay) {
  // d/dt (l_i - rho_i) = -alpha (l_i - rho_i), i.e. rho_i dot =
  // alpha (l_i - rho_i), for moving robots, away from the clamp; and with
  // V = ((l1 - rho1)^2 + (l2 - rho2)^2)/2, Vdot = -2 alpha V exactly.
  std::mt19937 g(32);
  const double h = 1e-6;
  int checked = 0;
  for (int i = 0; i < 2000 && checked < 300; ++i) {
    const LlCase c = randomLlCase(g);
    const double alpha = uniform(g, 0.2, 3);
    const auto prm = llParams(alpha);
    const Twist2 u = llCommand(c, prm);
    const LeaderEstimate r1 = estimateOf(c.X_1, c.u_1),
                         r2 = estimateOf(c.X_2, c.u_2);
    const LlRates r = llRates(c.X_WF, c.d, u, r1, r2);
    if (std::abs(r.det) < 0.2 || r.rho1 < 0.2 || r.rho2 < 0.2) continue;
    ++checked;
    const double e1 = c.l1 - r.rho1, e2 = c.l2 - r.rho2;
    const double tol = 1e-12 * (1.0 + std::abs(u.v) + c.d * std::abs(u.w));
    EXPECT_NEAR(r.rate1, alpha * e1, tol);
    EXPECT_NEAR(r.rate2, alpha * e2, tol);
    const double V = 0.5 * (e1 * e1 + e2 * e2);
    const double vdot = -e1 * r.rate1 - e2 * r.rate2;
    EXPECT_NEAR(vdot, -2 * alpha * V, 1e-11 * (1.0 + V));
    // From the simulated motion: all three on exact arcs for +-h.
    const auto Vat = [&](double t) {
      const Point2 p = controlPoint(integrateUnicycle(c.X_WF, u, t), c.d);
      const Pose2 a = integrateUnicycle(c.X_1, c.u_1, t);
      const Pose2 b = integrateUnicycle(c.X_2, c.u_2, t);
      const double f1 = c.l1 - dist(p, {a.x, a.y}),
                   f2 = c.l2 - dist(p, {b.x, b.y});
      return 0.5 * (f1 * f1 + f2 * f2);
    };
    EXPECT_NEAR((Vat(h) - Vat(-h)) / (2 * h), -2 * alpha * V,
                1e-5 * (1.0 + 2 * alpha * V));
  }
  EXPECT_EQ(checked, 300);
}

TEST(SeparationSeparation,
     ClampNearCollinearityKeepsTheCommandFiniteAndSigned) {
  // Robots at (0,0) and (2,0), the control point crossing the line between
  // them at x = 1 (det N = n1 x n2 ~ -y: collinear at y = 0).
  const double d = 0.2;
  const SeparationSeparationParams prm;  // min_det = 0.05
  const LeaderEstimate r1 = estimateOf({0, 0, 0}, {0, 0});
  const LeaderEstimate r2 = estimateOf({2, 0, 0}, {0, 0});
  const double l1 = 1.2, l2 = 1.3;
  const auto cmd = [&](double y) {
    return separationSeparationLaw({1.0, y}, 1.0, 0.0, d, r1, l1, r2, l2, prm);
  };
  // Finite and bounded everywhere, also exactly on the line.
  double max_speed = 0.0;
  for (int k = -1000; k <= 1000; ++k) {
    const Twist2 u = cmd(k * 1e-4);
    ASSERT_TRUE(std::isfinite(u.v) && std::isfinite(u.w));
    max_speed = std::max({max_speed, std::abs(u.v), d * std::abs(u.w)});
  }
  // |beta| <= alpha max|l_i - rho_i| ~ 0.3 m/s; |adj N| <= 1; / min_det.
  EXPECT_LT(max_speed, 2 * 0.3 / prm.min_det);
  // Continuous on each side of the line: on a 1 um grid over 5 cm (the
  // clamp starts at |y| ~ 0.025 m) consecutive commands differ by less than
  // 1e-3 m/s (the steepest slope there is ~ 400 (m/s)/m).
  for (double sgn : {1.0, -1.0}) {
    double max_jump = 0.0;
    Twist2 prev = cmd(sgn * 1e-6);
    for (int k = 2; k <= 50000; ++k) {
      const Twist2 u = cmd(sgn * k * 1e-6);
      max_jump = std::max(max_jump,
                          std::abs(u.v - prev.v) + d * std::abs(u.w - prev.w));
      prev = u;
    }
    EXPECT_LT(max_jump, 1e-3) << "side " << sgn;
  }
  // And exactly at the clamp's edge: |det N| = min_det at y*, found by
  // bisection; the command from just inside and just outside agrees.
  {
    const auto detAt = [&](double y) {
      const Point2 n1{1.0 / std::hypot(1.0, y), y / std::hypot(1.0, y)};
      const Point2 n2{-1.0 / std::hypot(1.0, y), y / std::hypot(1.0, y)};
      return std::abs(cross(n1, n2));
    };
    double lo = 0.0, hi = 0.1;
    for (int it = 0; it < 100; ++it) {
      const double mid = 0.5 * (lo + hi);
      (detAt(mid) < prm.min_det ? lo : hi) = mid;
    }
    const Twist2 in_c = cmd(lo - 1e-9), out_c = cmd(hi + 1e-9);
    EXPECT_NEAR(in_c.v, out_c.v, 1e-5);
    EXPECT_NEAR(in_c.w, out_c.w, 1e-5 / d);
  }
  // The clamp keeps det's sign: across the line the command's transverse
  // part flips, and on either side it pushes the control point away from
  // the line, to the side it is on.
  const Twist2 above = cmd(1e-6), below = cmd(-1e-6);
  EXPECT_NEAR(above.w, -below.w, 1e-3 * std::abs(above.w));
  // The heading is 0, so the control point's y velocity is d w: away from
  // the line on both sides.
  EXPECT_GT(above.w, 1.0);
  EXPECT_LT(below.w, -1.0);
  // Inside the clamp, with static robots, the command is the exact one
  // scaled by |det| / min_det in (0, 1]: V still decreases, at 2 alpha s V.
  for (double y : {0.02, 0.01, 0.003, -0.003, -0.01, -0.02}) {
    const Twist2 u = cmd(y);
    const LlRates r = llRates({1.0 - d, y, 0.0}, d, u, r1, r2);
    ASSERT_LT(std::abs(r.det), prm.min_det);
    const double s = std::abs(r.det) / prm.min_det;
    EXPECT_NEAR(r.rate1, s * prm.alpha * (l1 - r.rho1), 1e-12) << y;
    EXPECT_NEAR(r.rate2, s * prm.alpha * (l2 - r.rho2), 1e-12) << y;
  }
}

TEST(SeparationSeparation, WithoutASecondRobotTheCommandIsZero) {
  Slot slot;
  const ControlInput in =
      inputFor({0, 0, 0}, estimateOf({1, 1, 0}, {0.3, 0.1}), slot);
  ASSERT_FALSE(in.second.valid);
  const Twist2 u = SeparationSeparationController({}).command(in);
  EXPECT_EQ(u.v, 0.0);
  EXPECT_EQ(u.w, 0.0);
}

TEST(SeparationSeparation, PointIsAtTheAskedDistancesOnTheAskedSide) {
  std::mt19937 g(33);
  for (int i = 0; i < 500; ++i) {
    const Point2 q1{uniform(g, -5, 5), uniform(g, -5, 5)};
    const Point2 q2{uniform(g, -5, 5), uniform(g, -5, 5)};
    const double D = dist(q1, q2);
    if (D < 0.1) continue;
    // A proper triangle: pick the apex, read its distances.
    const double along = uniform(g, -1, 2), across = uniform(g, 0.05, 2);
    const Point2 e{(q2.x - q1.x) / D, (q2.y - q1.y) / D};
    for (double s : {1.0, -1.0}) {
      const Point2 apex{q1.x + D * along * e.x - s * D * across * e.y,
                        q1.y + D * along * e.y + s * D * across * e.x};
      const double l1 = dist(apex, q1), l2 = dist(apex, q2);
      // `side`: any point on the apex's side.
      const double sa = uniform(g, -3, 3), sb = uniform(g, 0.01, 3);
      const Point2 side{q1.x + sa * e.x - s * sb * e.y,
                        q1.y + sa * e.y + s * sb * e.x};
      const Point2 p = separationSeparationPoint(q1, l1, q2, l2, side);
      EXPECT_NEAR(dist(p, q1), l1, 1e-9 * (1 + l1));
      EXPECT_NEAR(dist(p, q2), l2, 1e-9 * (1 + l2));
      EXPECT_GT(s * cross(minus(q2, q1), minus(p, q1)), 0.0);
      EXPECT_NEAR(p.x, apex.x, 1e-7 * (1 + D));
      EXPECT_NEAR(p.y, apex.y, 1e-7 * (1 + D));
    }
  }
  // Circles that do not meet: on the segment, distances in the asked ratio.
  const Point2 p = separationSeparationPoint({0, 0}, 1.0, {4, 0}, 1.0, {0, 1});
  EXPECT_NEAR(p.x, 2.0, 1e-12);
  EXPECT_NEAR(p.y, 0.0, 1e-12);
}

TEST(SeparationSeparationConvergence, TriangleBehindACirclingLeader) {
  // Leader circling (0.3 m/s, 0.2 rad/s); follower 1 on the Lyapunov law in
  // the slot l = 1 m, psi = 5pi/6 (behind-left); follower 2 on l-l keeping
  // 1.2 m from the leader's axle centre and 1.0 m from follower 1's, with its
  // control point. 20 seeded starts, on both sides of the line leader ->
  // follower 1. All three on exact arcs at 1 ms, unsaturated.
  std::mt19937 g(41);
  const Twist2 u_L{0.3, 0.2};
  const Slot slot1{1.0, 5 * kPi / 6, 0.2};
  const LyapunovParams lp{2.0, 2.0};
  const double l1 = 1.2, l2 = 1.0, d = 0.2;
  Slot slot2;
  slot2.separation_m = l1;
  slot2.offset_m = d;
  const SeparationSeparationParams prm = llParams(1.5);
  SeparationSeparationController ll(prm);
  for (int i = 0; i < 20; ++i) {
    const double th0 = uniform(g, -kPi, kPi);
    Pose2 X_L{uniform(g, -2, 2), uniform(g, -2, 2), th0};
    // Follower 1 near its slot.
    const Point2 c1 = desiredPoint_W(X_L, slot1);
    const double th1 = th0 + uniform(g, -0.3, 0.3);
    Pose2 X_1{c1.x - d * std::cos(th1) + uniform(g, -0.3, 0.3),
              c1.y - d * std::sin(th1) + uniform(g, -0.3, 0.3), th1};
    // Follower 2 around one of the two triangle apexes.
    const double side = i % 2 == 0 ? 1.0 : -1.0;
    const Point2 qL{X_L.x, X_L.y}, q1{X_1.x, X_1.y};
    const Point2 e{q1.x - qL.x, q1.y - qL.y};
    const Point2 apex = separationSeparationPoint(
        qL, l1, q1, l2, {qL.x - side * e.y, qL.y + side * e.x});
    const double th2 = th0 + uniform(g, -0.5, 0.5);
    Pose2 X_2{apex.x - d * std::cos(th2) + uniform(g, -0.4, 0.4),
              apex.y - d * std::sin(th2) + uniform(g, -0.4, 0.4), th2};
    const double side0 = cross(minus(q1, qL), minus(controlPoint(X_2, d), qL));
    ASSERT_GT(side * side0, 0.0);
    double e1 = 0.0, e2 = 0.0, side_end = 0.0;
    for (int k = 0; k <= 12000; ++k) {
      const LeaderEstimate est_L = estimateOf(X_L, u_L);
      const ControlInput in1 = inputFor(X_1, est_L, slot1);
      const Twist2 u1 = lyapunovLaw(in1.error, lp);
      const ControlInput in2 =
          inputFor(X_2, est_L, slot2, estimateOf(X_1, u1), l2);
      const Twist2 u2 = ll.command(in2);
      const Point2 p2 = controlPoint(X_2, d);
      e1 = std::abs(dist(p2, {X_L.x, X_L.y}) - l1);
      e2 = std::abs(dist(p2, {X_1.x, X_1.y}) - l2);
      side_end = cross(minus({X_1.x, X_1.y}, {X_L.x, X_L.y}),
                       minus(p2, {X_L.x, X_L.y}));
      X_L = integrateUnicycle(X_L, est_L.cos_th, est_L.sin_th, u_L, kDt);
      X_1 = integrateUnicycle(X_1, in1.cos_th, in1.sin_th, u1, kDt);
      X_2 = integrateUnicycle(X_2, in2.cos_th, in2.sin_th, u2, kDt);
    }
    EXPECT_LT(e1, 1e-3) << "start " << i;
    EXPECT_LT(e2, 1e-3) << "start " << i;
    EXPECT_GT(side * side_end, 0.0) << "start " << i << ": changed sides";
  }
}

// ============================================================ registry ====

TEST(Registry, HasTheFourLaws) {
  const std::vector<std::string> expected{"lyapunov", "feedback_linearization",
                                          "kanayama", "separation_separation"};
  EXPECT_EQ(controllers().names(), expected);
  const auto* k = controllers().find("kanayama");
  ASSERT_NE(k, nullptr);
  EXPECT_EQ(k->section, "kanayama");
  EXPECT_EQ(k->leaders, 1);
  const auto* ll = controllers().find("separation_separation");
  ASSERT_NE(ll, nullptr);
  EXPECT_EQ(ll->section, "separation_separation");
  EXPECT_EQ(ll->leaders, 2);
  EXPECT_EQ(controllers().find("lyapunov")->leaders, 1);
  EXPECT_EQ(controllers().find("feedback_linearization")->leaders, 1);
  EXPECT_EQ(controllers().find("Kanayama"), nullptr);  // names are exact
  const ParamBook book;
  for (const auto& e : controllers().entries()) {
    EXPECT_FALSE(e.doc.empty()) << e.name;
    const auto c = controllers().make(e.name, book);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(std::string(c->name()), e.name);
  }
  try {
    controllers().make("pure_pursuit", book);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("'pure_pursuit'"), std::string::npos);
  }
}

/// Records the keys and units a Params visit() names.
class KeyRecorder final : public params::Visitor {
 public:
  std::vector<std::string> keys, units;
  void real(const char* key, double&, const char* unit, const char*,
            params::Range) override {
    keys.emplace_back(key);
    units.emplace_back(unit);
  }
  void integer(const char* key, std::int64_t&, const char* unit, const char*,
               params::Range) override {
    keys.emplace_back(key);
    units.emplace_back(unit);
  }
  void flag(const char* key, bool&, const char*) override {
    keys.emplace_back(key);
  }
  void text(const char* key, std::string&, const char*) override {
    keys.emplace_back(key);
  }
  void choice(const char* key, std::string&, const std::vector<std::string>&,
              const char*) override {
    keys.emplace_back(key);
  }
  void realList(const char* key, std::vector<double>&, const char*,
                const char*) override {
    keys.emplace_back(key);
  }
  void textList(const char* key, std::vector<std::string>&,
                const char*) override {
    keys.emplace_back(key);
  }
};

TEST(Registry, ParamBookDefaultsAndRoundTrip) {
  ParamBook book;
  for (const char* s : {"lyapunov", "feedback_linearization", "kanayama",
                        "separation_separation", "saturation", "svsf", "ekf"}) {
    const auto& secs = book.sections();
    EXPECT_NE(std::find(secs.begin(), secs.end(), s), secs.end()) << s;
  }
  const KanayamaParams& k = book.get<KanayamaParams>("kanayama");
  EXPECT_EQ(k.k_x, 1.0);
  EXPECT_EQ(k.k_y, 25.0);
  EXPECT_EQ(k.k_theta, 10.0);
  const auto& ll =
      book.get<SeparationSeparationParams>("separation_separation");
  EXPECT_EQ(ll.alpha, 1.0);
  EXPECT_EQ(ll.min_det, 0.05);
  // What is written is read back; a copy is deep.
  book.get<KanayamaParams>("kanayama").k_x = 3.5;
  EXPECT_EQ(book.get<KanayamaParams>("kanayama").k_x, 3.5);
  ParamBook copy = book;
  copy.get<KanayamaParams>("kanayama").k_x = 7.0;
  EXPECT_EQ(book.get<KanayamaParams>("kanayama").k_x, 3.5);
  EXPECT_EQ(copy.get<KanayamaParams>("kanayama").k_x, 7.0);
  // Wrong type, unknown section.
  EXPECT_THROW(book.get<LyapunovParams>("kanayama"), std::logic_error);
  EXPECT_THROW(book.at("pure_pursuit"), std::out_of_range);
  // The keys and units the .ini and reference.ini use.
  KeyRecorder rk;
  book.at("kanayama").visit(rk);
  EXPECT_EQ(rk.keys, (std::vector<std::string>{"k_x", "k_y", "k_theta"}));
  EXPECT_EQ(rk.units, (std::vector<std::string>{"1/s", "1/m^2", "1/m"}));
  KeyRecorder rl;
  book.at("separation_separation").visit(rl);
  EXPECT_EQ(rl.keys, (std::vector<std::string>{"alpha", "min_det"}));
}

TEST(Registry, AMadeControllerAppliesTheLoadedParameters) {
  const Pose2 X_WL{0.5, -0.2, 0.3};
  const Twist2 u_L{0.4, 0.1};
  const Slot slot{1.2, 3 * kPi / 4, 0.2};
  ControlInput in = inputFor({-0.8, 0.1, 0.2}, estimateOf(X_WL, u_L), slot,
                             estimateOf({1.0, 1.5, -0.4}, {0.2, 0.0}), 1.4);
  ParamBook book;
  const Twist2 u0 = controllers().make("kanayama", book)->command(in);
  auto& kp = book.get<KanayamaParams>("kanayama");
  kp.k_x = 4.0;
  const Twist2 u1 = controllers().make("kanayama", book)->command(in);
  EXPECT_NE(u0.v, u1.v);
  const Twist2 ref = kanayamaLaw(kanayamaError(in), kp);
  EXPECT_EQ(u1.v, ref.v);
  EXPECT_EQ(u1.w, ref.w);
  // The same for the l-l law and its alpha.
  const Twist2 w0 =
      controllers().make("separation_separation", book)->command(in);
  book.get<SeparationSeparationParams>("separation_separation").alpha = 2.5;
  const Twist2 w1 =
      controllers().make("separation_separation", book)->command(in);
  EXPECT_NE(w0.v, w1.v);
  const Twist2 wref =
      SeparationSeparationController(
          book.get<SeparationSeparationParams>("separation_separation"))
          .command(in);
  EXPECT_EQ(w1.v, wref.v);
  EXPECT_EQ(w1.w, wref.w);
}

}  // namespace
}  // namespace formsim::formation
