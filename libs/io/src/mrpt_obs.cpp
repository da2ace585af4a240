#include "mrpt_obs.h"

#include "formsim/sensors/mrpt_scan.h"

#include "formsim/nav/sim_clock.h"

#include <mrpt/poses/CPose3D.h>

namespace formsim::io::detail {

std::shared_ptr<mrpt::obs::CObservation2DRangeScan> toMrptScan(
    const sensors::LaserScan& s, const sensors::LaserParams& p,
    const std::string& label) {
  auto o = std::make_shared<mrpt::obs::CObservation2DRangeScan>();
  o->sensorLabel = label;
  o->timestamp = nav::simStamp(s.t_s);
  sensors::fillMrptScan(s, p, *o);
  return o;
}

}  // namespace formsim::io::detail
