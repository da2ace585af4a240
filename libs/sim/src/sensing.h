// formsim sim (internal): the robots' own sensors, read once per tick:
// wheel odometry and the lasers.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "formsim/core/pose.h"
#include "formsim/core/rng.h"
#include "formsim/core/schedule.h"
#include "formsim/physics/backend.h"
#include "formsim/sensors/gyro.h"
#include "formsim/sensors/laser.h"
#include "formsim/sensors/odometry.h"

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::sim::detail {

/// Every robot's wheel odometry. It is integrated only for robots whose
/// odometry something reads (the robot controlling on it, its followers'
/// link, the navigator, or an observer): a 10 000-robot swarm on ground
/// truth skips it.
struct OdometrySensors {
  std::vector<sensors::WheelOdometry> odometry;  ///< one per robot
  std::vector<sensors::Gyro> gyros;              ///< one per robot
  std::vector<char> needed;                      ///< per robot
  std::vector<Pose2> poses;                      ///< this tick's, per robot
  std::vector<double> gyro_rate, gyro_yaw;       ///< this tick's, per robot
  std::vector<double> prev_theta;  ///< true heading at the previous tick

  /// Integrates the gyro and the wheel rotation since the previous tick
  /// (none at k = 0); `truth` is this tick's ground truth.
  void update(std::size_t k, const physics::Backend& backend, double dt_s,
              const physics::GroundTruth& truth) {
    for (std::size_t i = 0; i < odometry.size(); ++i) {
      if (!needed[i]) continue;
      const double th = truth.pose[i].theta;
      if (k > 0) {
        gyros[i].update(wrapToPi(th - prev_theta[i]), dt_s);
        odometry[i].update(backend.wheelAngles(i), dt_s, gyros[i].yaw());
      }
      prev_theta[i] = th;
      poses[i] = odometry[i].pose();
      gyro_rate[i] = gyros[i].rate();
      gyro_yaw[i] = gyros[i].yaw();
    }
  }
  bool any() const {
    for (char n : needed)
      if (n) return true;
    return false;
  }
};

/// The LDS-01 lasers of the carriers: scans at multiples of the laser
/// period (on the control clock), each seeing the walls and the other
/// robots' footprints.
class Lasers {
 public:
  Lasers(const sensors::LaserParams& p, const world::OccupancyWorld* world,
         std::vector<std::size_t> carriers, std::vector<Rng> rng,
         double footprint_length_m, double footprint_width_m,
         double chassis_x_m, double tolerance_s);

  bool empty() const { return carriers_.empty(); }
  /// Takes every carrier's scan if one is due at t_s; returns whether it
  /// did. `keep` appends copies to `out` (for the observers).
  bool scanIfDue(double t_s, const std::vector<Pose2>& poses, bool keep,
                 std::vector<sensors::LaserScan>& out);
  /// The newest scan of carrier c.
  const sensors::LaserScan& last(std::size_t c) const { return last_[c]; }
  /// The carrier index of robot r, or -1 if it carries no laser.
  int carrierOf(std::size_t r) const {
    for (std::size_t c = 0; c < carriers_.size(); ++c)
      if (carriers_[c] == r) return static_cast<int>(c);
    return -1;
  }
  const sensors::LaserParams& params() const { return p_; }

 private:
  sensors::LaserParams p_;
  std::unique_ptr<sensors::LaserSimulator> sim_;
  std::vector<std::size_t> carriers_;  ///< backend indices
  std::vector<Rng> rng_;               ///< one per carrier
  std::vector<sensors::LaserScan> last_;
  std::vector<sensors::Footprint> footprints_;
  double half_length_, half_width_, chassis_x_;
  PeriodicSchedule due_;
};

}  // namespace formsim::sim::detail
