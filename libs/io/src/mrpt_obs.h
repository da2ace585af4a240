// Private helpers: formsim records as MRPT observations (timestamps: sim
// time through nav::simStamp).
#pragma once

#include <mrpt/obs/CObservation2DRangeScan.h>

#include <memory>
#include <string>

#include "formsim/sensors/laser.h"

namespace formsim::io::detail {

/// A formsim scan as MRPT's CObservation2DRangeScan (same beam layout:
/// N rays over the aperture, first at -aperture/2, counter-clockwise).
std::shared_ptr<mrpt::obs::CObservation2DRangeScan> toMrptScan(
    const sensors::LaserScan& s, const sensors::LaserParams& p,
    const std::string& label);

}  // namespace formsim::io::detail
