// LDS-01 scans: formsim's laser (MRPT's ray casting on the world's grid,
// plus the robots in view, the range noise and the full-range fix) against
// MRPT's bare COccupancyGridMap2D::laserScanSimulator on the same grid and
// poses.
//   ./build/bench/bench_laser
// BM_LaserVsMrpt times both alternately at each pose, in one run, and
// reports the ratio (formsim / MRPT): the cost of what formsim adds.
#include <benchmark/benchmark.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/poses/CPose2D.h>

#include <chrono>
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
/// The default scenario's world: a free 200 m arena, walls 100 m away.
const world::OccupancyWorld& arena() {
  static const auto w = world::OccupancyWorld::load(
      std::string(FORMSIM_SOURCE_DIR) + "/worlds/empty_arena.ini");
  return w;
}

std::vector<sensors::Footprint> robotsNear(double x, double y, std::size_t n) {
  std::vector<sensors::Footprint> others;
  for (std::size_t i = 0; i < n; ++i)
    others.push_back({{x + 0.8 + 0.8 * double(i), y + 0.3 * double(i % 2), 0.2},
                      0.069,
                      0.089});
  return others;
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

/// formsim's scan and MRPT's bare laserScanSimulator (the call formsim
/// makes: the same grid, sensor pose, beams, aperture and range), alternated
/// at the same poses; world 0: the office corridor, 1: the free arena.
void BM_LaserVsMrpt(benchmark::State& state) {
  const bool in_arena = state.range(0) != 0;
  const auto n_robots = static_cast<std::size_t>(state.range(1));
  const world::OccupancyWorld& w = in_arena ? arena() : office();
  const sensors::LaserParams p;
  sensors::LaserSimulator las(p, &w);
  const double x0 = in_arena ? 2.0 : -5.0, y0 = in_arena ? 1.0 : 0.0;
  const auto others = robotsNear(x0, y0, n_robots);
  Rng rng(1);
  sensors::LaserScan s;
  mrpt::obs::CObservation2DRangeScan o;
  o.aperture = static_cast<float>(p.fov_rad);
  o.maxRange = static_cast<float>(
      p.range_max_m /
      mrpt::maps::COccupancyGridMap2D::RAYTRACE_STEP_SIZE_IN_CELL_UNITS);
  o.rightToLeft = true;
  using Clock = std::chrono::steady_clock;
  double t_formsim = 0.0, t_mrpt = 0.0;
  double th = 0.0;
  for (auto _ : state) {
    const Pose2 X_WB{x0, y0, th};
    const Pose2 S = las.sensorPose(X_WB);
    const auto a = Clock::now();
    w.grid().laserScanSimulator(o, mrpt::poses::CPose2D(S.x, S.y, S.theta),
                                0.5f, static_cast<std::size_t>(p.beams), 0.0f,
                                1, 0.0f);
    const auto b = Clock::now();
    las.scan(X_WB, others, rng, s);
    const auto c = Clock::now();
    benchmark::DoNotOptimize(o.getScanSize());
    benchmark::DoNotOptimize(s.ranges.data());
    t_mrpt += std::chrono::duration<double>(b - a).count();
    t_formsim += std::chrono::duration<double>(c - b).count();
    th += 0.01;
  }
  const double n = double(state.iterations());
  state.counters["mrpt_us"] = 1e6 * t_mrpt / n;
  state.counters["formsim_us"] = 1e6 * t_formsim / n;
  state.counters["ratio"] = t_mrpt > 0 ? t_formsim / t_mrpt : 0.0;
}
BENCHMARK(BM_LaserVsMrpt)
    ->ArgNames({"arena", "robots"})
    ->Args({0, 3})
    ->Args({0, 0})
    ->Args({1, 3})
    ->Unit(benchmark::kMicrosecond);
}  // namespace

BENCHMARK_MAIN();
