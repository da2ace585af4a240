#include "localization_stage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/nav/reactive_leader.h"

namespace formsim::sim::detail {

struct Localizers::Robot {
  std::optional<localization::ParticleFilter> pf;
  int carrier = -1;
  double sum_sq = 0.0, sum_sq_th = 0.0, max = 0.0, max_th = 0.0, last = 0.0;
  std::size_t n = 0;
  bool lost = false;
  std::size_t lost_count = 0;
  double lost_time = 0.0;
  double particles_sum = 0.0;
  std::size_t particles_max = 0;
};

Localizers::Localizers(const Scenario& sc, const world::OccupancyWorld* world,
                       std::uint64_t seed, double control_dt_s)
    : sc_(sc), dt_(control_dt_s) {
  const std::size_t n = robotCount(sc);
  tracked_.assign(n, 0);
  robots_.resize(n);
  std::shared_ptr<mrpt::maps::COccupancyGridMap2D> map;
  for (std::size_t r = 0; r < n; ++r) {
    method_.push_back(localizationOf(sc, r, world));
    const Pose2& start = robotStart(sc, r);
    belief_.push_back(start);
    if (method_[r] != localization::Method::pf) continue;
    // loadScenario() rejects these; a Scenario built in code may not be.
    const std::string name = robotName(sc, r);
    if (!world || !namesRobot(sc.laser.carriers, config::lower(name)))
      throw InputError(
          sc.source, "localization", "method", "pf",
          "not pf for robot '" + name +
              (world ? "': it carries no laser" : "': the world has no map"));
    if (!map)
      map = localization::likelihoodMap(*world, sc.localization, sc.laser);
    const auto& p = sc.localization;
    const Pose2 guess{start.x + p.initial_error_x_m,
                      start.y + p.initial_error_y_m,
                      wrapToPi(start.theta + p.initial_error_theta_rad)};
    robots_[r].pf.emplace(
        p, map, sc.laser, guess, start,
        Rng::stream(seed, "localization/" + config::lower(name)));
    belief_[r] = guess;
  }
}

Localizers::~Localizers() = default;

bool Localizers::filtering() const {
  for (std::size_t r = 0; r < robots_.size(); ++r)
    if (tracked(r) && robots_[r].pf) return true;
  return false;
}

void Localizers::update(double t_s, const std::vector<Pose2>& odometry,
                        const Lasers& lasers, bool scanned,
                        const physics::GroundTruth& truth) {
  for (std::size_t r = 0; r < robots_.size(); ++r) {
    if (!tracked(r)) continue;
    Robot& rb = robots_[r];
    switch (method_[r]) {
      case localization::Method::ground_truth:
        belief_[r] = truth.pose[r];
        break;
      case localization::Method::odometry:
        belief_[r] = odometry[r];
        break;
      case localization::Method::pf:
        if (rb.carrier < 0) rb.carrier = lasers.carrierOf(r);
        if (scanned &&
            rb.pf->update(
                maskRobots(r, lasers.last(static_cast<std::size_t>(rb.carrier)),
                           rb.pf->poseNow(odometry[r])),
                odometry[r])) {
          rb.particles_sum += static_cast<double>(rb.pf->particles());
          rb.particles_max = std::max(rb.particles_max, rb.pf->particles());
        }
        belief_[r] = rb.pf->poseNow(odometry[r]);
        break;
    }
    judge(r, t_s, truth.pose[r]);
  }
}

const sensors::LaserScan& Localizers::maskRobots(std::size_t r,
                                                 const sensors::LaserScan& scan,
                                                 const Pose2& believed) {
  if (!sc_.localization.mask_robots || robots_.size() < 2) return scan;
  const auto& L = sc_.laser;
  const auto& B = sc_.burger;
  const double radius = B.footprintRadius() + sc_.localization.mask_margin_m;
  const Pose2 S = compose(believed, {L.mount_x_m, L.mount_y_m, 0.0});
  // The others' footprint centres within the laser's reach.
  std::vector<Point2>& near = near_;
  near.clear();
  for (std::size_t j = 0; j < belief_.size(); ++j) {
    if (j == r || !tracked(j)) continue;
    const Pose2 c = compose(belief_[j], {B.chassis_x_m, 0.0, 0.0});
    if (std::hypot(c.x - S.x, c.y - S.y) < L.range_max_m + radius)
      near.push_back({c.x, c.y});
  }
  if (near.empty()) return scan;
  masked_ = scan;
  for (std::size_t k = 0; k < scan.ranges.size(); ++k) {
    if (!scan.valid[k]) continue;
    const double a = S.theta + sensors::beamAngle(L, k);
    const double x = S.x + scan.ranges[k] * std::cos(a);
    const double y = S.y + scan.ranges[k] * std::sin(a);
    for (const Point2& c : near)
      if (std::hypot(x - c.x, y - c.y) < radius) {
        masked_.valid[k] = 0;
        break;
      }
  }
  return masked_;
}

/// The error statistics, and lost / recovered with hysteresis: lost beyond
/// lost_error_m or lost_spread_m, recovered once below half of both.
void Localizers::judge(std::size_t r, double t_s, const Pose2& truth) {
  Robot& rb = robots_[r];
  const Pose2& b = belief_[r];
  const double e = std::hypot(b.x - truth.x, b.y - truth.y);
  const double eh = std::abs(wrapToPi(b.theta - truth.theta));
  rb.sum_sq += e * e;
  rb.sum_sq_th += eh * eh;
  rb.max = std::max(rb.max, e);
  rb.max_th = std::max(rb.max_th, eh);
  rb.last = e;
  ++rb.n;
  const auto& p = sc_.localization;
  const double spread = rb.pf ? rb.pf->spreadXY() : 0.0;
  const bool lost =
      rb.lost ? !(e < 0.5 * p.lost_error_m && spread < 0.5 * p.lost_spread_m)
              : (e > p.lost_error_m || spread > p.lost_spread_m);
  if (rb.lost) rb.lost_time += dt_;
  if (lost == rb.lost) return;
  rb.lost = lost;
  rb.lost_count += lost;
  LocalizationEvent ev{t_s, robotName(sc_, r), lost, e, spread};
  events_.push_back(ev);
  if (std::FILE* f = nav::eventStream()) {
    std::fprintf(
        f, "[%8.2f s] %s: localization %s (error %.2f m, spread %.2f m)\n", t_s,
        ev.robot.c_str(), lost ? "lost" : "recovered", e, spread);
    std::fflush(f);
  }
}

std::vector<LocalizationResult> Localizers::results() const {
  std::vector<LocalizationResult> out;
  for (std::size_t r = 0; r < robots_.size(); ++r) {
    if (!tracked(r)) continue;
    const Robot& rb = robots_[r];
    LocalizationResult lr;
    lr.robot = robotName(sc_, r);
    lr.method = localization::toString(method_[r]);
    const double n = static_cast<double>(std::max<std::size_t>(1, rb.n));
    lr.rms_m = std::sqrt(rb.sum_sq / n);
    lr.max_m = rb.max;
    lr.final_m = rb.last;
    lr.rms_heading_rad = std::sqrt(rb.sum_sq_th / n);
    lr.max_heading_rad = rb.max_th;
    lr.lost = rb.lost_count;
    lr.lost_time_s = rb.lost_time;
    lr.lost_at_end = rb.lost;
    if (rb.pf) {
      lr.updates = rb.pf->updates();
      lr.mean_particles =
          lr.updates ? rb.particles_sum / static_cast<double>(lr.updates) : 0.0;
      lr.max_particles = rb.particles_max;
      lr.final_spread_m = rb.pf->spreadXY();
    }
    out.push_back(lr);
  }
  return out;
}

}  // namespace formsim::sim::detail
