// libs/formation: the avoidance filters cbf and apf (docs/avoidance.md).
//
// - the 2-D QP: optimality against a brute-force grid search and
//   feasibility to 1e-9 on seeded random instances, infeasible sets;
// - cbf: a wall ahead, a robot crossing, a narrow gap, the Burger limits,
//   the fallback when boxed in, and the barrier's invariance on the
//   kinematic unicycle (exact arcs at 10 ms) with several robots and walls;
// - apf: the fuzzy weight's limits, the mapping back through the control
//   point, a wall ahead, a robot crossing, a narrow gap;
// - the stuck detector and the escape rule of both filters (a short wall
//   between a follower and its slot).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/core/pose.h"
#include "formsim/core/unicycle.h"
#include "formsim/formation/apf.h"
#include "formsim/formation/cbf.h"
#include "formsim/formation/control.h"
#include "formsim/formation/registry.h"
#include "formsim/formation/trail.h"

namespace formsim::formation {
namespace {

constexpr double kDt = 0.01;    // control and integration period [s]
constexpr double kR = 0.113;    // Burger footprint circumscribed radius [m]
constexpr double kCx = -0.032;  // footprint centre behind the axle [m]

double uniform(std::mt19937& g, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(g);
}

double dot(const Point2& a, const Point2& b) { return a.x * b.x + a.y * b.y; }

/// A point s ahead of the axle of X, in W.
Point2 bodyPoint(const Pose2& X, double s) {
  return {X.x + s * std::cos(X.theta), X.y + s * std::sin(X.theta)};
}

std::vector<Point2> toBody(const Pose2& X, const std::vector<Point2>& pts_W) {
  const double c = std::cos(X.theta), s = std::sin(X.theta);
  std::vector<Point2> out;
  out.reserve(pts_W.size());
  for (const Point2& q : pts_W) {
    const double dx = q.x - X.x, dy = q.y - X.y;
    out.push_back({c * dx + s * dy, -s * dx + c * dy});
  }
  return out;
}

/// Points every `step` metres on the segment a-b.
void addSegment(std::vector<Point2>& pts, Point2 a, Point2 b, double step) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    pts.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)});
  }
}

ControlInput inputAt(const Pose2& X, double d, const std::vector<Point2>* pts_B,
                     const std::vector<Neighbour>* nbs) {
  ControlInput in;
  in.dt_s = kDt;
  in.pose = X;
  in.cos_th = std::cos(X.theta);
  in.sin_th = std::sin(X.theta);
  in.slot.offset_m = d;
  in.perception.obstacles_B = pts_B;
  in.perception.neighbours = nbs;
  in.perception.own_radius_m = kR;
  in.perception.centre_x_m = kCx;
  return in;
}

/// `in` with its tracking error towards a fixed slot point `goal` (in W)
/// for the control point d ahead, as the follower's pipeline fills it.
ControlInput withGoal(ControlInput in, const Point2& goal) {
  const double d = in.slot.offset_m;
  const Point2 o{in.pose.x + d * in.cos_th, in.pose.y + d * in.sin_th};
  const double gx = goal.x - o.x, gy = goal.y - o.y;
  in.leader.valid = true;
  in.error.x_e = in.cos_th * gx + in.sin_th * gy;
  in.error.y_e = -in.sin_th * gx + in.cos_th * gy;
  in.error.d = d;
  return in;
}

/// A go-to-point law on the control point (what the FL law does for a
/// static slot): u_W = k (goal - p), |u_W| <= 0.22, (v, w) = M^-1 u.
Twist2 goTo(const Pose2& X, double d, const Point2& goal, double k = 1.0) {
  const Point2 p = bodyPoint(X, d);
  Point2 u{k * (goal.x - p.x), k * (goal.y - p.y)};
  const double n = std::hypot(u.x, u.y);
  if (n > 0.22) u = {u.x * 0.22 / n, u.y * 0.22 / n};
  const double c = std::cos(X.theta), s = std::sin(X.theta);
  return {c * u.x + s * u.y, (-s * u.x + c * u.y) / d};
}

/// min over points q of |p - q|^2 - rr^2.
double minH(const Point2& p, const std::vector<Point2>& pts_W, double rr) {
  double h = std::numeric_limits<double>::infinity();
  for (const Point2& q : pts_W)
    h = std::min(
        h, (p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y) - rr * rr);
  return h;
}

void expectWithinLimits(const Twist2& u) {
  const double tol = 1e-9;
  EXPECT_LE(std::abs(u.v), 0.22 + tol);
  EXPECT_LE(std::abs(u.w), 2.84 + tol);
  EXPECT_LE(std::abs(u.v + 0.08 * u.w), 0.22 + tol);
  EXPECT_LE(std::abs(u.v - 0.08 * u.w), 0.22 + tol);
}

// ------------------------------------------------------------- the QP ----

/// n random constraints through points near a feasible point f (so the set
/// is non-empty), and a box |u_i| <= 1 so that a grid can cover it.
std::vector<HalfPlane> randomFeasible(std::mt19937& g, int n, Point2& f) {
  f = {uniform(g, -0.5, 0.5), uniform(g, -0.5, 0.5)};
  std::vector<HalfPlane> c = {{1, 0, -1}, {-1, 0, -1}, {0, 1, -1}, {0, -1, -1}};
  for (int i = 0; i < n; ++i) {
    const double a = uniform(g, -kPi, kPi), m = uniform(g, 0.1, 3.0);
    const HalfPlane h{m * std::cos(a), m * std::sin(a), 0.0};
    // b at most a . f: f feasible, often tightly.
    c.push_back({h.ax, h.ay, h.ax * f.x + h.ay * f.y - uniform(g, 0.0, 0.3)});
  }
  return c;
}

