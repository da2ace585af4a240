// LDS-01 scans per second: 360 beams on the office world's grid (MRPT ray
// casting) plus three robots in view (analytic occlusion).
//   ./build/bench/bench_laser
#include <benchmark/benchmark.h>

#include <string>

#include "formsim/sensors/laser.h"
#include "formsim/world/world.h"

using namespace formsim;

namespace {
const world::OccupancyWorld& office() {
  static const auto w = world::OccupancyWorld::load(
      std::string(FORMSIM_SOURCE_DIR) + "/worlds/office.ini");
  return w;
}

void BM_Scan(benchmark::State& state) {
  const bool walls = state.range(0) != 0;
  const auto n_robots = static_cast<std::size_t>(state.range(1));
  sensors::LaserSimulator las(sensors::LaserParams{},
                              walls ? &office() : nullptr);
  std::vector<sensors::Footprint> others;
  for (std::size_t i = 0; i < n_robots; ++i)
    others.push_back(
        {{-4.0 - 0.8 * double(i), 0.3 * double(i % 2), 0.2}, 0.069, 0.089});
  Rng rng(1);
  sensors::LaserScan s;
  double th = 0.0;
  for (auto _ : state) {
    las.scan({-5.0, 0.0, th}, others, rng, s);
    benchmark::DoNotOptimize(s.ranges.data());
    th += 0.01;
  }
  state.counters["scans_per_s"] = benchmark::Counter(
      double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Scan)
    ->ArgNames({"walls", "robots"})
    ->Args({1, 3})
    ->Args({1, 0})
    ->Args({0, 3})
    ->Unit(benchmark::kMicrosecond);
}  // namespace

BENCHMARK_MAIN();
