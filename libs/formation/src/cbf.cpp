// The cbf safety filter, the exact 2-D QP and what the avoidance filters
// share. docs/avoidance.md derives the equations.
#include "formsim/formation/cbf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "formsim/core/angles.h"

namespace formsim::formation {

namespace {

/// atan2 by a minimax polynomial of atan on [0, 1] (|error| <= 2.03e-4 rad,
/// largest at 45 degrees), in [-pi, pi]. Only used to pick a clustering
/// sector.
inline double fastAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0) return 0.0;
  const double a = mn / mx, s = a * a;
  double r = ((-0.0464964749 * s + 0.15931422) * s - 0.327622764) * s * a + a;
  if (ay > ax) r = 0.5 * kPi - r;
  if (x < 0.0) r = kPi - r;
  return y < 0.0 ? -r : r;
}

/// The QP on constraints already normalised (|a| = 1, or a = 0).
bool solveNormalised(const HalfPlane* c, int n, const Point2& u0, Point2& u,
                     double tol) {
  u = u0;
  for (int i = 0; i < n; ++i) {
    const HalfPlane& ci = c[i];
    if (ci.ax * u.x + ci.ay * u.y >= ci.b - tol) continue;
    if (ci.ax == 0.0 && ci.ay == 0.0) return false;  // 0 >= b > 0
    // The optimum moves onto the line a_i . u = b_i: u = a_i b_i + t dir.
    const double dx = -ci.ay, dy = ci.ax;
    const double px = ci.ax * ci.b, py = ci.ay * ci.b;
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    for (int j = 0; j < i; ++j) {
      const HalfPlane& cj = c[j];
      const double den = cj.ax * dx + cj.ay * dy;
      const double num = cj.b - (cj.ax * px + cj.ay * py);
      if (std::abs(den) < 1e-14) {
        if (num > tol) return false;  // parallel and excluded
        continue;
      }
      const double t = num / den;
      if (den > 0.0)
        lo = std::max(lo, t);
      else
        hi = std::min(hi, t);
    }
    if (lo > hi + tol) return false;
    double t = dx * u0.x + dy * u0.y;  // projection of u0 on the line
    if (lo > hi)
      t = 0.5 * (lo + hi);
    else
      t = std::clamp(t, lo, hi);
    u = {px + t * dx, py + t * dy};
  }
  return true;
}

inline void addNormalised(std::vector<HalfPlane>& c, double ax, double ay,
                          double b) {
  const double n = std::sqrt(ax * ax + ay * ay);
  if (n > 0.0)
    c.push_back({ax / n, ay / n, b / n});
  else
    c.push_back({0.0, 0.0, b});
}

}  // namespace

void clusterNearest(const std::vector<Point2>& points_B, double ox,
                    double range_m, int sectors,
                    std::vector<ObstacleCluster>& out,
                    std::vector<std::int32_t>& scratch) {
  clusterNearest(points_B, ox, range_m, sectors, nullptr, nullptr, 0, out,
                 scratch);
}

void clusterNearest(const std::vector<Point2>& points_B, double ox,
                    double range_m, int sectors, const Point2* skip_c,
                    const double* skip_r2, std::size_t n_skip,
                    std::vector<ObstacleCluster>& out,
                    std::vector<std::int32_t>& scratch) {
  out.clear();
  sectors = std::max(1, sectors);
  scratch.assign(static_cast<std::size_t>(sectors), -1);
  const double range2 = range_m * range_m;
  const double per_rad = sectors / (2.0 * kPi);
  for (const Point2& q : points_B) {
    const double dx = q.x - ox, dy = q.y;
    const double d2 = dx * dx + dy * dy;
    if (!(d2 <= range2)) continue;  // also drops NaN
    int k = static_cast<int>((fastAtan2(dy, dx) + kPi) * per_rad);
    k = std::clamp(k, 0, sectors - 1);
    std::int32_t& idx = scratch[static_cast<std::size_t>(k)];
    // Only a point that would be kept is tested against the discs (most
    // are not the nearest of their sector): the same points are kept.
    if (idx >= 0 && !(d2 < out[static_cast<std::size_t>(idx)].dist_m)) continue;
    bool skip = false;
    for (std::size_t j = 0; j < n_skip && !skip; ++j) {
      const double sx = q.x - skip_c[j].x, sy = q.y - skip_c[j].y;
      skip = sx * sx + sy * sy <= skip_r2[j];
    }
    if (skip) continue;
    if (idx < 0) {
      idx = static_cast<std::int32_t>(out.size());
      out.push_back({q, d2});
    } else if (d2 < out[static_cast<std::size_t>(idx)].dist_m) {
      out[static_cast<std::size_t>(idx)] = {q, d2};
    }
  }
  for (ObstacleCluster& c : out) c.dist_m = std::sqrt(c.dist_m);
}