TEST(Qp2, OptimalAgainstBruteForceGrid) {
  std::mt19937 g(7);
  const double res = 0.005;  // grid resolution
  const int n_grid = static_cast<int>(std::lround(2.0 / res));
  int close = 0;
  for (int inst = 0; inst < 60; ++inst) {
    Point2 f;
    const auto c = randomFeasible(g, 1 + inst % 7, f);
    const Point2 u0{uniform(g, -1.5, 1.5), uniform(g, -1.5, 1.5)};
    Point2 u;
    ASSERT_TRUE(solveQp2(c, u0, u)) << inst;
    for (const HalfPlane& h : c)
      ASSERT_GE(h.ax * u.x + h.ay * u.y, h.b - 1e-9) << inst;
    const double best = std::hypot(u.x - u0.x, u.y - u0.y);
    double grid_best = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= n_grid; ++i)
      for (int j = 0; j <= n_grid; ++j) {
        const Point2 q{-1.0 + i * res, -1.0 + j * res};
        bool ok = true;
        for (const HalfPlane& h : c)
          if (h.ax * q.x + h.ay * q.y < h.b) {
            ok = false;
            break;
          }
        if (ok)
          grid_best = std::min(grid_best, std::hypot(q.x - u0.x, q.y - u0.y));
      }
    ASSERT_TRUE(std::isfinite(grid_best)) << inst;
    // No feasible grid point is closer to u0 than the QP's optimum (not
    // even by rounding). Where the feasible set is not a sliver the grid
    // also comes within a grid diagonal of it.
    EXPECT_GE(grid_best, best - 1e-12) << inst;
    if (grid_best <= best + res * std::sqrt(2.0)) ++close;
  }
  EXPECT_GE(close, 50);
}

TEST(Qp2, FeasibleToTheDigitWithManyConstraints) {
  std::mt19937 g(11);
  for (int inst = 0; inst < 2000; ++inst) {
    Point2 f;
    const auto c = randomFeasible(g, 1 + inst % 80, f);
    const Point2 u0{uniform(g, -3, 3), uniform(g, -3, 3)};
    Point2 u;
    ASSERT_TRUE(solveQp2(c, u0, u)) << inst;
    for (const HalfPlane& h : c) {
      const double n = std::hypot(h.ax, h.ay);
      ASSERT_GE((h.ax * u.x + h.ay * u.y - h.b) / n, -1e-9) << inst;
    }
    // Optimality (KKT) without a grid: no feasible point on the segment
    // from u towards f (feasible) is closer to u0.
    for (double t = 1e-3; t <= 1.0; t *= 2.0) {
      const Point2 q{u.x + t * (f.x - u.x), u.y + t * (f.y - u.y)};
      EXPECT_GE(std::hypot(q.x - u0.x, q.y - u0.y),
                std::hypot(u.x - u0.x, u.y - u0.y) - 1e-12);
    }
  }
}

TEST(Qp2, UnconstrainedOptimumAndInfeasibleSets) {
  Point2 u;
  ASSERT_TRUE(solveQp2({{1, 0, -5}}, {0.3, -0.2}, u));
  EXPECT_EQ(u.x, 0.3);
  EXPECT_EQ(u.y, -0.2);
  // u_x >= 1 and u_x <= 0: empty.
  EXPECT_FALSE(solveQp2({{1, 0, 1}, {-1, 0, 0}}, {0, 0}, u));
  // A triangle that closes: u_y >= 1, u_x + u_y <= 0.5, u_x >= 0.
  EXPECT_FALSE(solveQp2({{0, 1, 1}, {-1, -1, -0.5}, {1, 0, 0}}, {0, 0}, u));
  // 0 . u >= 1.
  EXPECT_FALSE(solveQp2({{0, 0, 1}}, {0, 0}, u));
}

// ---------------------------------------------------------------- cbf ----

TEST(Cbf, PassesTheNominalWhenFreeAndKeepsTheBurgerLimits) {
  CbfFilter f;
  const std::vector<Point2> none;
  ControlInput in = inputAt({0, 0, 0}, 0.2, &none, nullptr);
  const Twist2 u = f.filter(in, {0.1, 0.3});
  EXPECT_DOUBLE_EQ(u.v, 0.1);
  EXPECT_DOUBLE_EQ(u.w, 0.3);
  std::mt19937 g(3);
  for (int i = 0; i < 500; ++i) {
    std::vector<Point2> pts;
    for (int k = 0; k < 20; ++k)
      pts.push_back({uniform(g, -1.5, 1.5), uniform(g, -1.5, 1.5)});
    ControlInput r = inputAt({0, 0, 0}, 0.2, &pts, nullptr);
    expectWithinLimits(f.filter(r, {uniform(g, -1, 1), uniform(g, -6, 6)}));
  }
}

/// Drives at a dense wall of points on x = 1 m (W = B at the start) with
/// the nominal (0.22, w0) for `T` seconds; returns the final pose. Checks h
/// over every wall point at every tick.
Pose2 driveAtWall(CbfFilter& f, double heading, double T, double* min_h) {
  std::vector<Point2> wall;
  addSegment(wall, {1.0, -3.0}, {1.0, 3.0}, 0.01);
  const double d = 0.2;
  const double rr = kR + std::abs(d - kCx) + f.params().margin_m;
  Pose2 X{0, 0, heading};
  *min_h = std::numeric_limits<double>::infinity();
  for (int k = 0; k < static_cast<int>(T / kDt); ++k) {
    const auto pts = toBody(X, wall);
    const ControlInput in = inputAt(X, d, &pts, nullptr);
    const Twist2 u = f.filter(in, {0.22, 0.0});
    X = integrateUnicycle(X, u, kDt);
    *min_h = std::min(*min_h, minH(bodyPoint(X, d), wall, rr));
  }
  return X;
}

