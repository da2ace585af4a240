#include "sensing.h"

namespace formsim::sim::detail {

Lasers::Lasers(const sensors::LaserParams& p,
               const world::OccupancyWorld* world,
               std::vector<std::size_t> carriers, std::vector<Rng> rng,
               double footprint_length_m, double footprint_width_m,
               double chassis_x_m, double tolerance_s)
    : p_(p),
      carriers_(std::move(carriers)),
      rng_(std::move(rng)),
      last_(carriers_.size()),
      half_length_(0.5 * footprint_length_m),
      half_width_(0.5 * footprint_width_m),
      chassis_x_(chassis_x_m),
      due_(1.0 / p.rate_hz, tolerance_s) {
  if (!carriers_.empty())
    sim_ = std::make_unique<sensors::LaserSimulator>(p, world);
}

bool Lasers::scanIfDue(double t_s, const std::vector<Pose2>& poses, bool keep,
                       std::vector<sensors::LaserScan>& out) {
  if (carriers_.empty() || !due_.due(t_s)) return false;
  const std::size_t n = poses.size();
  for (std::size_t c = 0; c < carriers_.size(); ++c) {
    const std::size_t r = carriers_[c];
    footprints_.clear();
    for (std::size_t j = 0; j < n && p_.see_robots; ++j) {
      if (j == r) continue;
      footprints_.push_back({compose(poses[j], {chassis_x_, 0.0, 0.0}),
                             half_length_, half_width_});
    }
    sensors::LaserScan& s = last_[c];
    s.robot = r;
    s.t_s = t_s;
    sim_->scan(poses[r], footprints_, rng_[c], s);
    if (keep) out.push_back(s);
  }
  return true;
}

}  // namespace formsim::sim::detail
