// formsim formation: the control-barrier-function safety filter `cbf`, and
// what both avoidance filters (cbf, apf) share: scan-point clustering, the
// exact 2-D QP solver and the deadlock ("stuck") detector.
//
// docs/avoidance.md derives every equation used here; in short:
//
// Frames. B is the follower's body frame (origin on the wheel axle, x
// ahead). The QP variable is the control-point velocity u = (v, d w) in B
// (d = slot.offset_m): (v, w) = (u_x, u_y / d) exactly. A point on the body
// axis at x = s moves with u_s = (u_x, (s/d) u_y) in B, plus the frame's
// rotation -w S r for a relative vector r, which is orthogonal to r and so
// drops out of every distance rate: for q fixed in W and r = p_s - q (in B)
//   d/dt |r|^2 = 2 r . u_s.
//
// Barrier. For scan points the barrier point is the control point (s = d,
// default) or the footprint centre (s = centre_x_m). Its clearance radius
// rho_s = own_radius + |s - centre_x| (the disc of radius rho_s about the
// point contains the footprint disc: conservative, exact for s = centre_x).
// Per obstacle cluster q: h = |r|^2 - (rho_s + margin)^2, constraint
// 2 r . u_s >= -kappa h. Between robots the barrier is always the
// symmetric footprint-centre one, h = |c - c_j|^2 - (R + r_j + margin)^2
// with u_c = (u_x, (centre_x/d) u_y), constraint 2 r . u_c >= -share kappa h
// + 2 r . v_j (share = 1/2: each robot takes half, Wang, Ames & Egerstedt
// 2017; v_j = Neighbour::v_W in B if neighbour_velocity, else 0).
// Discrete step: with (v, w) held over dt on the exact arc, the term
// -beta |u_y| (beta = |r| U_s dt / d, U_s the largest |u_s| allowed by the
// limits) bounds the arc's curvature, so h_{k+1} >= (1 - kappa dt) h_k: h
// stays >= 0 at every tick when kappa dt <= 1. |u_y| splits the constraint
// into two linear ones.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"
#include "formsim/formation/control.h"
#include "formsim/formation/controller.h"

