// formsim formation: the artificial-potential-field filter `apf` (Khatib
// 1986) with a fuzzy switch between formation keeping and avoidance (the
// thesis's prospect: "artificial potential and ... a switching algorithm
// between formation tracking and obstacle avoidance using the Fuzzy Logic
// control"). docs/avoidance.md gives the equations; in short:
//
// Clearance. Scan clusters (nearest per sector about the point p_s): rho =
// |p_s - q| - R_s, with s = d (point = control, the default: the control
// point, whose velocity u is exactly the filter's variable) or s =
// centre_x (point = centre), and R_s = R + |s - centre_x| (the disc about
// p_s holds the footprint disc, R = own_radius_m). Scan points on a known
// neighbour (within its radius + neighbour_skip_m) are left to it.
// Neighbours: rho = |c - c_j| - R - r_j, footprint to footprint.
// Field. Each obstacle with rho < rho0 (scan_influence_m for the scan,
// influence_m for robots) pushes the point along n (from the obstacle to
// p_s, or c_j to c) with the gradient of U = eta/2 (1/rho - 1/rho0)^2:
//   u_rep += eta (1/rho - 1/rho0) / rho^2 n   (rho clamped to min_rho_m),
// |u_rep| capped at max_repulsion_mps.
// Fuzzy switch. x_i = (rho_i - danger_i)/(safe_i - danger_i) with the
// thresholds of obstacle i's source (scan_* or the robots' keys); mu_far =
// smootherstep(min_i x_i) (1 above 1, 0 below 0, C^2, monotone): the AND
// (min) of "far" over all obstacles; mu_near = 1 - mu_far; the obstacle of
// the smallest x_i is the nearest. Rules: FAR -> u_form = u_nom; NEAR ->
// u_avoid = u_nom without its component towards the nearest obstacle,
// plus u_rep. Weighted-average (Sugeno): u_b = mu_far u_form + mu_near
// u_avoid.
// Approach cap (barrier-like, scan clusters within approach_range_m):
//   n_i . u >= -approach_rate max(rho_i, 0),
// u = the closest command to u_b meeting every cap (exact 2-D QP). For
// point = control, n_i . u = d/dt |p_d - q_i|, so rho_i decays at most
// exponentially and the footprint (inside the disc) does not reach q_i.
// Mapping back through the control point (as the FL law): v = u_x,
// w = u_y / d. The limits are left to `saturation` after it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"
#include "formsim/formation/cbf.h"
#include "formsim/formation/control.h"

namespace formsim::formation {

struct ApfParams {
  double eta = 1.5e-3;              ///< field gain eta [m^4/s], > 0
  double min_rho_m = 0.01;          ///< clearance clamp in the field [m], > 0
  double max_repulsion_mps = 0.30;  ///< cap on |u_rep| [m/s]
  /// Robots (the known neighbours, footprint to footprint):
  double influence_m = 0.40;  ///< rho0: no repulsion beyond this clearance
  double danger_m = 0.05;     ///< clearance below which mu_far = 0 [m]
  double safe_m = 0.35;       ///< clearance above which mu_far = 1 [m]
  /// Scan clusters (clearance of the disc about `point`):
  double scan_influence_m = 0.04;  ///< rho0 of the scan [m]
  double scan_danger_m = 0.0;      ///< mu_far = 0 below [m]
  double scan_safe_m = 0.03;       ///< mu_far = 1 above [m]
  /// Barrier-like approach cap on the scan: the point's approach speed to
  /// each cluster at clearance rho is at most approach_rate * rho [1/s]
  /// (0: off), for the clusters within approach_range_m [m].
  double approach_rate = 4.0;
  double approach_range_m = 0.30;
  double sector_deg = 10.0;  ///< clustering sector [deg], in [1, 180]
  /// "control": scan clearances of the control point's disc (d ahead,
  /// radius R + |d - centre_x|, which holds the footprint); "centre": of
  /// the footprint disc (centre_x, radius R).
  std::string point = "control";
  bool use_scan = true;
  bool use_neighbours = true;
  /// Scan points within a known neighbour's radius + neighbour_skip_m of
  /// its broadcast centre are left to that neighbour's own term.
  bool scan_skips_neighbours = true;
  double neighbour_skip_m = 0.1;  ///< [m] >= 0
  StuckParams stuck;
  EscapeParams escape;  ///< the term is added to the blended velocity
  void visit(params::Visitor& v);
};

/// mu_far(rho): 0 for rho <= danger, 1 for rho >= safe, the quintic
/// smootherstep 6x^5 - 15x^4 + 10x^3 of x = (rho - danger)/(safe - danger)
/// in between (C^2, strictly increasing). +inf (nothing seen) gives 1.
double apfFarWeight(double rho_m, double danger_m, double safe_m);
/// ... with the robots' thresholds (danger_m, safe_m).
double apfFarWeight(double rho_m, const ApfParams& p);

/// |gradient| of the potential at clearance rho: eta (1/rho - 1/rho0)/rho^2
/// for rho < rho0 (rho clamped to min_rho_m), else 0 (not capped).
double apfRepulsion(double rho_m, double rho0_m, const ApfParams& p);
/// ... with the robots' rho0 = influence_m.
double apfRepulsion(double rho_m, const ApfParams& p);

class ApfFilter final : public CommandFilter {
 public:
  explicit ApfFilter(const ApfParams& p = {});
  Twist2 filter(const ControlInput& in, const Twist2& u) override;
  const char* name() const override { return "apf"; }

  const ApfParams& params() const { return p_; }
  bool stuck() const { return stuck_.stuck(); }
  bool escaping() const { return escaping_; }
  const StuckDetector& stuckDetector() const { return stuck_; }
  const StuckDetector* deadlock() const override { return &stuck_; }
  const AvoidanceStats& stats() const { return stats_; }
  /// Of the last call: the nearest clearance [m] and the weight mu_far.
  double nearestClearance() const { return rho_min_; }
  double farWeight() const { return mu_far_; }

 private:
  ApfParams p_;
  StuckDetector stuck_;
  bool escaping_ = false;
  AvoidanceStats stats_;
  double rho_min_ = 0.0, mu_far_ = 1.0;
  bool centre_ = false;
  std::vector<ObstacleCluster> clusters_;
  std::vector<std::int32_t> scratch_;
  std::vector<Point2> nb_B_;    ///< scratch: the neighbours' centres in B
  std::vector<double> nb_r2_;   ///< their skip discs' squared radii
  std::vector<HalfPlane> cap_;  ///< the approach caps of this call
};

}  // namespace formsim::formation