TEST(Cbf, WallAheadStopsHeadOnAndSlidesWhenOblique) {
  {
    // Head on at full speed: it brakes onto the barrier (h -> 0) and never
    // crosses it; the scan's sector boundaries are not symmetric about the
    // heading, so the QP's answer is not exactly straight and it ends up
    // sliding along (the nominal keeps asking for 0.22 m/s ahead).
    CbfFilter f;
    double min_h;
    const Pose2 X = driveAtWall(f, 0.0, 10.0, &min_h);
    EXPECT_GE(min_h, 0.0);
    const double gap = 1.0 - bodyPoint(X, 0.2).x;
    EXPECT_GE(gap, kR + 0.232 + 0.02 - 1e-9);
    EXPECT_LT(gap, kR + 0.232 + 0.02 + 0.03);
  }
  {
    CbfFilter f;
    double min_h;
    const Pose2 X = driveAtWall(f, 0.6, 10.0, &min_h);
    EXPECT_GE(min_h, 0.0);
    // Slid along the wall: far along y, still clear of it.
    EXPECT_GT(X.y, 1.0);
    EXPECT_LT(bodyPoint(X, 0.2).x, 1.0 - (kR + 0.232 + 0.02) + 1e-9);
  }
}

TEST(Cbf, RobotCrossingThePath) {
  // A robot that does not avoid (share 1) crosses at 0.2 m/s through the
  // follower's straight path; its velocity is known exactly.
  CbfParams p;
  p.neighbour_share = 1.0;
  CbfFilter f(p);
  const double d = 0.2, rr = 2.0 * kR + p.margin_m;  // centre to centre
  Pose2 X{0, 0, 0};
  Point2 c{1.2, -1.2};
  const Point2 vc{0.0, 0.2};
  double min_h = std::numeric_limits<double>::infinity();
  bool passed = false;
  for (int k = 0; k < 2000; ++k) {
    std::vector<Neighbour> nbs = {{c, vc, kR}};
    const ControlInput in = inputAt(X, d, nullptr, &nbs);
    const Twist2 u = f.filter(in, goTo(X, d, {4.0, 0.0}));
    X = integrateUnicycle(X, u, kDt);
    c = {c.x + vc.x * kDt, c.y + vc.y * kDt};
    const Point2 pp = bodyPoint(X, kCx);
    min_h = std::min(
        min_h,
        dot({pp.x - c.x, pp.y - c.y}, {pp.x - c.x, pp.y - c.y}) - rr * rr);
    passed = passed || X.x > 3.0;
  }
  EXPECT_GE(min_h, 0.0);
  EXPECT_TRUE(passed);  // it went on once the robot had crossed
  EXPECT_GT(f.stats().constrained, 0);
}

/// Two points 0.5 m apart across the path at x = 1.5; the follower starts
/// 4 cm off the centre line, its law goes to (3, 0). Returns |y| where it
/// crosses x = 1.5 (control point), or -1 if it never does; checks h.
double throughGap(const CbfParams& p, double d, double* min_h) {
  CbfFilter f(p);
  const std::vector<Point2> posts = {{1.5, 0.25}, {1.5, -0.25}};
  const double s = p.point == "centre" ? kCx : d;
  const double rr = kR + std::abs(s - kCx) + p.margin_m;
  Pose2 X{0, 0.04, 0};
  double y_cross = -1.0;
  *min_h = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3000; ++k) {
    const auto pts = toBody(X, posts);
    const ControlInput in = inputAt(X, d, &pts, nullptr);
    const Point2 before = bodyPoint(X, d);
    X = integrateUnicycle(X, f.filter(in, goTo(X, d, {3.0, 0.0})), kDt);
    const Point2 after = bodyPoint(X, d);
    if (before.x < 1.5 && after.x >= 1.5) y_cross = std::abs(after.y);
    *min_h = std::min(*min_h, minH(bodyPoint(X, s), posts, rr));
  }
  return y_cross;
}

TEST(Cbf, NarrowGapPassesThroughTheMiddleWhenItFits) {
  double min_h;
  // Footprint-centre barrier (radius R + margin = 0.133 < 0.25): passes.
  CbfParams centre;
  centre.point = "centre";
  double y = throughGap(centre, 0.2, &min_h);
  EXPECT_GE(y, 0.0);
  EXPECT_LT(y, 0.03);
  EXPECT_GE(min_h, 0.0);
  // Control-point barrier with d = 0.05 (radius 0.113 + 0.082 + 0.02 =
  // 0.215 < 0.25): passes.
  y = throughGap(CbfParams{}, 0.05, &min_h);
  EXPECT_GE(y, 0.0);
  EXPECT_LT(y, 0.03);
  EXPECT_GE(min_h, 0.0);
  // Control-point barrier with d = 0.2: radius 0.365 > 0.25, the gap is
  // closed to it; it stops in front, safely.
  y = throughGap(CbfParams{}, 0.2, &min_h);
  EXPECT_LT(y, 0.0);
  EXPECT_GE(min_h, 0.0);
}

TEST(Cbf, BoxedInUsesTheCountedFallback) {
  CbfFilter f;
  // Four points 0.3 m around the control point (d = 0.2), inside its 0.365
  // radius: every barrier is violated and they pull in opposite ways.
  const std::vector<Point2> pts = {
      {0.5, 0}, {-0.1, 0}, {0.2, 0.3}, {0.2, -0.3}};
  const ControlInput in = inputAt({0, 0, 0}, 0.2, &pts, nullptr);
  const Twist2 u = f.filter(in, {0.2, 1.0});
  EXPECT_EQ(f.stats().infeasible, 1);
  expectWithinLimits(u);
  // The fallback: no barrier decreases, a . u >= min(b, 0).
  const Point2 uu{u.v, 0.2 * u.w};
  for (const HalfPlane& h : f.constraints())
    EXPECT_GE(h.ax * uu.x + h.ay * uu.y, std::min(h.b, 0.0) - 1e-9);
  // Symmetric cage: standing still is the answer.
  EXPECT_NEAR(u.v, 0.0, 1e-9);
  EXPECT_NEAR(u.w, 0.0, 1e-9);
}

