// formsim core: instants k * period sampled on a slower or faster clock.
#pragma once

#include <cstddef>

namespace formsim {

/// The instants 0, period, 2 period, ... of a rate-driven event (a
/// broadcast, a scan, a log entry) checked at the ticks of another clock.
/// due(t) is true when at least one instant not yet served is <= t (with a
/// tolerance for rounding); all of them are then served at once, so an event
/// faster than the clock fires once per tick, as a receiver polling would.
class PeriodicSchedule {
 public:
  PeriodicSchedule(double period_s, double tolerance_s)
      : period_s_(period_s), tolerance_s_(tolerance_s) {}

  bool due(double t_s) {
    bool any = false;
    while (static_cast<double>(next_) * period_s_ <= t_s + tolerance_s_) {
      ++next_;
      any = true;
    }
    return any;
  }

 private:
  double period_s_, tolerance_s_;
  std::size_t next_ = 0;  ///< index of the next instant
};

}  // namespace formsim