void neighbourSkipRadii2(const std::vector<Neighbour>& neighbours,
                         double skip_m, std::vector<double>& r2) {
  r2.resize(neighbours.size());
  for (std::size_t j = 0; j < neighbours.size(); ++j) {
    const double r = neighbours[j].radius_m + skip_m;
    r2[j] = r * r;
  }
}

bool solveQp2(const std::vector<HalfPlane>& c, const Point2& u0, Point2& u,
              double tol) {
  std::vector<HalfPlane> n;
  n.reserve(c.size());
  for (const HalfPlane& h : c) addNormalised(n, h.ax, h.ay, h.b);
  return solveNormalised(n.data(), static_cast<int>(n.size()), u0, u, tol);
}

// ------------------------------------------------------------ stuck ----

void StuckParams::visit(params::Visitor& v) {
  v.real("stuck_speed_mps", stuck_speed_mps, "m/s",
         "stuck: the mean filtered |v| below this while the law's mean "
         "asks for more",
         params::Range::positive());
  v.real("stuck_time_s", stuck_time_s, "s",
         "stuck: for longer than this (deadlock detector)",
         params::Range::positive());
  v.real("stuck_smoothing_s", stuck_smoothing_s, "s",
         "time constant of the running means of the law's and the filtered "
         "v the detector compares (a command dithering about 0 makes no "
         "progress)",
         params::Range::positive());
}

void EscapeParams::visit(params::Visitor& v, bool manoeuvre) {
  v.flag("escape", enabled,
         manoeuvre ? "when stuck, drive round the nearest obstacle by the "
                     "right-hand rule (turn to its tangent, then drive it)"
                   : "when stuck, add a tangential term (right-hand rule "
                     "around the nearest obstacle)");
  v.real("escape_speed_mps", speed_mps, "m/s",
         manoeuvre ? "the escape's driving speed along the tangent"
                   : "magnitude of the escape's tangential term",
         params::Range::nonNegative());
  if (manoeuvre) {
    v.real("escape_turn_gain", turn_gain, "1/s",
           "cbf: the escape turns at this many rad/s per rad of heading off "
           "the tangent (within the robot's limit)",
           params::Range::positive());
    v.real("escape_outward_deg", outward_deg, "deg",
           "cbf: the escape's heading leans this far off the tangent, away "
           "from the obstacle (so that driving it opens the barrier)",
           params::Range::closed(0.0, 90.0));
  }
  v.real("escape_release", release, "-",
         manoeuvre ? "escape ends when the filtered nominal keeps this "
                     "fraction of the nominal and the straight way to the "
                     "slot clears the nearest obstacle"
                   : "escape ends when the command without it keeps this "
                     "fraction of the nominal",
         {0.0, 1.0, true, false});
}

bool StuckDetector::update(double dt_s, double nominal_speed_mps,
                           double filtered_speed_mps) {
  if (!(dt_s > 0.0)) return stuck_;
  // Signed averages: a command that dithers about zero (noisy estimates at
  // an obstacle) makes no progress and averages to ~0.
  if (first_) {
    nominal_avg_ = nominal_speed_mps;
    filtered_avg_ = filtered_speed_mps;
    first_ = false;
  } else {
    const double a = std::min(1.0, dt_s / p_.stuck_smoothing_s);
    nominal_avg_ += a * (nominal_speed_mps - nominal_avg_);
    filtered_avg_ += a * (filtered_speed_mps - filtered_avg_);
  }
  const double thr = p_.stuck_speed_mps;
  if (std::abs(nominal_avg_) > thr && std::abs(filtered_avg_) < thr) {
    blocked_s_ += dt_s;
    if (!stuck_ && blocked_s_ > p_.stuck_time_s) {
      stuck_ = true;
      ++episodes_;
    }
    if (stuck_) stuck_total_s_ += dt_s;
  } else {
    blocked_s_ = 0.0;
    stuck_ = false;
  }
  return stuck_;
}

// -------------------------------------------------------------- cbf ----

