#include "formsim/sensors/laser.h"

#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>

#include <cmath>
#include <limits>

#include "formsim/world/world.h"

namespace formsim::sensors {

void LaserParams::visit(params::Visitor& v) {
  v.textList("carriers", carriers,
             "robots carrying a laser ('leader', follower names, or 'all')");
  v.real("rate_hz", rate_hz, "Hz", "scan rate (LDS-01: 5)",
         params::Range::positive());
  v.integer("beams", beams, "-", "beams per scan (LDS-01: 360)",
            params::Range::closed(2, 100000));
  v.real("fov_rad", fov_rad, "rad",
         "angle from the first beam to the last (360 beams 1 deg apart: "
         "2 pi 359/360)",
         params::Range::open(0.0, 6.283185307179587));
  v.real("range_min_m", range_min_m, "m", "closer hits are invalid",
         params::Range::nonNegative());
  v.real("range_max_m", range_max_m, "m",
         "farther is no return (at most 100 m: MRPT's ray casting asserts on "
         "far larger ranges)",
         params::Range{0.0, 100.0, true, false});
  v.real("range_noise_m", range_noise_m, "m", "std dev of the range noise",
         params::Range::closed(0.0, 100.0));
  v.real("mount_x_m", mount_x_m, "m", "sensor ahead of the wheel axle");
  v.real("mount_y_m", mount_y_m, "m", "sensor left of the robot's centre line");
  v.real("mount_z_m", mount_z_m, "m", "sensor height above ground",
         params::Range::nonNegative());
}

LaserSimulator::LaserSimulator(const LaserParams& p,
                               const world::OccupancyWorld* world)
    : p_(p), world_(world) {}

Pose2 LaserSimulator::sensorPose(const Pose2& X_WB) const {
  return compose(X_WB, {p_.mount_x_m, p_.mount_y_m, 0.0});
}

double beamAngle(const LaserParams& p, std::size_t i) {
  const auto n = static_cast<double>(p.beams);
  return -0.5 * p.fov_rad + p.fov_rad * static_cast<double>(i) / (n - 1.0);
}

double LaserSimulator::beamAngle(std::size_t i) const {
  return sensors::beamAngle(p_, i);
}

double rayHitsFootprint(double ox, double oy, double dx, double dy,
                        const Footprint& f) {
  return rayHitsFootprint(ox, oy, dx, dy, f, std::cos(f.centre_W.theta),
                          std::sin(f.centre_W.theta));
}

double rayHitsFootprint(double ox, double oy, double dx, double dy,
                        const Footprint& f, double c, double s) {
  // Into the rectangle's frame, then a slab test.
  const double rx = ox - f.centre_W.x, ry = oy - f.centre_W.y;
  const double px = c * rx + s * ry, py = -s * rx + c * ry;
  const double qx = c * dx + s * dy, qy = -s * dx + c * dy;
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  const auto slab = [&](double p, double q, double h) {
    if (std::abs(q) < 1e-15) return std::abs(p) <= h;
    double a = (-h - p) / q, b = (h - p) / q;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    return t0 <= t1;
  };
  if (!slab(px, qx, f.half_length_m) || !slab(py, qy, f.half_width_m))
    return std::numeric_limits<double>::infinity();
  if (t0 <= 0.0) return std::numeric_limits<double>::infinity();  // inside
  return t0;
}

void LaserSimulator::scan(const Pose2& X_WB,
                          const std::vector<Footprint>& others, Rng& rng,
                          LaserScan& out) const {
  const auto n = static_cast<std::size_t>(p_.beams);
  const Pose2 S = sensorPose(X_WB);
  out.sensor_W = S;
  out.ranges.assign(n, static_cast<float>(p_.range_max_m));
  out.valid.assign(n, 0);
  std::vector<double> r(n, std::numeric_limits<double>::infinity());
  if (world_) {
    // MRPT casts from the robot pose plus the scan's sensor pose; we give
    // it the sensor pose directly. Its beam layout matches ours: N rays
    // over the aperture, the first at -aperture/2, counter-clockwise.
    mrpt::obs::CObservation2DRangeScan o;
    o.aperture = static_cast<float>(p_.fov_rad);
    // MRPT marches RAYTRACE_STEP_SIZE_IN_CELL_UNITS (0.8) cells a step but
    // stops after max range / cell size steps: given range_max it would
    // stop at 0.8 of it (walls 2.8-3.5 m away unseen). Ask for the range
    // that makes its march cover range_max; farther hits are dropped below.
    o.maxRange = static_cast<float>(
        p_.range_max_m /
        mrpt::maps::COccupancyGridMap2D::RAYTRACE_STEP_SIZE_IN_CELL_UNITS);
    o.rightToLeft = true;
    o.sensorPose = mrpt::poses::CPose3D();
    world_->grid().laserScanSimulator(
        o, mrpt::poses::CPose2D(S.x, S.y, S.theta), 0.5f, n, 0.0f, 1, 0.0f);
    for (std::size_t i = 0; i < n && i < o.getScanSize(); ++i)
      if (o.getScanRangeValidity(i)) r[i] = o.getScanRange(i);
  }
  // Other robots: each footprint's frame computed once per scan, a bounding
  // circle test before the slab test.
  struct Box {
    Footprint f;
    double c, s, reach2;
  };
  std::vector<Box> boxes;
  boxes.reserve(others.size());
  for (const Footprint& f : others) {
    const double dx = f.centre_W.x - S.x, dy = f.centre_W.y - S.y;
    const double rad = std::hypot(f.half_length_m, f.half_width_m);
    const double reach = p_.range_max_m + rad;
    if (dx * dx + dy * dy > reach * reach) continue;  // out of range
    boxes.push_back(
        {f, std::cos(f.centre_W.theta), std::sin(f.centre_W.theta), rad * rad});
  }
  const double step = p_.fov_rad / (static_cast<double>(n) - 1.0);
  const double cs = std::cos(step), ss = std::sin(step);
  double dx = std::cos(S.theta - 0.5 * p_.fov_rad);
  double dy = std::sin(S.theta - 0.5 * p_.fov_rad);
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) {  // rotate the beam direction by one step
      const double ndx = cs * dx - ss * dy;
      dy = ss * dx + cs * dy;
      dx = ndx;
    }
    for (const Box& b : boxes) {
      // Closest approach of the beam to the box centre vs its circle.
      const double ox = b.f.centre_W.x - S.x, oy = b.f.centre_W.y - S.y;
      const double along = ox * dx + oy * dy;
      const double across = ox * dy - oy * dx;
      if (along < 0.0 || across * across > b.reach2) continue;
      r[i] = std::min(r[i], rayHitsFootprint(S.x, S.y, dx, dy, b.f, b.c, b.s));
    }
    if (r[i] > p_.range_max_m || r[i] < p_.range_min_m) continue;
    const double noisy =
        std::clamp(rng.normal(r[i], p_.range_noise_m), 0.0, p_.range_max_m);
    out.ranges[i] = static_cast<float>(noisy);
    out.valid[i] = 1;
  }
}

void scanPointsB(const LaserScan& scan, const LaserParams& p,
                 std::vector<Point2>& out) {
  out.clear();
  const std::size_t n = scan.ranges.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (!scan.valid[k]) continue;
    const double a = beamAngle(p, k);
    const double r = scan.ranges[k];
    out.push_back(
        {p.mount_x_m + r * std::cos(a), p.mount_y_m + r * std::sin(a)});
  }
}

}  // namespace formsim::sensors
