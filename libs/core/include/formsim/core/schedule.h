// formsim core: instants k * period sampled on a slower or faster clock.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace formsim {

/// The instants 0, period, 2 period, ... of a rate-driven event (a
/// broadcast, a scan, a log entry) checked at the ticks of another clock.
/// due(t) is true when at least one instant not yet served is <= t (with a
/// tolerance for rounding); all of them are then served at once, so an event
/// faster than the clock fires once per tick, as a receiver polling would.
///
/// O(1) per call: the index of the first instant after t is computed with
/// floor() and then corrected by at most a step or two against the exact
/// test `k * period <= t + tolerance` (in double, as a loop stepping one
/// period at a time would evaluate it), so the results are the same as the
/// loop's for any period and tick times, whatever the rate.
class PeriodicSchedule {
 public:
  PeriodicSchedule(double period_s, double tolerance_s)
      : period_s_(period_s), tolerance_s_(tolerance_s) {}

  bool due(double t_s) {
    const double limit = t_s + tolerance_s_;
    if (!(at(next_) <= limit)) return false;  // also false for NaN
    // The first k with k * period > limit, from floor(limit / period) + 1.
    const double q = std::floor(limit / period_s_) + 1.0;
    std::uint64_t k = next_ + 1;
    if (q > static_cast<double>(k))
      k = q < kMaxIndex ? static_cast<std::uint64_t>(q)
                        : static_cast<std::uint64_t>(kMaxIndex);
    // k * period is non-decreasing in k (rounding is monotonic), so these
    // corrections find the same k as stepping one period at a time.
    while (k > next_ + 1 && at(k - 1) > limit) --k;
    while (k < static_cast<std::uint64_t>(kMaxIndex) && at(k) <= limit) ++k;
    next_ = k;
    return true;
  }

 private:
  /// 2^62: beyond any instant a run of at most 1e9 control ticks reaches.
  static constexpr double kMaxIndex = 4611686018427387904.0;
  double at(std::uint64_t k) const {
    return static_cast<double>(k) * period_s_;
  }
  double period_s_, tolerance_s_;
  std::uint64_t next_ = 0;  ///< index of the next instant
};

}  // namespace formsim