/// Robots in a 4 x 4 m room, each driving to the opposite side (through
/// the others), every one under cbf, integrated with exact unicycle arcs at
/// 10 ms. The smallest barrier values over all ticks: between robots (the
/// footprint-centre barriers) and to every wall point.
struct RoomMin {
  double robot = std::numeric_limits<double>::infinity();
  double wall = std::numeric_limits<double>::infinity();
  double all() const { return std::min(robot, wall); }
};
RoomMin roomRun(const CbfParams& p, int robots, double T) {
  std::vector<Point2> walls;
  addSegment(walls, {-2, -2}, {2, -2}, 0.02);
  addSegment(walls, {2, -2}, {2, 2}, 0.02);
  addSegment(walls, {2, 2}, {-2, 2}, 0.02);
  addSegment(walls, {-2, 2}, {-2, -2}, 0.02);
  addSegment(walls, {-0.3, 0.9}, {0.3, 0.9}, 0.02);  // a short wall
  const double d = 0.2;
  const bool centre = p.point == "centre";
  const double s = centre ? kCx : d;
  const double rho = kR + std::abs(s - kCx);
  std::vector<Pose2> X(robots);
  std::vector<Point2> goal(robots);
  std::vector<Twist2> last(robots);
  std::vector<CbfFilter> f(robots, CbfFilter(p));
  for (int i = 0; i < robots; ++i) {
    const double a = 2.0 * kPi * i / robots;
    X[i] = {1.5 * std::cos(a), 1.5 * std::sin(a), wrapToPi(a + kPi + 0.1)};
    goal[i] = {-1.5 * std::cos(a), -1.5 * std::sin(a)};
  }
  RoomMin min_h;
  std::vector<Twist2> u(robots);
  for (int k = 0; k < static_cast<int>(T / kDt); ++k) {
    for (int i = 0; i < robots; ++i) {
      std::vector<Neighbour> nbs;
      for (int j = 0; j < robots; ++j) {
        if (j == i) continue;
        const double c = std::cos(X[j].theta), sn = std::sin(X[j].theta);
        // Footprint centre and its exact velocity under last tick's command.
        nbs.push_back({{X[j].x + kCx * c, X[j].y + kCx * sn},
                       {last[j].v * c - kCx * last[j].w * sn,
                        last[j].v * sn + kCx * last[j].w * c},
                       kR});
      }
      const auto pts = toBody(X[i], walls);
      const ControlInput in = inputAt(X[i], d, &pts, &nbs);
      u[i] = f[i].filter(in, goTo(X[i], d, goal[i]));
    }
    for (int i = 0; i < robots; ++i) {
      X[i] = integrateUnicycle(X[i], u[i], kDt);
      last[i] = u[i];
    }
    for (int i = 0; i < robots; ++i) {
      const Point2 pi = bodyPoint(X[i], s);
      min_h.wall = std::min(min_h.wall, minH(pi, walls, rho + p.margin_m));
      // Neighbours: the footprint-centre barrier (whatever `point`).
      const Point2 ci = bodyPoint(X[i], kCx);
      for (int j = 0; j < robots; ++j) {
        if (j == i) continue;
        const Point2 cj = bodyPoint(X[j], kCx);
        const double rr = 2.0 * kR + p.margin_m;
        const Point2 r{ci.x - cj.x, ci.y - cj.y};
        min_h.robot = std::min(min_h.robot, dot(r, r) - rr * rr);
      }
    }
  }
  return min_h;
}

TEST(Cbf, BarrierInvariantAtEveryTickReciprocal) {
  // Footprint-centre barriers are symmetric (h_ij = h_ji): with half the
  // responsibility each and no velocity term (Wang, Ames & Egerstedt) the
  // pair keeps hdot >= -kappa h together; the discrete correction makes
  // h_{k+1} >= (1 - kappa dt) h_k exactly. Several kappa up to kappa dt = 1.
  // Between robots >= 0 up to rounding (with kappa dt = 1, h is driven to
  // 0 exactly). Wall points: the clustering keeps the nearest point per
  // sector only, and a robot sliding along a wall at h = 0 (an escape) can
  // reach the next point before it is the nearest: a few 1e-5 m^2
  // (< 0.1 mm) inside at kappa dt >= 0.3, which the margin covers.
  for (const double kappa : {1.0, 5.0, 30.0, 100.0}) {
    CbfParams p;
    p.point = "centre";
    p.neighbour_velocity = false;
    p.kappa = kappa;
    for (const int robots : {3, 4}) {
      const RoomMin h = roomRun(p, robots, 12.0);
      EXPECT_GE(h.robot, -1e-12) << kappa << " " << robots;
      EXPECT_GE(h.wall, kappa <= 5.0 ? -1e-12 : -1e-4)
          << kappa << " " << robots;
    }
  }
}

TEST(Cbf, BarrierInvariantAtEveryTickControlPoint) {
  // The default barrier point (the control point) for walls, the
  // footprint-centre barrier between robots, reciprocal split: h >= 0 at
  // every tick over every wall point, for kappa dt <= 0.3.
  for (const double kappa : {1.0, 5.0, 30.0}) {
    CbfParams p;
    p.neighbour_velocity = false;
    p.kappa = kappa;
    EXPECT_GE(roomRun(p, 3, 12.0).all(), -1e-12) << kappa;
    EXPECT_GE(roomRun(p, 4, 12.0).all(), -1e-12) << kappa;
  }
  // kappa dt = 1: the constrained points keep h >= 0 (the one-tick test
  // below), but clustering keeps one point per sector: a robot put exactly
  // on the barrier of its sector's nearest wall point in one tick and
  // sliding on reaches the next wall point (2 cm on) before it is the
  // nearest, a few 1e-5 m^2 (< 0.1 mm) inside. The margin covers it.
  CbfParams p;
  p.neighbour_velocity = false;
  p.kappa = 100.0;
  const double h = roomRun(p, 4, 12.0).all();
  RecordProperty("min_h_kappa_dt_1", std::to_string(h));
  EXPECT_GT(h, -1e-4);
}

