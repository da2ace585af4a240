#include "formsim/sensors/laser.h"

#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "formsim/sensors/mrpt_scan.h"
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
  v.flag("see_robots", see_robots,
         "the scans see the other robots' footprints (false: only the "
         "walls; the avoidance filters then know the others only by their "
         "broadcasts)");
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

namespace {
/// What a scan needs besides its output, kept between scans (one per
/// thread: a LaserSimulator may be shared): MRPT's scan object (its
/// vectors) and the ranges of the beams.
struct Scratch {
  mrpt::obs::CObservation2DRangeScan o;
  std::vector<double> r, dx, dy;
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

/// Whether no occupied cell lies within `reach_m` of (x, y): then MRPT's
/// march, whose samples all lie within the range of the sensor, hits
/// nothing on any beam. The world's clearance is never below the true
/// distance and at most sqrt(2) cells above it.
bool nothingWithin(const world::OccupancyWorld& w, double x, double y,
                   double reach_m) {
  return w.clearance(x, y) - 1.5 * w.resolution() > reach_m;
}
}  // namespace

void LaserSimulator::scan(const Pose2& X_WB,
                          const std::vector<Footprint>& others, Rng& rng,
                          LaserScan& out) const {
  const auto n = static_cast<std::size_t>(p_.beams);
  const Pose2 S = sensorPose(X_WB);
  out.sensor_W = S;
  out.ranges.assign(n, static_cast<float>(p_.range_max_m));
  out.valid.assign(n, 0);
  out.robot_hit.assign(n, 0);
  Scratch& sc = scratch();
  std::vector<double>& r = sc.r;
  r.assign(n, std::numeric_limits<double>::infinity());
  // Other robots: each footprint's frame computed once per scan, a bounding
  // circle test before the slab test, and only on the beams whose bearing
  // lies within the circle's angular extent (plus one beam each side).
  const double step = p_.fov_rad / (static_cast<double>(n) - 1.0);
  const double two_pi = 2.0 * M_PI;
  const auto turn = static_cast<long>(std::lround(two_pi / step));
  bool directions = false;
  for (const Footprint& f : others) {
    const double ox = f.centre_W.x - S.x, oy = f.centre_W.y - S.y;
    const double rad = std::hypot(f.half_length_m, f.half_width_m);
    const double reach = p_.range_max_m + rad;
    const double d2 = ox * ox + oy * oy;
    if (d2 > reach * reach) continue;  // out of range
    if (!directions) {
      // The beams' directions, each the previous rotated by one step.
      sc.dx.resize(n);
      sc.dy.resize(n);
      const double cs = std::cos(step), ss = std::sin(step);
      double dx = std::cos(S.theta - 0.5 * p_.fov_rad);
      double dy = std::sin(S.theta - 0.5 * p_.fov_rad);
      for (std::size_t i = 0; i < n; ++i) {
        if (i > 0) {
          const double ndx = cs * dx - ss * dy;
          dy = ss * dx + cs * dy;
          dx = ndx;
        }
        sc.dx[i] = dx;
        sc.dy[i] = dy;
      }
      directions = true;
    }
    const double c = std::cos(f.centre_W.theta), s = std::sin(f.centre_W.theta);
    const double reach2 = rad * rad;
    const auto test = [&](long i) {
      const double dx = sc.dx[i], dy = sc.dy[i];
      // Closest approach of the beam to the box centre vs its circle.
      const double along = ox * dx + oy * dy;
      const double across = ox * dy - oy * dx;
      if (along < 0.0 || across * across > reach2) return;
      r[i] = std::min(r[i], rayHitsFootprint(S.x, S.y, dx, dy, f, c, s));
    };
    const auto last = static_cast<long>(n) - 1;
    const double d = std::sqrt(d2);
    if (!(d > rad)) {  // the sensor within the circle: every beam
      for (long i = 0; i <= last; ++i) test(i);
      continue;
    }
    // Bearing of the centre from the first beam, in [0, 2 pi); the beams
    // lo..hi, taken modulo a full turn of beams, each once.
    double a = std::atan2(oy, ox) - S.theta + 0.5 * p_.fov_rad;
    a -= two_pi * std::floor(a / two_pi);
    const double half = std::asin(rad / d);
    const long lo = static_cast<long>(std::floor((a - half) / step)) - 1;
    const long hi = static_cast<long>(std::ceil((a + half) / step)) + 1;
    std::vector<char>& seen = out.valid;  // still all 0: scratch here
    for (long k = lo; k <= hi; ++k)
      for (long i : {k, k + turn, k - turn})
        if (i >= 0 && i <= last && !seen[static_cast<std::size_t>(i)]) {
          seen[static_cast<std::size_t>(i)] = 1;
          test(i);
        }
    std::fill(seen.begin(), seen.end(), 0);
  }
  // With no wall in reach (a free arena: the default scenario's walls are
  // 100 m away) every beam would come back without a hit: MRPT is not
  // asked. The margin covers its march's last step and float rounding.
  const bool walls =
      world_ && !nothingWithin(*world_, S.x, S.y,
                               p_.range_max_m + 2.0 * world_->resolution());
  mrpt::obs::CObservation2DRangeScan& o = sc.o;
  if (walls) {
    // MRPT casts from the robot pose plus the scan's sensor pose; we give
    // it the sensor pose directly. Its beam layout matches ours: N rays
    // over the aperture, the first at -aperture/2, counter-clockwise.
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
  }
  const std::size_t m = walls ? std::min(n, o.getScanSize()) : 0;
  const float* mrpt_range = m > 0 ? &o.getScanRange(0) : nullptr;
  for (std::size_t i = 0; i < n; ++i) {
    // The nearer of the wall (MRPT's hit) and the robots.
    const double robot = r[i];
    if (i < m && o.getScanRangeValidity(i))
      r[i] = std::min(r[i], static_cast<double>(mrpt_range[i]));
    if (r[i] > p_.range_max_m || r[i] < p_.range_min_m) continue;
    out.robot_hit[i] = robot == r[i];
    const double noisy =
        std::clamp(rng.normal(r[i], p_.range_noise_m), 0.0, p_.range_max_m);
    out.ranges[i] = static_cast<float>(noisy);
    out.valid[i] = 1;
  }
}

LaserScan wallsOnly(const LaserScan& scan) {
  LaserScan w = scan;
  for (std::size_t i = 0; i < w.ranges.size(); ++i)
    if (i < w.robot_hit.size() && w.robot_hit[i]) {
      w.valid[i] = 0;
      w.robot_hit[i] = 0;
    }
  return w;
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

void fillMrptScan(const LaserScan& s, const LaserParams& p,
                  mrpt::obs::CObservation2DRangeScan& o) {
  o.aperture = static_cast<float>(p.fov_rad);
  o.maxRange = static_cast<float>(p.range_max_m);
  o.rightToLeft = true;
  o.stdError = static_cast<float>(p.range_noise_m);
  o.sensorPose = mrpt::poses::CPose3D(p.mount_x_m, p.mount_y_m, p.mount_z_m);
  o.resizeScan(s.ranges.size());
  for (std::size_t k = 0; k < s.ranges.size(); ++k) {
    o.setScanRange(k, s.ranges[k]);
    o.setScanRangeValidity(k, s.valid[k] != 0);
  }
}

}  // namespace formsim::sensors