namespace formsim::formation {

// ------------------------------------------------------- clustering ----

/// The nearest scan point of one angular sector.
struct ObstacleCluster {
  Point2 q_B;           ///< the point, in B [m]
  double dist_m = 0.0;  ///< its distance from the clustering origin [m]
};

/// Keeps, of the points within `range_m` of the origin (ox, 0) in B, the
/// nearest one per angular sector (sectors of 360/`sectors` degrees about
/// the origin, bearing by a polynomial atan2, |error| <= 2.03e-4 rad). Appends
/// them to `out` (cleared first) in the order their sectors were first
/// met. `scratch` is reused storage (no allocation once grown). Non-finite
/// points are skipped.
void clusterNearest(const std::vector<Point2>& points_B, double ox,
                    double range_m, int sectors,
                    std::vector<ObstacleCluster>& out,
                    std::vector<std::int32_t>& scratch);
/// The squared radii of the known neighbours' skip discs (footprint radius
/// + skip_m), for the overload below; `r2` is resized to match.
void neighbourSkipRadii2(const std::vector<Neighbour>& neighbours,
                         double skip_m, std::vector<double>& r2);
/// The same, leaving out the points within the discs (skip_c[j],
/// sqrt(skip_r2[j])), j < n_skip (the known neighbours' footprints).
void clusterNearest(const std::vector<Point2>& points_B, double ox,
                    double range_m, int sectors, const Point2* skip_c,
                    const double* skip_r2, std::size_t n_skip,
                    std::vector<ObstacleCluster>& out,
                    std::vector<std::int32_t>& scratch);

// ------------------------------------------------------- the QP --------

/// One linear constraint a . u >= b on u in R^2.
struct HalfPlane {
  double ax = 0.0, ay = 0.0, b = 0.0;
};

/// min |u - u0|^2 subject to a_i . u >= b_i for all i, solved exactly by
/// Seidel's incremental algorithm adapted to the QP (as in RVO2's 2-D
/// programs): the optimum of constraints 1..i-1 is kept; if it violates
/// constraint i, the new optimum lies on the line a_i . u = b_i and is the
/// projection of u0 on that line clamped to the interval the constraints
/// 1..i-1 leave on it (a 1-D problem). Constraints are normalised to unit
/// |a| first. Returns false if the set is empty (to `tol` in the normalised
/// units, m/s); `u` is then unspecified. O(n) per constraint that moves the
/// optimum; exact up to rounding (no iterations, no tolerance on optimality).
bool solveQp2(const std::vector<HalfPlane>& c, const Point2& u0, Point2& u,
              double tol = 1e-12);

// ------------------------------------------------------- deadlock ------

/// "Stuck": the filtered command's linear speed is below `stuck_speed_mps`
/// while the law asks for more than that, continuously for longer than
/// `stuck_time_s`. Both speeds are signed running means (first-order, time
/// constant `stuck_smoothing_s`, started at the first values), so that a
/// command dithering about zero at an obstacle counts as no progress.
/// Deterministic; one per filter instance (each follower has its own).
struct StuckParams {
  double stuck_speed_mps = 0.02;   ///< speed threshold [m/s], > 0
  double stuck_time_s = 2.0;       ///< how long before "stuck" [s], > 0
  double stuck_smoothing_s = 0.5;  ///< the running means' time constant [s]
  void visit(params::Visitor& v);
};

/// The escape rule of a stuck avoidance filter, the right-hand rule around
/// the nearest obstacle. apf adds a tangential term to its command until
/// the command keeps `release` of the nominal again. cbf drives a
/// manoeuvre instead of the formation's command: turn towards the tangent
/// leaned `outward_deg` away from the obstacle (w = turn_gain * heading
/// error), drive it at speed_mps * cos(error) as it comes ahead, all
/// through the QP; it ends when the QP keeps `release` of the nominal and
/// the straight way to the slot clears the nearest obstacle.
struct EscapeParams {
  bool enabled = true;        ///< escape when stuck
  double speed_mps = 0.15;    ///< the tangential term / driving speed [m/s]
  double turn_gain = 2.0;     ///< cbf: turn rate per heading error [1/s] > 0
  double outward_deg = 30.0;  ///< cbf: lean off the tangent [deg], [0, 90]
  double release = 0.9;       ///< fraction of the nominal that ends it, (0, 1]
  /// `manoeuvre`: also the keys of cbf's turn-then-drive escape
  /// (turn_gain, outward_deg), which apf does not use.
  void visit(params::Visitor& v, bool manoeuvre = false);
};

class StuckDetector {
 public:
  explicit StuckDetector(const StuckParams& p = {}) : p_(p) {}
  /// One control period of `dt_s`; returns stuck().
  bool update(double dt_s, double nominal_speed_mps, double filtered_speed_mps);
  bool stuck() const { return stuck_; }
  /// How long the current blocked spell has lasted [s] (0 if moving).
  double blockedFor() const { return blocked_s_; }
  /// Spells that reached "stuck" (each counted once).
  std::int64_t episodes() const { return episodes_; }
  /// Total time spent stuck [s].
  double stuckTime() const { return stuck_total_s_; }
  void reset() { *this = StuckDetector(p_); }
  const StuckParams& params() const { return p_; }