void CbfParams::visit(params::Visitor& v) {
  v.real("kappa", kappa, "1/s",
         "barrier rate: hdot >= -kappa h (keep kappa * dt <= 1)",
         params::Range::positive());
  v.real("margin_m", margin_m, "m", "clearance kept beyond the footprint",
         params::Range::nonNegative());
  v.real("range_m", range_m, "m",
         "scan points farther than this from the barrier point are ignored",
         params::Range::positive());
  v.real("sector_deg", sector_deg, "deg",
         "clustering: the nearest scan point per sector of this width",
         params::Range::closed(1.0, 180.0));
  v.choice("point", point, {"control", "centre"},
           "barrier point: control (d ahead, radius R + |d - centre_x|) or "
           "centre (footprint centre, radius R)");
  v.flag("use_scan", use_scan, "constraints from the follower's scan points");
  v.flag("use_neighbours", use_neighbours,
         "constraints from the known neighbours");
  v.real("neighbour_share", neighbour_share, "-",
         "share of a neighbour's barrier this robot takes (0.5: reciprocal)",
         {0.0, 1.0, true, false});
  v.flag("neighbour_velocity", neighbour_velocity,
         "use the neighbours' velocities v_W (else taken as 0)");
  v.flag("discrete_correction", discrete_correction,
         "tighten for the held command over dt (h >= 0 at every tick)");
  v.flag("enforce_limits", enforce_limits,
         "the robot's limits of [saturation] as constraints of the QP");
  v.flag("scan_skips_neighbours", scan_skips_neighbours,
         "scan points within a known neighbour's radius + neighbour_skip_m "
         "of its broadcast centre are left to that neighbour's barrier (the "
         "control point's disc would keep a follower off a slot right "
         "behind another robot)");
  v.real("neighbour_skip_m", neighbour_skip_m, "m",
         "how far beyond a neighbour's footprint radius scan points count "
         "as that neighbour (its broadcast position is noisy and late)",
         params::Range::nonNegative());
  stuck.visit(v);
  escape.visit(v, true);
}

CbfFilter::CbfFilter(const CbfParams& p, const SaturationParams& limits)
    : p_(p), limits_(limits), stuck_(p.stuck) {
  if (p_.point != "control" && p_.point != "centre")
    throw std::invalid_argument("cbf: point must be control or centre, not '" +
                                p_.point + "'");
  centre_ = p_.point == "centre";
  cons_.reserve(128);
  work_.reserve(128);
  barriers_.reserve(64);
  clusters_.reserve(64);
}

