// formsim core: seeded random streams.
//
// There is no global RNG. Every random thing (a sensor, a noise model, a comm
// link) owns an Rng derived from the run's master seed and a stable stream
// name, so adding a robot never changes the numbers another robot sees, and
// the same seed gives the same bytes on every platform: the generator
// (xoshiro256**) and the normal sampler are implemented here rather than
// taken from <random>, whose distributions are implementation-defined.
#pragma once

#include <cstdint>
#include <string_view>

namespace formsim {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0);

  /// Stream `name` of master seed `seed`: independent of every other name.
  static Rng stream(std::uint64_t seed, std::string_view name);

  std::uint64_t nextU64();
  /// Uniform in [0, 1).
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal N(0, 1) (polar Box-Muller, spare value cached).
  double normal();
  /// N(mean, sigma^2); sigma == 0 returns mean without consuming numbers.
  double normal(double mean, double sigma) {
    return sigma == 0.0 ? mean : mean + sigma * normal();
  }
  /// True with probability p.
  bool bernoulli(double p) { return uniform() < p; }

 private:
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// 64-bit FNV-1a hash, used to turn stream names into seeds.
std::uint64_t hashName(std::string_view name);

}  // namespace formsim
