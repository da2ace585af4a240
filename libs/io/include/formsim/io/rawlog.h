// formsim io: the run as an MRPT rawlog ("observations" format).
//
// Written as a stream while the run goes, as run.rawlog.part, and renamed
// to run.rawlog when closed complete (an interrupted run that stops
// cleanly closes it up to the stop; a killed one leaves only the .part),
// gzip-compressed as MRPT's own tools write them; opens in
// rawlog-edit, RawLogViewer and every MRPT program that reads rawlogs.
// Per robot, at [output] rawlog_rate_hz:
//   <robot>_odom  CObservationOdometry: odometry pose, encoder tick
//                 increments since the previous entry, local velocities
//   <robot>_gt    CObservationRobotPose: ground-truth pose
// and at the laser rate, for each carrier:
//   <robot>_laser CObservation2DRangeScan: the LDS-01 scan
// Beside it, one rawlog per robot, <robot>.rawlog (same labels, same
// entries, that robot's only): a single-robot dataset for RawLogViewer,
// icp-slam and rbpf-slam (e.g. icp-slam on leader.rawlog with
// share/formsim/icp_slam_burger.ini).
// Timestamps are sim time t as 2000-01-01T00:00:00Z + t (MRPT reads a
// zero timestamp as none).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "formsim/sim/simulation.h"

namespace formsim::io {

class RawlogWriter final : public sim::Observer {
 public:
  /// `walls_only`: the scans without their robot hits.
  RawlogWriter(const std::string& path, const sim::Scenario& sc,
               std::vector<std::string> robot_names, double rate_hz,
               bool walls_only = false);
  ~RawlogWriter() override;
  void onTick(const sim::TickView& tick) override;
  /// Ends the gzip streams, fsyncs and renames them into place (throws
  /// OutputError if it cannot be written).
  void close();
  std::size_t observations() const { return count_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t count_ = 0;
};

}  // namespace formsim::io