void CbfFilter::build(const ControlInput& in, double d) {
  cons_.clear();
  barriers_.clear();
  const Perception& per = in.perception;
  const double cx = per.centre_x_m;
  const double s = centre_ ? cx : d;  // barrier point (s, 0) in B
  double sig = s / d;                 // u_s = (u_x, sig u_y)
  const double rho = per.own_radius_m + std::abs(s - cx);

  // Limits: |u_x| <= v_max, |u_y| <= d w_max, wheels |u_x +- k u_y| <= v_w.
  const double vmax = limits_.max_v_mps, uymax = d * limits_.max_w_radps;
  const double k = 0.5 * limits_.wheel_separation_m / d;
  const double vw = limits_.wheel_radius_m * limits_.max_wheel_radps;
  if (p_.enforce_limits) {
    cons_.push_back({-1.0, 0.0, -vmax});
    cons_.push_back({1.0, 0.0, -vmax});
    cons_.push_back({0.0, -1.0, -uymax});
    cons_.push_back({0.0, 1.0, -uymax});
    addNormalised(cons_, -1.0, -k, -vw);
    addNormalised(cons_, 1.0, k, -vw);
    addNormalised(cons_, -1.0, k, -vw);
    addNormalised(cons_, 1.0, -k, -vw);
  }
  n_limits_ = static_cast<int>(cons_.size());

  // Discrete-step correction: beta = |r| U_s dt / d, U_s >= max |u_s|.
  double beta_per_r = 0.0;
  if (p_.discrete_correction && in.dt_s > 0.0) {
    const double ux = std::min(vmax, vw);
    const double uy = std::min(uymax, vw / k);
    beta_per_r = std::sqrt(ux * ux + sig * sig * uy * uy) * in.dt_s / d;
  }
  const auto add = [&](const Point2& r, double h, double b, double clearance) {
    const double ax = 2.0 * r.x, ay = 2.0 * r.y * sig;
    const double beta = beta_per_r * std::sqrt(r.x * r.x + r.y * r.y);
    if (beta > 0.0) {
      addNormalised(cons_, ax, ay - beta, b);
      addNormalised(cons_, ax, ay + beta, b);
    } else {
      addNormalised(cons_, ax, ay, b);
    }
    barriers_.push_back({r, h, clearance});
  };

  const double kappa = p_.kappa;
  // The known neighbours' footprint centres in B, once: the scan's points
  // on them are skipped and their barriers are built from them.
  nb_B_.clear();
  if (p_.use_neighbours && per.neighbours) {
    const double ct = in.cos_th, st = in.sin_th;
    for (const Neighbour& nb : *per.neighbours) {
      const double wx = nb.p_W.x - in.pose.x, wy = nb.p_W.y - in.pose.y;
      nb_B_.push_back({ct * wx + st * wy, -st * wx + ct * wy});
    }
  }
  if (p_.use_scan && per.obstacles_B) {
    const int sectors =
        std::max(1, static_cast<int>(std::lround(360.0 / p_.sector_deg)));
    // Scan points on a known neighbour's footprint are left to its own
    // (centre-to-centre) barrier: the control point's disc, much larger
    // than the footprint, would keep a follower off a slot right behind
    // another robot (a column).
    std::size_t n_skip = 0;
    if (p_.scan_skips_neighbours && !nb_B_.empty()) {
      neighbourSkipRadii2(*per.neighbours, p_.neighbour_skip_m, nb_r2_);
      n_skip = nb_B_.size();
    }
    clusterNearest(*per.obstacles_B, s, p_.range_m, sectors, nb_B_.data(),
                   nb_r2_.data(), n_skip, clusters_, scratch_);
    const double rr = rho + p_.margin_m;
    for (const ObstacleCluster& c : clusters_) {
      const Point2 r{s - c.q_B.x, -c.q_B.y};
      const double h = c.dist_m * c.dist_m - rr * rr;
      add(r, h, -kappa * h, c.dist_m - rr);
    }
  }
  if (p_.use_neighbours && per.neighbours) {
    // Neighbours: the symmetric footprint-centre barrier (both points are
    // footprint centres, whatever `point`), so that the split composes.
    const double sig_c = cx / d;
    double beta_c = 0.0;
    if (p_.discrete_correction && in.dt_s > 0.0) {
      const double ux = std::min(vmax, vw);
      const double uy = std::min(uymax, vw / k);
      beta_c = std::sqrt(ux * ux + sig_c * sig_c * uy * uy) * in.dt_s / d;
    }
    sig = sig_c;
    beta_per_r = beta_c;
    const double ct = in.cos_th, st = in.sin_th;
    for (std::size_t j = 0; j < nb_B_.size(); ++j) {
      const Neighbour& nb = (*per.neighbours)[j];
      const Point2& c_B = nb_B_[j];
      const Point2 r{cx - c_B.x, -c_B.y};
      const double dist = std::sqrt(r.x * r.x + r.y * r.y);
      const double rr = per.own_radius_m + nb.radius_m + p_.margin_m;
      if (dist - rr > p_.range_m) continue;
      const double h = dist * dist - rr * rr;
      double b = -p_.neighbour_share * kappa * h;
      if (p_.neighbour_velocity) {
        const Point2 v_B{ct * nb.v_W.x + st * nb.v_W.y,
                         -st * nb.v_W.x + ct * nb.v_W.y};
        b += 2.0 * (r.x * v_B.x + r.y * v_B.y);
      }
      add(r, h, b, dist - rr);
    }
  }
}

bool CbfFilter::wayOpen(const Barrier& b, const TrackingError& e) {
  // The slot is at e from the control point (in B), the obstacle at -r
  // from the barrier point. Open: the obstacle is behind, beside the way
  // by at least the barrier's radius (rr^2 = |r|^2 - h), or beyond the
  // slot.
  const double n = e.norm();
  if (!(n > 0.0)) return true;
  const double ax = e.x_e / n, ay = e.y_e / n;
  const double along = -(b.r.x * ax + b.r.y * ay);
  if (along <= 0.0) return true;
  const double lateral = std::abs(b.r.x * ay - b.r.y * ax);
  const double rr2 = b.r.x * b.r.x + b.r.y * b.r.y - b.h;
  return lateral * lateral >= rr2 || along * along >= (n * n + rr2);
}

