#include "metrics.h"

#include <cmath>

#include "formsim/core/sort.h"
#include "formsim/formation/separation_separation.h"
#include "formsim/formation/slot.h"
#include "formsim/world/world.h"

namespace formsim::sim::detail {

void ErrorStats::fill(FollowerResult& r) const {
  r.settle_threshold_m = threshold;
  r.settle_time_s = settled_since;
  const double nn = static_cast<double>(n);
  r.rms_error_m = n ? std::sqrt(sum_sq / nn) : 0.0;
  r.rms_heading_error_rad = n ? std::sqrt(sum_sq_theta / nn) : 0.0;
  const std::size_t n_steady = n - n_at_last_above;
  const double ns = static_cast<double>(n_steady);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.steady_rms_error_m =
      n_steady ? std::sqrt((sum_sq - sum_sq_at_last_above) / ns) : nan;
  r.steady_rms_heading_error_rad =
      n_steady ? std::sqrt((sum_sq_theta - sum_sq_theta_at_last_above) / ns)
               : nan;
  r.max_error_m = max;
  r.final_error_m = last;
}

TrueError trueError(const FollowerTarget& f, const physics::GroundTruth& gt) {
  const std::size_t lr = f.leader, fr = f.robot;
  const Pose2& X_WF = gt.pose[fr];
  const double cf = gt.cos_th[fr], sf = gt.sin_th[fr];
  TrueError e;
  if (!f.two_leaders) {
    const formation::TrackingError t =
        formation::trackingError(gt.pose[lr], gt.cos_th[lr], gt.sin_th[lr],
                                 gt.twist[lr], X_WF, cf, sf, f.p_L, f.offset_m);
    e.x_e = t.x_e;
    e.y_e = t.y_e;
    e.theta_e = t.alpha;
  } else {
    const Point2 o{X_WF.x + f.offset_m * cf, X_WF.y + f.offset_m * sf};
    const Pose2& q1 = gt.pose[lr];
    const Pose2& q2 = gt.pose[f.leader2];
    const Point2 c = formation::separationSeparationPoint(
        {q1.x, q1.y}, f.separation_m, {q2.x, q2.y}, f.separation2_m, o);
    const double dx = c.x - o.x, dy = c.y - o.y;
    e.x_e = cf * dx + sf * dy;
    e.y_e = -sf * dx + cf * dy;
    e.theta_e = wrapToPi(q1.theta - X_WF.theta);
  }
  e.norm = std::sqrt(e.x_e * e.x_e + e.y_e * e.y_e);
  return e;
}

void Clearance::update(const std::vector<Pose2>& poses,
                       const std::vector<std::size_t>& robots,
                       std::vector<double>& min_clearance) {
  const std::size_t n = poses.size();
  centres_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Pose2& p = poses[i];
    centres_[i] = {p.x + chassis_x_ * std::cos(p.theta),
                   p.y + chassis_x_ * std::sin(p.theta)};
  }
  if (by_x_.size() != n) {
    by_x_.resize(n);
    for (std::size_t i = 0; i < n; ++i) by_x_[i] = i;
  }
  insertionSortBy(by_x_, [this](std::size_t i) { return centres_[i].x; });
  // Nearest other robot within reach, for every robot.
  nearest_.assign(n, std::numeric_limits<double>::infinity());
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t i = by_x_[a];
    const Point2& ci = centres_[i];
    for (std::size_t b = a + 1; b < n; ++b) {
      const std::size_t j = by_x_[b];
      const Point2& cj = centres_[j];
      if (cj.x - ci.x > kReach_m) break;
      const double dy = cj.y - ci.y;
      if (std::abs(dy) > kReach_m) continue;
      const double d2 = (cj.x - ci.x) * (cj.x - ci.x) + dy * dy;
      nearest_[i] = std::min(nearest_[i], d2);
      nearest_[j] = std::min(nearest_[j], d2);
    }
  }
  for (std::size_t f = 0; f < robots.size(); ++f) {
    const Point2& c = centres_[robots[f]];
    double clear = std::sqrt(nearest_[robots[f]]) - 2.0 * r_;
    if (world_) clear = std::min(clear, world_->clearance(c.x, c.y) - r_);
    min_clearance[f] = std::min(min_clearance[f], clear);
  }
}

}  // namespace formsim::sim::detail
