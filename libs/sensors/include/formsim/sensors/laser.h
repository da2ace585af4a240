// formsim sensors: the LDS-01 2-D laser, simulated on the occupancy grid.
//
// Walls come from MRPT's occupancy-grid ray casting
// (COccupancyGridMap2D::laserScanSimulator) on the world's grid; other
// robots are added analytically: every beam is intersected with every other
// robot's footprint rectangle and the nearer hit wins, so robots see each
// other. Range noise is Gaussian, drawn from the carrier's own seeded
// stream (MRPT's simulator is called noise-free).
//
// Beams: `beams` rays spread evenly over `fov_rad`, the first at -fov/2
// (to the robot's right) counter-clockwise; with the LDS-01 defaults, 360
// beams one degree apart. A beam is invalid (range reported as max) when it
// hits nothing within range_max_m, or hits closer than range_min_m (the
// LDS-01 returns 0 there).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"
#include "formsim/core/rng.h"

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::sensors {

struct LaserParams {
  /// Robots that carry a laser: names, "leader" by default; "all" for all.
  std::vector<std::string> carriers{"leader"};
  double rate_hz = 5.0;
  std::int64_t beams = 360;
  double fov_rad = 6.283185307179586 * 359.0 / 360.0;  ///< first to last
  double range_min_m = 0.12;
  double range_max_m = 3.5;
  double range_noise_m = 0.01;  ///< std dev of the Gaussian range noise
  double mount_x_m = -0.032;    ///< sensor ahead of frame B (URDF)
  double mount_y_m = 0.0;
  double mount_z_m = 0.172;  ///< sensor height above ground
  /// Whether the scans see the other robots (false: walls only).
  bool see_robots = true;
  void visit(params::Visitor& v);
};

/// Bearing of beam i of `p.beams` in the sensor frame [rad] (the layout in
/// the header comment; MRPT's CObservation2DRangeScan uses the same).
double beamAngle(const LaserParams& p, std::size_t i);

/// An oriented rectangle other beams can hit (a robot's footprint).
struct Footprint {
  Pose2 centre_W;        ///< centre and heading of the rectangle
  double half_length_m;  ///< half extent along its heading
  double half_width_m;   ///< half extent across it
};

/// One simulated scan.
struct LaserScan {
  std::size_t robot = 0;  ///< backend index of the carrier
  double t_s = 0.0;
  Pose2 sensor_W;             ///< sensor pose in W at the scan
  std::vector<float> ranges;  ///< [m]; range_max_m where invalid
  std::vector<char> valid;
  /// Per beam: its (valid) hit is another robot, not a wall.
  std::vector<char> robot_hit;
};

/// `scan` without its robot hits: those beams invalid (what a mapper keeps
/// once the moving robots are filtered out), the walls' hits as they were.
LaserScan wallsOnly(const LaserScan& scan);

/// The hits of `scan` (valid beams) as points in the carrier's frame B
/// (the sensor's mount offset applied) [m], replacing `out`'s contents.
void scanPointsB(const LaserScan& scan, const LaserParams& p,
                 std::vector<Point2>& out);

class LaserSimulator {
 public:
  /// `world` may be null (no walls: only robots can be hit).
  LaserSimulator(const LaserParams& p, const world::OccupancyWorld* world);

  /// Scans from robot pose X_WB; `others` are the footprints to see (not
  /// the carrier's own). Noise from `rng`.
  void scan(const Pose2& X_WB, const std::vector<Footprint>& others, Rng& rng,
            LaserScan& out) const;

  /// Sensor pose in W for robot pose X_WB.
  Pose2 sensorPose(const Pose2& X_WB) const;
  const LaserParams& params() const { return p_; }
  /// Bearing of beam i in the sensor frame [rad].
  double beamAngle(std::size_t i) const;

 private:
  LaserParams p_;
  const world::OccupancyWorld* world_;
};

/// Distance along the ray from (ox, oy) with direction (dx, dy) (unit) to
/// rectangle f, or +inf if it misses (or starts inside).
double rayHitsFootprint(double ox, double oy, double dx, double dy,
                        const Footprint& f);
/// The same with cos/sin of the rectangle's heading given.
double rayHitsFootprint(double ox, double oy, double dx, double dy,
                        const Footprint& f, double cos_th, double sin_th);

}  // namespace formsim::sensors
