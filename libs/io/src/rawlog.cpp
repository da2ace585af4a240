#include "formsim/io/rawlog.h"

#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationIMU.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include "formsim/core/schedule.h"
#include "formsim/nav/sim_clock.h"
#include "gz_file.h"
#include "mrpt_obs.h"

namespace formsim::io {

namespace {
/// (v, w) as an odometry observation's local velocity. MRPT's
/// CRobot2DPoseEstimator (icp-slam's pose extrapolation) turns a moving
/// robot with w exactly 0 into NaN poses (it computes the radius v / w and
/// multiplies it by sin(0)): a straight drive is written with w = 1e-9
/// rad/s, a radius of 10^8 m, below anything the float fields resolve
/// against a turn.
mrpt::math::TTwist2D mrptVelocity(double v, double w) {
  if (w == 0.0 && v != 0.0) w = 1e-9;
  return {v, 0.0, w};
}
}  // namespace

struct RawlogWriter::Impl {
  detail::GzFile f;  ///< run.rawlog.part until close()
  /// Per robot: <robot>.rawlog.part until close()
  std::vector<std::unique_ptr<detail::GzFile>> per_robot;
  const sim::Scenario& sc;
  std::vector<std::string> names;
  PeriodicSchedule log_due{1.0, 0.0};  // set in the constructor
  std::vector<std::int64_t> last_ticks_l, last_ticks_r;
  bool walls_only = false;
  Impl(const std::string& path, const sim::Scenario& s) : f(path), sc(s) {}
};

RawlogWriter::RawlogWriter(const std::string& path, const sim::Scenario& sc,
                           std::vector<std::string> robot_names, double rate_hz,
                           bool walls_only)
    : impl_(std::make_unique<Impl>(path, sc)) {
  Impl& m = *impl_;
  m.walls_only = walls_only;
  m.names = std::move(robot_names);
  m.log_due = PeriodicSchedule(1.0 / rate_hz, 1e-9 / rate_hz);
  m.last_ticks_l.assign(m.names.size(), 0);
  m.last_ticks_r.assign(m.names.size(), 0);
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  for (const auto& n : m.names)
    m.per_robot.push_back(
        std::make_unique<detail::GzFile>((dir / (n + ".rawlog")).string()));
}

RawlogWriter::~RawlogWriter() = default;

void RawlogWriter::onTick(const sim::TickView& tick) {
  Impl& m = *impl_;
  auto arch = mrpt::serialization::archiveFrom(m.f);
  // Every observation goes to run.rawlog and to its robot's own rawlog.
  const auto put = [&](std::size_t robot,
                       const mrpt::serialization::CSerializable& o) {
    arch << o;
    auto own = mrpt::serialization::archiveFrom(*m.per_robot[robot]);
    own << o;
  };
  const auto stamp = nav::simStamp(tick.t_s);
  if (m.log_due.due(tick.t_s)) {
    for (std::size_t i = 0; i < m.names.size(); ++i) {
      const Pose2& gt = (*tick.poses)[i];
      const Twist2& u = (*tick.twists)[i];
      mrpt::obs::CObservationRobotPose g;
      g.sensorLabel = m.names[i] + "_gt";
      g.timestamp = stamp;
      g.pose.mean = mrpt::poses::CPose3D(gt.x, gt.y, 0.0, gt.theta, 0.0, 0.0);
      g.pose.cov.setDiagonal(1e-12);
      put(i, g);

      mrpt::obs::CObservationOdometry o;
      o.sensorLabel = m.names[i] + "_odom";
      o.timestamp = stamp;
      const Pose2& op = (*tick.odometry)[i];
      o.odometry = mrpt::poses::CPose2D(op.x, op.y, op.theta);
      if (tick.odometry_state) {
        const auto& odo = (*tick.odometry_state)[i];
        o.hasEncodersInfo = true;
        o.encoderLeftTicks =
            static_cast<std::int32_t>(odo.ticksLeft() - m.last_ticks_l[i]);
        o.encoderRightTicks =
            static_cast<std::int32_t>(odo.ticksRight() - m.last_ticks_r[i]);
        m.last_ticks_l[i] = odo.ticksLeft();
        m.last_ticks_r[i] = odo.ticksRight();
        o.hasVelocities = true;
        o.velocityLocal = mrptVelocity(odo.twist().v, odo.twist().w);
      } else {
        o.hasVelocities = true;
        o.velocityLocal = mrptVelocity(u.v, u.w);
      }
      put(i, o);
      count_ += 2;
      if (tick.gyro_rate) {
        // The gyro as the OpenCR reports it: the yaw rate and the yaw it
        // integrated (the odometry's heading with heading = imu).
        mrpt::obs::CObservationIMU imu;
        imu.sensorLabel = m.names[i] + "_imu";
        imu.timestamp = stamp;
        imu.set(mrpt::obs::IMU_WZ, (*tick.gyro_rate)[i]);
        imu.set(mrpt::obs::IMU_YAW, wrapToPi((*tick.gyro_yaw)[i]));
        put(i, imu);
        ++count_;
      }
    }
  }
  if (tick.scans) {
    const auto& lp = m.sc.laser;
    for (const auto& s : *tick.scans) {
      const auto o =
          detail::toMrptScan(m.walls_only ? sensors::wallsOnly(s) : s, lp,
                             m.names[s.robot] + "_laser");
      put(s.robot, *o);
      ++count_;
    }
  }
}

void RawlogWriter::close() {
  impl_->f.commit();
  for (auto& f : impl_->per_robot) f->commit();
}

}  // namespace formsim::io
