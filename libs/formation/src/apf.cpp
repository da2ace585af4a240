// The apf filter: Khatib's repulsive field with a fuzzy switch to the
// formation command. docs/avoidance.md derives the equations.
#include "formsim/formation/apf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace formsim::formation {

void ApfParams::visit(params::Visitor& v) {
  v.real("eta", eta, "m^4/s",
         "field gain: u_rep = eta (1/rho - 1/rho0) / rho^2 per obstacle",
         params::Range::positive());
  v.real("min_rho_m", min_rho_m, "m", "clearance clamp inside the field",
         params::Range::positive());
  v.real("max_repulsion_mps", max_repulsion_mps, "m/s",
         "cap on the summed repulsive point velocity",
         params::Range::positive());
  v.real("influence_m", influence_m, "m",
         "robots: rho0, neighbours at a larger footprint clearance do not "
         "repel",
         params::Range::positive());
  v.real("danger_m", danger_m, "m",
         "robots: fuzzy switch, avoidance only below this clearance",
         params::Range::nonNegative());
  v.real("safe_m", safe_m, "m",
         "robots: fuzzy switch, formation command only above this clearance "
         "(> danger_m)",
         params::Range::positive());
  v.real("scan_influence_m", scan_influence_m, "m",
         "scan: rho0, scan clusters at a larger clearance (of the disc about "
         "point) do not repel",
         params::Range::positive());
  v.real("scan_danger_m", scan_danger_m, "m",
         "scan: fuzzy switch, avoidance only below this clearance",
         params::Range::nonNegative());
  v.real("scan_safe_m", scan_safe_m, "m",
         "scan: fuzzy switch, formation command only above this clearance "
         "(> scan_danger_m)",
         params::Range::positive());
  v.real("approach_rate", approach_rate, "1/s",
         "barrier-like cap: the point approaches a scan cluster at clearance "
         "rho at most at approach_rate * rho (0: no cap)",
         params::Range::nonNegative());
  v.real("approach_range_m", approach_range_m, "m",
         "scan clusters within this clearance get the approach cap",
         params::Range::nonNegative());
  v.real("sector_deg", sector_deg, "deg",
         "clustering: the nearest scan point per sector of this width",
         params::Range::closed(1.0, 180.0));
  v.choice("point", point, {"control", "centre"},
           "point the scan's field acts on: control (d ahead, clearance of "
           "the disc of radius R + |d - centre_x| about it) or centre "
           "(footprint centre, radius R)");
  v.flag("use_scan", use_scan, "repulsion from the follower's scan points");
  v.flag("use_neighbours", use_neighbours,
         "repulsion from the known neighbours");
  v.flag("scan_skips_neighbours", scan_skips_neighbours,
         "scan points within a known neighbour's radius + neighbour_skip_m "
         "of its broadcast centre are left to that neighbour's term");
  v.real("neighbour_skip_m", neighbour_skip_m, "m",
         "how far beyond a neighbour's footprint radius scan points count "
         "as that neighbour (its broadcast position is noisy and late)",
         params::Range::nonNegative());
  stuck.visit(v);
  escape.visit(v);
}

double apfFarWeight(double rho_m, double danger_m, double safe_m) {
  if (!(rho_m > danger_m)) return 0.0;
  if (rho_m >= safe_m) return 1.0;
  const double x = (rho_m - danger_m) / (safe_m - danger_m);
  return x * x * x * (x * (6.0 * x - 15.0) + 10.0);
}

double apfFarWeight(double rho_m, const ApfParams& p) {
  return apfFarWeight(rho_m, p.danger_m, p.safe_m);
}

double apfRepulsion(double rho_m, double rho0_m, const ApfParams& p) {
  if (!(rho_m < rho0_m)) return 0.0;
  const double r = std::max(rho_m, p.min_rho_m);
  return p.eta * (1.0 / r - 1.0 / rho0_m) / (r * r);
}

double apfRepulsion(double rho_m, const ApfParams& p) {
  return apfRepulsion(rho_m, p.influence_m, p);
}