TEST(Cbf, WithLaggedNeighbourVelocitiesTheMarginAbsorbsTheLag) {
  // The defaults: share 1/2 plus the neighbours' velocities, which here are
  // those of the previous tick's commands (a one-tick lag, as over a link).
  // The tick-wise guarantee no longer holds exactly (a neighbour may change
  // its command within the tick), but the dip is far inside the margin:
  // the footprints keep a clearance (margin 2 cm).
  const double rr = 2.0 * kR + CbfParams{}.margin_m;
  const double touch = rr * rr - 4.0 * kR * kR;  // h when the discs touch
  for (const double share : {0.5, 1.0}) {
    CbfParams p;
    p.neighbour_share = share;
    const double h = roomRun(p, 3, 12.0).all();
    RecordProperty(
        share == 0.5 ? "lagged_min_h_share_half" : "lagged_min_h_share_one",
        std::to_string(h));
    EXPECT_GT(h, -0.2 * touch) << share;  // < 2 mm of the 2 cm margin used
  }
}

/// One tick from random states near an obstacle point, the filtered
/// command held on the exact arc: returns the smallest margin
/// h_{k+1} - (1 - kappa dt) h_k (>= 0 is the discrete barrier condition).
double oneStepMargin(const CbfParams& p, std::mt19937& g, int trials,
                     double* min_h1) {
  CbfFilter f(p);
  const double d = 0.2, rr = kR + std::abs(d - kCx) + p.margin_m;
  double worst = std::numeric_limits<double>::infinity();
  *min_h1 = worst;
  for (int t = 0; t < trials; ++t) {
    // Control point at the origin of W; the point q at a distance just
    // above rr in a random direction; a random command.
    const Pose2 X{-d, 0.0, 0.0};
    const double a = uniform(g, -kPi, kPi);
    const double dist = rr + uniform(g, 0.0, 0.005);
    const std::vector<Point2> q_W = {{dist * std::cos(a), dist * std::sin(a)}};
    const auto pts = toBody(X, q_W);
    const Twist2 u = f.filter(inputAt(X, d, &pts, nullptr),
                              {uniform(g, -0.3, 0.3), uniform(g, -4, 4)});
    const Pose2 X1 = integrateUnicycle(X, u, kDt);
    const double h0 = minH(bodyPoint(X, d), q_W, rr);
    const double h1 = minH(bodyPoint(X1, d), q_W, rr);
    worst = std::min(worst, h1 - (1.0 - p.kappa * kDt) * h0);
    *min_h1 = std::min(*min_h1, h1);
  }
  return worst;
}

TEST(Cbf, OneTickBarrierConditionHoldsForKappaDtUpToOne) {
  std::mt19937 g(5);
  double min_h1;
  for (const double kappa : {0.5, 2.0, 20.0, 100.0}) {  // kappa dt <= 1
    CbfParams p;
    p.kappa = kappa;
    EXPECT_GE(oneStepMargin(p, g, 20000, &min_h1), -1e-15) << kappa;
    EXPECT_GE(min_h1, -1e-15) << kappa;
  }
  // Without the correction the held command's arc can cut the barrier:
  // the continuous-time condition alone is not enough at 10 ms.
  CbfParams p;
  p.kappa = 100.0;
  p.discrete_correction = false;
  const double worst = oneStepMargin(p, g, 20000, &min_h1);
  RecordProperty("uncorrected_worst_margin_m2", std::to_string(worst));
  EXPECT_LT(worst, 0.0);
  EXPECT_LT(min_h1, 0.0);
  EXPECT_GT(min_h1, -1e-4);
}

// ---------------------------------------------------------------- apf ----

TEST(Apf, FuzzyWeightLimitsMonotoneSmooth) {
  const ApfParams p;
  EXPECT_EQ(apfFarWeight(std::numeric_limits<double>::infinity(), p), 1.0);
  EXPECT_EQ(apfFarWeight(p.safe_m, p), 1.0);
  EXPECT_EQ(apfFarWeight(10.0, p), 1.0);
  EXPECT_EQ(apfFarWeight(p.danger_m, p), 0.0);
  EXPECT_EQ(apfFarWeight(-1.0, p), 0.0);
  double prev = 0.0, prev_slope = 0.0, max_jump = 0.0;
  const double h = 1e-5;
  for (double r = p.danger_m - 0.05; r <= p.safe_m + 0.05; r += h) {
    const double w = apfFarWeight(r, p);
    EXPECT_GE(w, prev - 1e-15);
    const double slope = (apfFarWeight(r + h, p) - w) / h;
    max_jump = std::max(max_jump, std::abs(slope - prev_slope));
    prev = w;
    prev_slope = slope;
  }
  // C^1 (indeed C^2): the finite-difference slope never jumps; the
  // largest slope, at the middle, is 15/8 / (safe - danger).
  EXPECT_LT(max_jump, 1e-3);
  EXPECT_NEAR(apfFarWeight(0.5 * (p.danger_m + p.safe_m), p), 0.5, 1e-12);
  // The field: zero beyond rho0, growing inward, continuous at rho0.
  EXPECT_EQ(apfRepulsion(p.influence_m, p), 0.0);
  EXPECT_GT(apfRepulsion(0.1, p), apfRepulsion(0.2, p));
  EXPECT_NEAR(apfRepulsion(p.influence_m - 1e-9, p), 0.0, 1e-6);
}

TEST(Apf, ThresholdsOutOfOrderAreRefused) {
  ApfParams p;
  p.scan_safe_m = 0.01;
  p.scan_danger_m = 0.02;
  try {
    ApfFilter f(p);
    FAIL() << "accepted scan_safe_m <= scan_danger_m";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("[apf] scan_safe_m"),
              std::string::npos)
        << e.what();
  }
  p = ApfParams{};
  p.safe_m = p.danger_m;
  EXPECT_THROW(ApfFilter{p}, std::invalid_argument);
}

