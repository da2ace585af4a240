#include "mrpt_obs.h"

#include "formsim/nav/sim_clock.h"

#include <mrpt/poses/CPose3D.h>

namespace formsim::io::detail {

std::shared_ptr<mrpt::obs::CObservation2DRangeScan> toMrptScan(
    const sensors::LaserScan& s, const sensors::LaserParams& p,
    const std::string& label) {
  auto o = std::make_shared<mrpt::obs::CObservation2DRangeScan>();
  o->sensorLabel = label;
  o->timestamp = nav::simStamp(s.t_s);
  o->aperture = static_cast<float>(p.fov_rad);
  o->maxRange = static_cast<float>(p.range_max_m);
  o->rightToLeft = true;
  o->stdError = static_cast<float>(p.range_noise_m);
  o->sensorPose = mrpt::poses::CPose3D(p.mount_x_m, p.mount_y_m, p.mount_z_m);
  o->resizeScan(s.ranges.size());
  for (std::size_t k = 0; k < s.ranges.size(); ++k) {
    o->setScanRange(k, s.ranges[k]);
    o->setScanRangeValidity(k, s.valid[k] != 0);
  }
  return o;
}

}  // namespace formsim::io::detail
