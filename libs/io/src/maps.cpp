#include "formsim/io/maps.h"

#include "formsim/core/schedule.h"

#include <mrpt/img/CImage.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/poses/CPose3DPDFGaussian.h>
#include <mrpt/serialization/CArchive.h>

#include <fcntl.h>
#include <octomap/OcTree.h>
#include <unistd.h>
#include <cmath>

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "formsim/core/files.h"
#include "gz_file.h"
#include "mrpt_obs.h"
#include "png_bytes.h"

namespace fs = std::filesystem;

namespace formsim::io {

struct MapBuilder::Impl {
  const sim::Scenario& sc;
  std::vector<std::string> names;
  MapOutputs what;
  mrpt::maps::CSimpleMap simplemap;
  mrpt::maps::COccupancyGridMap2D grid;
  octomap::OcTree octo;
  std::size_t scans = 0;
  PeriodicSchedule due;  ///< the scan instants that go into the maps
  Impl(const sim::Scenario& s, const MapOutputs& w)
      : sc(s),
        what(w),
        grid(-10.0f, 10.0f, -10.0f, 10.0f, static_cast<float>(w.resolution_m)),
        octo(w.resolution_m),
        due(1.0 / w.scan_rate_hz, 1e-9 / s.scenario.control_rate_hz) {
    // Scans are noisy (LDS-01: 1 cm); MRPT's defaults suit that. Do not
    // mark free the cells of max-range (no-return) beams far away.
    grid.insertionOptions.maxDistanceInsertion =
        static_cast<float>(s.laser.range_max_m);
  }
};

MapBuilder::MapBuilder(const sim::Scenario& sc,
                       std::vector<std::string> robot_names,
                       const MapOutputs& what)
    : impl_(std::make_unique<Impl>(sc, what)) {
  impl_->names = std::move(robot_names);
}

MapBuilder::~MapBuilder() = default;

void MapBuilder::onTick(const sim::TickView& tick) {
  Impl& m = *impl_;
  if (!tick.scans || tick.scans->empty() || !m.due.due(tick.t_s)) return;
  for (const auto& s : *tick.scans) {
    const Pose2& p = (*tick.poses)[s.robot];
    const mrpt::poses::CPose3D pose(p.x, p.y, 0.0, p.theta, 0.0, 0.0);
    const auto obs =
        detail::toMrptScan(m.what.walls_only ? sensors::wallsOnly(s) : s,
                           m.sc.laser, m.names[s.robot] + "_laser");
    if (m.what.gridmap) m.grid.insertObservation(*obs, pose);
    if (m.what.octomap) {
      // The scan's hits as 3-D points at the sensor's height, inserted with
      // OctoMap's ray casting from the sensor (free along the beam). Inner
      // nodes are updated once, before writing (lazy_eval): the same leaves,
      // without re-walking the tree for every beam (that was 70 % of the
      // cost of all outputs in office_nav, callgrind).
      const Pose2& S = s.sensor_W;
      const double z = m.sc.laser.mount_z_m;
      octomap::Pointcloud cloud;
      for (std::size_t k = 0; k < s.ranges.size(); ++k) {
        if (!s.valid[k] || (m.what.walls_only && s.robot_hit[k])) continue;
        const double a = S.theta + sensors::beamAngle(m.sc.laser, k);
        cloud.push_back(static_cast<float>(S.x + s.ranges[k] * std::cos(a)),
                        static_cast<float>(S.y + s.ranges[k] * std::sin(a)),
                        static_cast<float>(z));
      }
      m.octo.insertPointCloud(
          cloud,
          octomap::point3d(static_cast<float>(S.x), static_cast<float>(S.y),
                           static_cast<float>(z)),
          m.sc.laser.range_max_m, /*lazy_eval=*/true);
    }
    if (m.what.simplemap) {
      auto sf = std::make_shared<mrpt::obs::CSensoryFrame>();
      sf->insert(obs);
      auto pdf = std::make_shared<mrpt::poses::CPose3DPDFGaussian>();
      pdf->mean = pose;
      pdf->cov.setDiagonal(1e-12);
      m.simplemap.insert(pdf, sf);
    }
    ++m.scans;
  }
}

std::size_t MapBuilder::write(const std::string& out_dir) {
  Impl& m = *impl_;
  const fs::path dir(out_dir);
  // Each as MRPT's saveToFile / saveAsBitmapFile and OctoMap's writeBinary
  // write it, but through formsim's checked writers (temporary + rename).
  if (m.what.simplemap) {
    detail::GzFile f((dir / "run.simplemap").string());
    auto arch = mrpt::serialization::archiveFrom(f);
    arch << m.simplemap;
    f.commit();
  }
  if (m.what.gridmap) {
    mrpt::img::CImage img;
    m.grid.getAsImage(img);
    writeFileAtomic((dir / "map.png").string(), detail::encodePng(img));
    detail::GzFile f((dir / "map.gridmap.gz").string());
    auto arch = mrpt::serialization::archiveFrom(f);
    arch << m.grid;
    f.commit();
  }
  if (m.what.octomap) {
    // OctoMap prints its progress ("done.") with fprintf(stderr): silence
    // file descriptor 2 around the call (this thread is the only writer).
    std::fflush(stderr);
    const int saved = ::dup(2);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (null_fd >= 0) ::dup2(null_fd, 2);
    m.octo.updateInnerOccupancy();
    std::ostringstream bt;
    const bool ok = m.octo.writeBinary(bt);
    std::fflush(stderr);
    if (saved >= 0) {
      ::dup2(saved, 2);
      ::close(saved);
    }
    if (null_fd >= 0) ::close(null_fd);
    if (!ok) throw std::runtime_error("OctoMap could not serialise map.bt");
    writeFileAtomic((dir / "map.bt").string(), bt.str());
  }
  return m.scans;
}

}  // namespace formsim::io