TEST(Apf, MapsBackThroughTheControlPoint) {
  ApfFilter f;
  const std::vector<Point2> none;
  EXPECT_DOUBLE_EQ(
      f.filter(inputAt({0, 0, 0}, 0.2, &none, nullptr), {0.1, 1}).w, 1.0);
  // One point straight ahead of the control point at clearance rho of its
  // disc (radius R + d - cx, which holds the footprint): mu_far =
  // smootherstep(1/2) with the scan's thresholds 0 and 0.03 m.
  const ApfParams p;
  const double d = 0.2, Rs = kR + d - kCx, rho = 0.015;
  const std::vector<Point2> pt = {{d + Rs + rho, 0.0}};
  const Twist2 u = f.filter(inputAt({0, 0, 0}, d, &pt, nullptr), {0.2, 0.5});
  const double mu = apfFarWeight(rho, p.scan_danger_m, p.scan_safe_m);
  EXPECT_NEAR(mu, 0.5, 1e-12);
  const double rep =
      std::min(apfRepulsion(rho, p.scan_influence_m, p), p.max_repulsion_mps);
  // u_nom = (0.2, 0.1); NEAR removes its 0.2 towards the point, adds -rep;
  // the approach cap (u_x <= approach_rate rho = 0.06) does not bind.
  const double ux = mu * 0.2 + (1 - mu) * (0.0 - rep), uy = 0.1;
  ASSERT_LT(ux, p.approach_rate * rho);
  EXPECT_NEAR(u.v, ux, 1e-12);
  EXPECT_NEAR(u.w, uy / d, 1e-12);
  EXPECT_NEAR(f.nearestClearance(), rho, 1e-12);
  // The same point seen from the footprint (point = centre): its clearance
  // is that of the footprint disc, 0.232 m larger, far out of the zone and
  // beyond the cap's range: the command passes unchanged.
  ApfParams pc;
  pc.point = "centre";
  ApfFilter fc(pc);
  const Twist2 uc = fc.filter(inputAt({0, 0, 0}, d, &pt, nullptr), {0.2, 0.5});
  EXPECT_EQ(fc.farWeight(), 1.0);
  EXPECT_EQ(uc.v, 0.2);
  EXPECT_EQ(uc.w, 0.5);
}

// The barrier-like cap: driven at full speed at a wall from several
// headings, the control point never approaches the nearest wall point
// faster than approach_rate times its disc's clearance (to the one-tick
// hold), the disc stays off the wall, and so the footprint. Without the
// cap (approach_rate = 0) the thin scan zone alone lets it come in faster.
double worstCapExcess(const ApfParams& p, double* min_rho) {
  std::vector<Point2> wall;
  addSegment(wall, {1.0, -3.0}, {1.0, 3.0}, 0.01);
  const double d = 0.2, Rs = kR + d - kCx, rate = 4.0;
  double worst = -1e9;
  *min_rho = 1e9;
  for (const double heading : {0.0, 0.4, -0.8}) {
    ApfFilter f(p);
    Pose2 X{0, 0, heading};
    for (int k = 0; k < 800; ++k) {
      const auto pts = toBody(X, wall);
      const Point2 p0 = bodyPoint(X, d);
      const double rho0 = 1.0 - p0.x - Rs;  // the wall is x = 1
      const Twist2 u = f.filter(inputAt(X, d, &pts, nullptr), {0.22, 0});
      X = integrateUnicycle(X, u, kDt);
      const Point2 p1 = bodyPoint(X, d);
      // approach speed of the control point, against the cap's bound
      const double approach = (p1.x - p0.x) / kDt;
      worst = std::max(worst, approach - rate * std::max(rho0, 0.0));
      *min_rho = std::min(*min_rho, 1.0 - p1.x - Rs);
    }
  }
  return worst;
}

TEST(Apf, ApproachCapIsBarrierLike) {
  ApfParams p;
  ASSERT_EQ(p.approach_rate, 4.0);
  double min_rho = 0.0;
  // Held over a tick on the arc: the bound holds to the arc's sagitta
  // (w is large only while turning away).
  EXPECT_LT(worstCapExcess(p, &min_rho), 5e-3);
  EXPECT_GT(min_rho, 0.0);
  p.approach_rate = 0.0;
  EXPECT_GT(worstCapExcess(p, &min_rho), 0.05);
}

/// Footprint clearance (disc at the centre) to points in W.
double clearance(const Pose2& X, const std::vector<Point2>& pts_W) {
  const Point2 c = bodyPoint(X, kCx);
  double m = std::numeric_limits<double>::infinity();
  for (const Point2& q : pts_W)
    m = std::min(m, std::hypot(c.x - q.x, c.y - q.y));
  return m - kR;
}

TEST(Apf, WallAheadAndNarrowGap) {
  {
    std::vector<Point2> wall;
    addSegment(wall, {1.0, -3.0}, {1.0, 3.0}, 0.01);
    for (const double heading : {0.0, 0.6}) {
      ApfFilter f;
      Pose2 X{0, 0, heading};
      double min_c = 1e9;
      for (int k = 0; k < 1000; ++k) {
        const auto pts = toBody(X, wall);
        const Twist2 u = f.filter(inputAt(X, 0.2, &pts, nullptr), {0.22, 0});
        X = integrateUnicycle(X, u, kDt);
        min_c = std::min(min_c, clearance(X, wall));
      }
      EXPECT_GT(min_c, 0.0) << heading;
      if (heading > 0) {
        EXPECT_GT(X.y, 0.8);
      }
    }
  }
  // A 0.5 m gap between two posts: open to the footprint (point = centre)
  // and passed in its middle; closed to the control point's 0.69 m disc
  // (point = control, the default): held in front of it until the escape
  // takes it round a post, clear.
  for (const char* point : {"centre", "control"}) {
    const std::vector<Point2> posts = {{1.5, 0.25}, {1.5, -0.25}};
    ApfParams p;
    p.point = point;
    ApfFilter f(p);
    Pose2 X{0, 0.04, 0};
    double min_c = 1e9, y_cross = -1;
    for (int k = 0; k < 3000; ++k) {
      const auto pts = toBody(X, posts);
      const double x0 = X.x;
      X = integrateUnicycle(
          X, f.filter(inputAt(X, 0.2, &pts, nullptr), goTo(X, 0.2, {3, 0})),
          kDt);
      if (x0 < 1.5 && X.x >= 1.5) y_cross = std::abs(X.y);
      min_c = std::min(min_c, clearance(X, posts));
    }
    EXPECT_GT(min_c, 0.0) << point;
    if (std::string(point) == "centre") {
      EXPECT_GE(y_cross, 0.0);
      EXPECT_LT(y_cross, 0.03);
      EXPECT_GT(X.x, 2.5);
    } else {
      EXPECT_GT(y_cross, 0.25);
      EXPECT_GT(X.x, 2.5);
    }
  }
}

