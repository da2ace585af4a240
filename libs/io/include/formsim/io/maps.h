// formsim io: maps built from the run's laser scans at ground-truth poses.
//
//   run.simplemap    MRPT CSimpleMap (ground-truth pose + scan keyframes);
//                    observations2map and MRPT's SLAM tools read it
//   map.png          the occupancy grid built from the scans (MRPT's
//   map.gridmap.gz   COccupancyGridMap2D: PNG and its serialised form)
//   map.bt           an OctoMap (octomap::OcTree, rays cast from the sensor
//                    to each hit at the sensor's height); opens in octovis
// Each can be switched off in [output].
#pragma once

#include <memory>
#include <string>

#include "formsim/sim/simulation.h"

namespace formsim::io {

struct MapOutputs {
  bool simplemap = true;
  bool gridmap = true;
  bool octomap = true;
  double resolution_m = 0.05;
  /// Scans per second per carrier that go into the maps (at most the laser
  /// rate; the rawlog keeps every scan) [Hz].
  double scan_rate_hz = 1.0;
  /// The scans without their robot hits (sensors::wallsOnly), in the maps
  /// and in the rawlogs: what a mapper keeps of the walls.
  bool walls_only = false;
};

class MapBuilder final : public sim::Observer {
 public:
  MapBuilder(const sim::Scenario& sc, std::vector<std::string> robot_names,
             const MapOutputs& what);
  ~MapBuilder() override;
  void onTick(const sim::TickView& tick) override;
  /// Writes the enabled files into out_dir; returns the number of scans
  /// inserted.
  std::size_t write(const std::string& out_dir);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formsim::io
