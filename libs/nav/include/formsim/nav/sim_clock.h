// formsim nav: sim time on MRPT's clock.
//
// MRPT's navigators read mrpt::Clock::now() (waypoint timestamps, the age of
// the last velocity command for PTG continuation). A simulation must give
// them sim time, or the same scenario would navigate differently on a busy
// machine. ScopedSimClock switches mrpt::Clock to its Simulated source for
// its lifetime and restores the previous source after; set(t) moves the
// clock. mrpt::Clock is process-wide: two simulations that drive MRPT
// navigators must not run in threads of one process at the same time (run
// them in separate processes, as formsim-sweep does).
#pragma once

#include <mrpt/core/Clock.h>

namespace formsim::nav {

/// Sim time t [s] as an MRPT timestamp: 2000-01-01T00:00:00Z + t (MRPT reads
/// a zero timestamp as "none", so sim time 0 must not map to it). The
/// rawlog and the navigators use the same mapping.
mrpt::Clock::time_point simStamp(double t_s);
/// The inverse of simStamp [s].
double simSeconds(mrpt::Clock::time_point stamp);

class ScopedSimClock {
 public:
  explicit ScopedSimClock(double t0_s = 0.0);
  ~ScopedSimClock();
  ScopedSimClock(const ScopedSimClock&) = delete;
  ScopedSimClock& operator=(const ScopedSimClock&) = delete;
  void set(double t_s);

 private:
  mrpt::Clock::Source previous_;
};

}  // namespace formsim::nav