TEST(Apf, RobotCrossingThePath) {
  ApfFilter f;
  Pose2 X{0, 0, 0};
  Point2 c{1.2, -1.2};
  const Point2 vc{0.0, 0.2};
  double min_c = 1e9;
  for (int k = 0; k < 2000; ++k) {
    std::vector<Neighbour> nbs = {{c, vc, kR}};
    X = integrateUnicycle(
        X, f.filter(inputAt(X, 0.2, nullptr, &nbs), goTo(X, 0.2, {4, 0})), kDt);
    c = {c.x + vc.x * kDt, c.y + vc.y * kDt};
    const Point2 me = bodyPoint(X, kCx);
    min_c = std::min(min_c, std::hypot(me.x - c.x, me.y - c.y) - 2 * kR);
  }
  EXPECT_GT(min_c, 0.0);
  EXPECT_GT(X.x, 3.0);
}

// ------------------------------------------------------ stuck / escape ----

TEST(Stuck, DetectorCountsSpellsLongerThanStuckTime) {
  StuckParams p;
  p.stuck_time_s = 1.005;
  StuckDetector s(p);
  for (int k = 0; k < 100; ++k) EXPECT_FALSE(s.update(0.01, 0.2, 0.0));
  EXPECT_TRUE(s.update(0.01, 0.2, 0.0));  // 1.01 s > 1.005 s
  EXPECT_EQ(s.episodes(), 1);
  // Moving again: released once the mean speed is past the threshold
  // (0.1 m/s, time constant 0.5 s: 0.02 m/s after ~0.11 s).
  int k = 0;
  while (s.update(0.01, 0.2, 0.1)) ++k;
  EXPECT_GE(k, 8);
  EXPECT_LE(k, 14);
  EXPECT_EQ(s.episodes(), 1);
  EXPECT_NEAR(s.stuckTime(), 0.01 * (k + 1), 1e-9);
  // Dithering about zero while the law asks for speed: no progress. The
  // mean starts at the first value (-0.1 m/s) and is within 0.02 m/s of 0
  // after 0.5 ln 5 = 0.8 s; stuck stuck_time_s later.
  StuckDetector d(p);
  int n = 0;
  while (!d.update(0.01, 0.2, n % 2 ? 0.1 : -0.1) && n < 1000) ++n;
  EXPECT_GE(n, 170);
  EXPECT_LE(n, 195);
  // The law asks for nothing: not stuck, whatever the filter does.
  StuckDetector z(p);
  for (int i = 0; i < 500; ++i) EXPECT_FALSE(z.update(0.01, 0.0, 0.0));
}

/// A 1 m wall across the way from (0, 0) to a slot at (2.5, 0). Returns
/// the time stuck was first reported (or -1) and the final distance of the
/// control point to the slot; checks the footprint never touches.
template <class Filter, class Params>
void wallBetween(const Params& p, double* t_stuck, double* final_err,
                 double* min_clear, const Filter** out = nullptr) {
  static Filter* keep = nullptr;
  delete keep;
  keep = new Filter(p);
  Filter& f = *keep;
  std::vector<Point2> wall;
  addSegment(wall, {1.0, -0.5}, {1.0, 0.5}, 0.01);
  const Point2 slot{2.5, 0.0};
  Pose2 X{0, 0, 0};
  *t_stuck = -1;
  *min_clear = 1e9;
  for (int k = 0; k < 6000; ++k) {
    const auto pts = toBody(X, wall);
    X = integrateUnicycle(
        X,
        f.filter(withGoal(inputAt(X, 0.2, &pts, nullptr), slot),
                 goTo(X, 0.2, slot)),
        kDt);
    if (f.stuck() && *t_stuck < 0) *t_stuck = (k + 1) * kDt;
    *min_clear = std::min(*min_clear, clearance(X, wall));
  }
  const Point2 o = bodyPoint(X, 0.2);
  *final_err = std::hypot(o.x - slot.x, o.y - slot.y);
  if (out) *out = keep;
}

TEST(Stuck, CbfReportsTheDeadlockAndEscapesAroundAShortWall) {
  double t, err, clear;
  CbfParams p;
  p.escape.enabled = false;
  const CbfFilter* f = nullptr;
  wallBetween<CbfFilter>(p, &t, &err, &clear, &f);
  EXPECT_GT(t, p.stuck.stuck_time_s);
  EXPECT_LT(t, 15.0);
  EXPECT_GT(err, 1.0);  // pinned in front of the wall
  EXPECT_TRUE(f->stuck());
  EXPECT_EQ(f->stats().escapes, 0);
  EXPECT_GT(clear, 0.0);
  p.escape.enabled = true;
  wallBetween<CbfFilter>(p, &t, &err, &clear, &f);
  EXPECT_GT(t, 0.0);
  EXPECT_GE(f->stats().escapes, 1);
  EXPECT_LT(err, 0.02);  // around the wall and on the slot
  EXPECT_GT(clear, 0.0);
  EXPECT_FALSE(f->stuck());
}