 private:
  StuckParams p_;
  bool stuck_ = false, first_ = true;
  double nominal_avg_ = 0.0, filtered_avg_ = 0.0;
  double blocked_s_ = 0.0, stuck_total_s_ = 0.0;
  std::int64_t episodes_ = 0;
};

// ------------------------------------------------------- cbf -----------

struct CbfParams {
  double kappa = 2.0;        ///< barrier rate kappa [1/s]; keep kappa dt <= 1
  double margin_m = 0.02;    ///< extra clearance beyond the footprint [m] >= 0
  double range_m = 1.0;      ///< scan points farther from the point ignored [m]
  double sector_deg = 10.0;  ///< clustering sector [deg], in [1, 180]
  /// "control": barrier on the control point (d ahead; rho = R + |d - cx|);
  /// "centre": on the footprint centre (rho = R, exact disc).
  std::string point = "control";
  bool use_scan = true;        ///< constraints from obstacles_B
  bool use_neighbours = true;  ///< constraints from neighbours
  /// Share of a neighbour constraint this robot takes, in (0, 1] (0.5:
  /// reciprocal, both robots filtered; 1: the other does not avoid).
  double neighbour_share = 0.5;
  bool neighbour_velocity = true;   ///< use Neighbour::v_W (else taken as 0)
  bool discrete_correction = true;  ///< the -beta |u_y| term (dt from input)
  /// The robot's limits ([saturation]: one home for them) as constraints
  /// of the QP.
  bool enforce_limits = true;
  /// Scan points within a known neighbour's radius + neighbour_skip_m of
  /// its (broadcast) centre are left to the neighbour's barrier.
  bool scan_skips_neighbours = true;
  double neighbour_skip_m = 0.1;  ///< [m] >= 0
  StuckParams stuck;
  EscapeParams escape;  ///< the bias is added to u_nom
  void visit(params::Visitor& v);
};

/// Counters an avoidance filter keeps (per instance, i.e. per follower).
struct AvoidanceStats {
  std::int64_t calls = 0;
  std::int64_t constrained = 0;  ///< calls where the command was changed
  std::int64_t infeasible = 0;   ///< calls that used the fallback
  std::int64_t escapes = 0;      ///< escape manoeuvres started
  std::int64_t stuck_episodes = 0;
  double stuck_time_s = 0.0;
  int last_constraints = 0;  ///< constraints in the last QP (cbf)
  double min_h = 0.0;        ///< smallest barrier value in the last call [m^2]
};

/// The safety filter. Fallback when the constraints are infeasible (boxed
/// in, or a barrier already violated): every barrier's right-hand side b is
/// replaced by min(b, 0) ("no barrier may decrease") and the QP re-solved;
/// u = 0 satisfies that set, so it always has a solution. Counted in
/// stats().infeasible.
class CbfFilter final : public CommandFilter {
 public:
  /// `limits`: the robot's speed limits (the [saturation] section's).
  explicit CbfFilter(const CbfParams& p = {},
                     const SaturationParams& limits = {});
  Twist2 filter(const ControlInput& in, const Twist2& u) override;
  const char* name() const override { return "cbf"; }

  const CbfParams& params() const { return p_; }
  const SaturationParams& limits() const { return limits_; }
  bool stuck() const { return stuck_.stuck(); }
  bool escaping() const { return escaping_; }
  const StuckDetector& stuckDetector() const { return stuck_; }
  const StuckDetector* deadlock() const override { return &stuck_; }
  const AvoidanceStats& stats() const { return stats_; }
  /// The constraints of the last call (limits first, then barriers), in u.
  const std::vector<HalfPlane>& constraints() const { return cons_; }

 private:
  // One barrier: its relative vector r (in the u_s space), h, and where its
  // constraints start in cons_.
  struct Barrier {
    Point2 r;
    double h = 0.0, clearance = 0.0;
  };
  void build(const ControlInput& in, double d);
  bool solve(const Point2& u0, Point2& u);
  /// Whether the way to the slot (the tracking error, in B) clears the
  /// barrier's obstacle.
  static bool wayOpen(const Barrier& b, const TrackingError& e);

  CbfParams p_;
  SaturationParams limits_;
  bool centre_ = false;
  StuckDetector stuck_;
  bool escaping_ = false;
  AvoidanceStats stats_;
  std::vector<Point2> nb_B_;  ///< scratch: the neighbours' centres in B
  std::vector<double> nb_r2_;
  int n_limits_ = 0;
  std::vector<HalfPlane> cons_, work_;
  std::vector<Barrier> barriers_;
  std::vector<ObstacleCluster> clusters_;
  std::vector<std::int32_t> scratch_;
};

/// The unit tangent of the right-hand rule about an obstacle seen along n
/// (unit, from the obstacle to the robot's point): t = (n_y, -n_x), i.e.
/// turn left and keep the obstacle on the right.
inline Point2 rightHandTangent(const Point2& n) { return {n.y, -n.x}; }

}  // namespace formsim::formation
