// Localization cost: one particle-filter update once the pose is known
// (KLD-sampling has brought the particles down), and office_nav with the
// filter on every robot as a whole process.
//   ./build/bench/bench_localization
// BM_UpdateConverged: the office corridor, the robot driving up and down
// it at 0.2 m/s, a scan every 0.2 s (the LDS-01's 5 Hz), exact odometry;
// the filter has run 50 updates before the timing starts. Counters: the
// mean particle count, ms per update, the error at the end.
// BM_OfficeNavEveryRobotOnPf: formsim config/office_nav.ini with every robot
// carrying its laser and running the filter on a Burger's default odometry,
// all outputs on; the counter rt_factor is sim time over wall time of the
// whole process (start to exit).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <string>

#include "formsim/core/process.h"
#include "formsim/localization/particle_filter.h"
#include "formsim/sensors/laser.h"
#include "formsim/world/world.h"

using namespace formsim;

namespace {

const world::OccupancyWorld& office() {
  static const auto w = world::OccupancyWorld::load(
      std::string(FORMSIM_SOURCE_DIR) + "/worlds/office.ini");
  return w;
}

/// The robot's pose after k scans: up and down the corridor, 0.04 m a scan
/// (0.2 m/s at 5 Hz), turning round at each end.
Pose2 along(int k) {
  const int phase = k % 700;
  if (phase < 350) return {-7.0 + 0.04 * phase, 0.0, 0.0};
  return {7.0 - 0.04 * (phase - 350), 0.0, 3.141592653589793};
}

void BM_UpdateConverged(benchmark::State& state) {
  const localization::LocalizationParams p;
  const sensors::LaserParams laser;
  const sensors::LaserSimulator sim(laser, &office());
  auto map = localization::likelihoodMap(office(), p, laser);
  Pose2 truth = along(0);
  localization::ParticleFilter pf(p, map, laser, truth, truth, Rng(1));
  Rng noise(2);
  sensors::LaserScan scan;
  int k = 0;
  for (; k < 50; ++k) {
    truth = along(k);
    sim.scan(truth, {}, noise, scan);
    pf.update(scan, truth);
  }
  double particles = 0.0, seconds = 0.0;
  std::size_t n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    truth = along(k++);
    sim.scan(truth, {}, noise, scan);
    state.ResumeTiming();
    const auto a = std::chrono::steady_clock::now();
    pf.update(scan, truth);
    seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - a)
            .count();
    particles += static_cast<double>(pf.particles());
    ++n;
  }
  state.counters["particles"] = particles / static_cast<double>(n);
  state.counters["ms_per_update"] = 1e3 * seconds / static_cast<double>(n);
  const Pose2 e = pf.poseNow(truth);
  state.counters["error_mm"] = 1e3 * std::hypot(e.x - truth.x, e.y - truth.y);
}
BENCHMARK(BM_UpdateConverged)->Unit(benchmark::kMicrosecond);

void BM_OfficeNavEveryRobotOnPf(benchmark::State& state) {
  const std::string out = "/tmp/formsim_bench_localization";
  const double sim_s = 300.0;  // office_nav's duration_s
  double wall = 0.0;
  for (auto _ : state) {
    ProcessOptions opt;
    opt.stdout_file = "/dev/null";
    opt.stderr_file = "/dev/null";
    const auto a = std::chrono::steady_clock::now();
    const auto r = runProcess(
        {FORMSIM_APP,
         std::string(FORMSIM_SOURCE_DIR) + "/config/office_nav.ini", "--quiet",
         "--out", out, "--set", "laser.carriers=all", "--set",
         "localization.method=pf", "--set", "odometry.noise_model=burger",
         "--set", "odometry.heading=imu"},
        opt);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - a)
                .count();
    if (!r.started || r.exit_code != 0) {
      state.SkipWithError("formsim failed");
      return;
    }
  }
  const double per_run = wall / static_cast<double>(state.iterations());
  state.counters["wall_s"] = per_run;
  state.counters["rt_factor"] = sim_s / per_run;
}
BENCHMARK(BM_OfficeNavEveryRobotOnPf)
    ->Unit(benchmark::kSecond)
    ->Iterations(3)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
