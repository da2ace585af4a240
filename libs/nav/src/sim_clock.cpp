#include "formsim/nav/sim_clock.h"

namespace formsim::nav {

namespace {
constexpr double kEpoch_s = 946684800.0;  // 2000-01-01T00:00:00Z
}

mrpt::Clock::time_point simStamp(double t_s) {
  return mrpt::Clock::fromDouble(kEpoch_s + t_s);
}

double simSeconds(mrpt::Clock::time_point stamp) {
  return mrpt::Clock::toDouble(stamp) - kEpoch_s;
}

ScopedSimClock::ScopedSimClock(double t0_s)
    : previous_(mrpt::Clock::getActiveClock()) {
  // Set the time first: the clock must never read as the epoch of 1970.
  mrpt::Clock::setSimulatedTime(simStamp(t0_s));
  mrpt::Clock::setActiveClock(mrpt::Clock::Simulated);
}

ScopedSimClock::~ScopedSimClock() { mrpt::Clock::setActiveClock(previous_); }

void ScopedSimClock::set(double t_s) {
  mrpt::Clock::setSimulatedTime(simStamp(t_s));
}

}  // namespace formsim::nav