bool CbfFilter::solve(const Point2& u0, Point2& u) {
  const int n = static_cast<int>(cons_.size());
  if (solveNormalised(cons_.data(), n, u0, u, 1e-12)) return true;
  // Fallback: no barrier may decrease (b -> min(b, 0)); u = 0 is feasible.
  ++stats_.infeasible;
  work_.assign(cons_.begin(), cons_.end());
  for (int i = n_limits_; i < n; ++i)
    work_[static_cast<std::size_t>(i)].b =
        std::min(work_[static_cast<std::size_t>(i)].b, 0.0);
  if (!solveNormalised(work_.data(), n, u0, u, 1e-12)) u = {0.0, 0.0};
  return false;
}

Twist2 CbfFilter::filter(const ControlInput& in, const Twist2& cmd) {
  ++stats_.calls;
  const double d = std::max(in.slot.offset_m, 1e-3);
  const Point2 u0{cmd.v, d * cmd.w};
  build(in, d);
  stats_.last_constraints = static_cast<int>(cons_.size());

  if (barriers_.empty()) {
    // Nothing in range: the filter is the saturation filter (the same
    // scaling, which keeps the curvature), so that away from obstacles a
    // follower on cbf moves exactly as one on saturation; the QP's
    // projection onto the limits is only for when barriers bind too.
    escaping_ = false;
    Twist2 out = cmd;
    if (p_.enforce_limits) {
      SaturationParams on = limits_;
      on.enabled = true;
      out = saturate(cmd, on);
    }
    stats_.min_h = std::numeric_limits<double>::infinity();
    if (std::abs(out.v - cmd.v) + std::abs(out.w - cmd.w) > 1e-12)
      ++stats_.constrained;
    stuck_.update(in.dt_s, u0.x, out.v);
    stats_.stuck_episodes = stuck_.episodes();
    stats_.stuck_time_s = stuck_.stuckTime();
    return out;
  }

  Point2 u;
  solve(u0, u);

  // The nearest barrier (smallest clearance), for the escape rule.
  const Barrier* nearest = nullptr;
  stats_.min_h = std::numeric_limits<double>::infinity();
  for (const Barrier& b : barriers_) {
    stats_.min_h = std::min(stats_.min_h, b.h);
    if (!nearest || b.clearance < nearest->clearance) nearest = &b;
  }

  if (escaping_) {
    // Release when the unbiased filtered command keeps escape_release of
    // the limited nominal along it and the straight way to the slot passes
    // clear of the nearest obstacle.
    Point2 ub;
    if (!solveNormalised(cons_.data(), n_limits_, u0, ub, 1e-12)) ub = u0;
    const double nb2 = ub.x * ub.x + ub.y * ub.y;
    if (!nearest || nb2 < 1e-12 ||
        (u.x * ub.x + u.y * ub.y >= p_.escape.release * nb2 &&
         (!in.leader.valid || wayOpen(*nearest, in.error)))) {
      escaping_ = false;
    } else {
      const double rn = std::hypot(nearest->r.x, nearest->r.y);
      if (rn > 0.0) {
        // The manoeuvre of a unicycle, without the formation's pull (which
        // would turn it back to the obstacle): turn towards the right-hand
        // tangent leaned outward, drive along it as it comes ahead; the
        // barriers still hold.
        const Point2 n{nearest->r.x / rn, nearest->r.y / rn};
        const Point2 t = rightHandTangent(n);
        const double lean = deg2rad(p_.escape.outward_deg);
        const double c = std::cos(lean), so = std::sin(lean);
        const double e = std::atan2(t.y * c + n.y * so, t.x * c + n.x * so);
        const double w = std::clamp(p_.escape.turn_gain * e,
                                    -limits_.max_w_radps, limits_.max_w_radps);
        solve({p_.escape.speed_mps * std::max(0.0, std::cos(e)), d * w}, u);
      }
    }
  }
  if (std::abs(u.x - u0.x) + std::abs(u.y - u0.y) > 1e-12) ++stats_.constrained;

  stuck_.update(in.dt_s, u0.x, u.x);
  if (p_.escape.enabled && stuck_.stuck() && !escaping_ && nearest) {
    escaping_ = true;
    ++stats_.escapes;
  }
  stats_.stuck_episodes = stuck_.episodes();
  stats_.stuck_time_s = stuck_.stuckTime();
  return {u.x, u.y / d};
}

}  // namespace formsim::formation