TEST(Stuck, CbfDrivesRoundARobotStoppedJustAheadOfIt) {
  // The crossing's deadlock (docs/avoidance.md): a robot that does not
  // avoid (a navigator's leader) stands just ahead-left of the follower,
  // on its barrier, and the slot is straight on beyond it. The formation's
  // command points into the robot; the escape must be a manoeuvre (turn to
  // the tangent, then drive it) to get round, and must not end before the
  // straight way to the slot is clear.
  CbfParams p;
  p.neighbour_share = 1.0;  // the other robot does not give way
  CbfFilter f(p);
  const Point2 slot{2.5, 0.0};
  const double rr = 2.0 * kR + p.margin_m;
  // Its centre 1 mm beyond the barrier, 25 degrees to the left.
  const double a = 25.0 * kPi / 180.0;
  const Point2 other{kCx + (rr + 1e-3) * std::cos(a),
                     (rr + 1e-3) * std::sin(a)};
  const std::vector<Neighbour> nbs{{other, {0.0, 0.0}, kR}};
  Pose2 X{0, 0, 0};
  double min_h = std::numeric_limits<double>::infinity();
  bool escaped = false;
  for (int k = 0; k < 4000; ++k) {
    const std::vector<Point2> none;
    const ControlInput in = withGoal(inputAt(X, 0.2, &none, &nbs), slot);
    X = integrateUnicycle(X, f.filter(in, goTo(X, 0.2, slot)), kDt);
    escaped = escaped || f.escaping();
    const Point2 c = bodyPoint(X, kCx);
    const Point2 r{c.x - other.x, c.y - other.y};
    min_h = std::min(min_h, dot(r, r) - rr * rr);
  }
  const Point2 o = bodyPoint(X, 0.2);
  EXPECT_TRUE(escaped);
  EXPECT_GE(f.stats().escapes, 1);
  EXPECT_LT(std::hypot(o.x - slot.x, o.y - slot.y), 0.02);
  EXPECT_GE(min_h, -1e-9);
  EXPECT_FALSE(f.stuck());
}

TEST(Stuck, ApfReportsTheDeadlockAndEscapesAroundAShortWall) {
  double t, err, clear;
  ApfParams p;
  p.escape.enabled = false;
  const ApfFilter* f = nullptr;
  wallBetween<ApfFilter>(p, &t, &err, &clear, &f);
  EXPECT_GT(t, p.stuck.stuck_time_s);
  EXPECT_GT(err, 1.0);
  EXPECT_TRUE(f->stuck());
  EXPECT_GT(clear, 0.0);
  p.escape.enabled = true;
  wallBetween<ApfFilter>(p, &t, &err, &clear, &f);
  EXPECT_GE(f->stats().escapes, 1);
  EXPECT_LT(err, 0.02);
  EXPECT_GT(clear, 0.0);
}

TEST(Registry, AvoidanceFiltersAreRegistered) {
  const ParamBook book;
  for (const char* name : {"cbf", "apf"}) {
    const auto f = commandFilters().make(name, book);
    ASSERT_TRUE(f);
    EXPECT_STREQ(f->name(), name);
  }
}

}  // namespace
}  // namespace formsim::formation

// ---------------------------------------------------------- PathTrail ----

using formsim::Point2;

TEST(PathTrail, PointBehindAlongAStraightPath) {
  formsim::formation::PathTrail t(0.02, 20.0);
  for (int i = 0; i <= 500; ++i) t.add({0.01 * i, 0.0});
  Point2 p{9, 9};
  ASSERT_TRUE(t.pointBehind({5.0, 0.0}, 1.5, p));
  EXPECT_NEAR(p.x, 3.5, 1e-9);
  EXPECT_NEAR(p.y, 0.0, 1e-12);
  // From a point ahead of the newest vertex the arc starts there.
  ASSERT_TRUE(t.pointBehind({5.3, 0.0}, 0.5, p));
  EXPECT_NEAR(p.x, 4.8, 1e-9);
  EXPECT_FALSE(t.pointBehind({5.0, 0.0}, 5.5, p));  // not travelled yet
}

TEST(PathTrail, PointBehindRoundACorner) {
  formsim::formation::PathTrail t(0.02, 20.0);
  for (int i = 0; i <= 200; ++i) t.add({0.01 * i, 0.0});
  for (int i = 1; i <= 200; ++i) t.add({2.0, 0.01 * i});
  Point2 p;
  // 2 m up, 1 m along x; the polyline cuts the corner by less than one
  // vertex spacing.
  ASSERT_TRUE(t.pointBehind({2.0, 2.0}, 3.0, p));
  EXPECT_NEAR(p.x, 1.0, 0.02);
  EXPECT_NEAR(p.y, 0.0, 1e-9);
  ASSERT_TRUE(t.pointBehind({2.0, 2.0}, 0.5, p));
  EXPECT_NEAR(p.x, 2.0, 1e-9);
  EXPECT_NEAR(p.y, 1.5, 1e-9);
}

TEST(PathTrail, ForgetsBeyondItsLengthAndSkipsTinySteps) {
  formsim::formation::PathTrail t(0.05, 2.0);
  for (int i = 0; i <= 1000; ++i) t.add({0.01 * i, 0.0});
  // A vertex every 5-6 cm (steps of 1 cm, rounding), about 2 m kept.
  EXPECT_LE(t.size(), 42u);
  EXPECT_GE(t.size(), 33u);
  Point2 p;
  EXPECT_TRUE(t.pointBehind({10.0, 0.0}, 1.9, p));
  EXPECT_NEAR(p.x, 8.1, 1e-9);
  EXPECT_FALSE(t.pointBehind({10.0, 0.0}, 2.5, p));
  t.clear();
  EXPECT_FALSE(t.pointBehind({0.0, 0.0}, 0.1, p));
}
