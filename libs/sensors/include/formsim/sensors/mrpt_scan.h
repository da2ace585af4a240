// formsim sensors: a simulated scan as MRPT's CObservation2DRangeScan.
#pragma once

#include <mrpt/obs/CObservation2DRangeScan.h>

#include "formsim/sensors/laser.h"

namespace formsim::sensors {

/// Fills `o` with `s` (same beam layout: N rays over the aperture, first at
/// -aperture/2, counter-clockwise; the laser's mount pose as the sensor
/// pose). Label and timestamp are the caller's.
void fillMrptScan(const LaserScan& s, const LaserParams& p,
                  mrpt::obs::CObservation2DRangeScan& o);

}  // namespace formsim::sensors