ApfFilter::ApfFilter(const ApfParams& p) : p_(p), stuck_(p.stuck) {
  const auto order = [](double safe, double danger, const char* what) {
    if (!(safe > danger))
      throw std::invalid_argument(
          std::string("[apf] ") + what + "safe_m = " + std::to_string(safe) +
          " must exceed " + what + "danger_m = " + std::to_string(danger));
  };
  order(p_.safe_m, p_.danger_m, "");
  order(p_.scan_safe_m, p_.scan_danger_m, "scan_");
  if (p_.point != "control" && p_.point != "centre")
    throw std::invalid_argument("[apf] point must be control or centre");
  centre_ = p_.point == "centre";
  clusters_.reserve(64);
}

Twist2 ApfFilter::filter(const ControlInput& in, const Twist2& cmd) {
  ++stats_.calls;
  const double d = std::max(in.slot.offset_m, 1e-3);
  const Point2 u0{cmd.v, d * cmd.w};
  const Perception& per = in.perception;
  const double cx = per.centre_x_m, R = per.own_radius_m;

  // Each obstacle: its field term, and its place in the fuzzy switch by
  // x = (rho - danger)/(safe - danger) of its own source (scan or robot):
  // the smallest x decides mu_far (the AND of "far" over all obstacles)
  // and is "the nearest obstacle" of the NEAR rule and the escape.
  Point2 rep{0.0, 0.0}, n_min{0.0, 0.0};
  double rho_min = std::numeric_limits<double>::infinity();
  double x_min = std::numeric_limits<double>::infinity();
  double danger_min = p_.danger_m, safe_min = p_.safe_m;
  const auto push = [&](double nx, double ny, double dist, double rho,
                        double danger, double safe, double rho0) {
    if (dist <= 0.0) return;
    nx /= dist;
    ny /= dist;
    const double m = apfRepulsion(rho, rho0, p_);
    rep.x += m * nx;
    rep.y += m * ny;
    const double x = (rho - danger) / (safe - danger);
    if (x < x_min) {
      x_min = x;
      rho_min = rho;
      danger_min = danger;
      safe_min = safe;
      n_min = {nx, ny};
    }
  };
  // The known neighbours' footprint centres in B, once.
  nb_B_.clear();
  cap_.clear();
  if (p_.use_neighbours && per.neighbours) {
    const double ct = in.cos_th, st = in.sin_th;
    for (const Neighbour& nb : *per.neighbours) {
      const double wx = nb.p_W.x - in.pose.x, wy = nb.p_W.y - in.pose.y;
      nb_B_.push_back({ct * wx + st * wy, -st * wx + ct * wy});
    }
  }
  if (p_.use_scan && per.obstacles_B) {
    // The scan's field acts on the point s (control point or footprint
    // centre) with the clearance of the disc of radius R + |s - cx| about
    // it, which holds the footprint.
    const double s = centre_ ? cx : d;
    const double Rs = R + std::abs(s - cx);
    const int sectors =
        std::max(1, static_cast<int>(std::lround(360.0 / p_.sector_deg)));
    const double cap_range = p_.approach_rate > 0.0 ? p_.approach_range_m : 0;
    const double reach =
        Rs + std::max({p_.scan_influence_m, p_.scan_safe_m, cap_range});
    // Scan points on a known neighbour are left to its own term.
    std::size_t n_skip = 0;
    if (p_.scan_skips_neighbours && !nb_B_.empty()) {
      neighbourSkipRadii2(*per.neighbours, p_.neighbour_skip_m, nb_r2_);
      n_skip = nb_B_.size();
    }
    clusterNearest(*per.obstacles_B, s, reach, sectors, nb_B_.data(),
                   nb_r2_.data(), n_skip, clusters_, scratch_);
    for (const ObstacleCluster& c : clusters_) {
      const double rho = c.dist_m - Rs;
      push(s - c.q_B.x, -c.q_B.y, c.dist_m, rho, p_.scan_danger_m,
           p_.scan_safe_m, p_.scan_influence_m);
      // The cap n . u >= -approach_rate * max(rho, 0), n from the cluster
      // to the point (unit).
      if (rho < cap_range && c.dist_m > 0.0)
        cap_.push_back({(s - c.q_B.x) / c.dist_m, -c.q_B.y / c.dist_m,
                        -p_.approach_rate * std::max(rho, 0.0)});
    }
  }
  for (std::size_t j = 0; j < nb_B_.size(); ++j) {
    // Neighbours: footprint to footprint (the neighbour moves and avoids).
    const double nx = cx - nb_B_[j].x, ny = -nb_B_[j].y;
    const double dist = std::sqrt(nx * nx + ny * ny);
    push(nx, ny, dist, dist - R - (*per.neighbours)[j].radius_m, p_.danger_m,
         p_.safe_m, p_.influence_m);
  }
  const double rn = std::hypot(rep.x, rep.y);
  if (rn > p_.max_repulsion_mps) {
    rep.x *= p_.max_repulsion_mps / rn;
    rep.y *= p_.max_repulsion_mps / rn;
  }

  const double mu_far = apfFarWeight(rho_min, danger_min, safe_min),
               mu_near = 1.0 - mu_far;
  rho_min_ = rho_min;
  mu_far_ = mu_far;
  stats_.min_h = rho_min;

  // NEAR rule: the nominal without its approach to the nearest obstacle,
  // plus the field. Weighted-average defuzzification with FAR (u_nom).
  const auto blend = [&](const Point2& un) {
    const double approach = std::max(0.0, -(un.x * n_min.x + un.y * n_min.y));
    const Point2 avoid{un.x + approach * n_min.x + rep.x,
                       un.y + approach * n_min.y + rep.y};
    return Point2{mu_far * un.x + mu_near * avoid.x,
                  mu_far * un.y + mu_near * avoid.y};
  };
  // The approach cap: the least change of u that meets every cap (the
  // exact 2-D QP); the caps always admit u = 0 (their bounds are <= 0), so
  // the set is empty only by rounding: then each cap in turn (projection).
  bool capped = false;
  const auto cap = [&](Point2 un) {
    bool violated = false;
    for (const HalfPlane& h : cap_)
      violated = violated || h.ax * un.x + h.ay * un.y < h.b;
    if (!violated) return un;
    capped = true;
    Point2 q;
    if (solveQp2(cap_, un, q)) return q;
    for (const HalfPlane& h : cap_) {
      const double gap = h.b - (h.ax * un.x + h.ay * un.y);
      if (gap > 0.0) un = {un.x + gap * h.ax, un.y + gap * h.ay};
    }
    return un;
  };
  Point2 u = cap(blend(u0));
  const bool near = mu_near > 0.0 || capped;

  if (escaping_) {
    const double n2 = u0.x * u0.x + u0.y * u0.y;
    if (!near || n2 < 1e-12 ||
        u.x * u0.x + u.y * u0.y >= p_.escape.release * n2) {
      escaping_ = false;
    } else {
      // Escape: the formation command loses its approach to the nearest
      // obstacle in both rules (u = P(u_nom) + mu_near u_rep), and the
      // tangent of the right-hand rule is added at escape_speed_mps.
      const Point2 t = rightHandTangent(n_min);
      const double approach = std::max(0.0, -(u0.x * n_min.x + u0.y * n_min.y));
      u = cap({u0.x + approach * n_min.x + mu_near * rep.x +
                   p_.escape.speed_mps * t.x,
               u0.y + approach * n_min.y + mu_near * rep.y +
                   p_.escape.speed_mps * t.y});
    }
  }
  if (near) ++stats_.constrained;

  stuck_.update(in.dt_s, u0.x, u.x);
  if (p_.escape.enabled && stuck_.stuck() && !escaping_ && near) {
    escaping_ = true;
    ++stats_.escapes;
  }
  stats_.stuck_episodes = stuck_.episodes();
  stats_.stuck_time_s = stuck_.stuckTime();
  return {u.x, u.y / d};
}

}  // namespace formsim::formation
