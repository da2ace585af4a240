// What the outputs cost: config/office_nav.ini (the leader on MRPT's
// reactive navigator, 3 followers, ODE, 300 s) run the way the app runs it
// (run::runScenario, everything written to disk), with
//   - no output at all (summary.json only),
//   - the logs: metrics.csv, trajectories.csv, run.rawlog, and the maps
//     built from the scans (run.simplemap, map.gridmap.gz/png, map.bt),
//   - everything: the logs plus the plots, overview, GIF and 3-D scene
//     (gnuplot runs as a child process; its time is included).
// Real-time factor = sim time / wall time of the whole call, best of N.
// The figures go in docs/benchmarks.md with this command:
//   ./build/bench/bench_logging [REPS]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "formsim/run/run.h"

using namespace formsim;

namespace {

double bestWall(const run::RunConfig& cfg, int reps, const char* tag) {
  run::RunOptions opt;
  opt.out_dir =
      (std::filesystem::temp_directory_path() / "formsim_bench_logging" / tag)
          .string();
  opt.quiet = true;
  double best = 1e300;
  for (int r = 0; r < reps; ++r) {
    std::filesystem::remove_all(opt.out_dir);
    const auto t0 = std::chrono::steady_clock::now();
    run::runScenario(cfg, opt);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    best = std::min(best, wall);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  const std::string path =
      std::string(FORMSIM_SOURCE_DIR) + "/config/office_nav.ini";
  const run::RunConfig base = run::loadRunConfig(path, {}, nullptr);
  const double sim_s = base.scenario.scenario.duration_s;

  run::RunConfig none = base;
  io::OutputParams& n = none.output;
  n.metrics_csv = n.trajectories_csv = n.plots = n.rawlog = false;
  n.maps.simplemap = n.maps.gridmap = n.maps.octomap = false;
  n.scene3d = n.animation = false;
  run::RunConfig logs = none;
  io::OutputParams& l = logs.output;
  l.metrics_csv = l.trajectories_csv = l.rawlog = true;
  l.maps.simplemap = l.maps.gridmap = l.maps.octomap = true;
  const run::RunConfig& all = base;  // office_nav.ini turns nothing off

  std::printf(
      "formsim output cost: office_nav.ini, %.0f s simulated, best of "
      "%d\n",
      sim_s, reps);
  std::printf("%-46s %9s %8s %9s\n", "outputs", "wall [s]", "RTF", "cost");
  const double w0 = bestWall(none, reps, "none");
  std::printf("%-46s %9.3f %7.0fx %9s\n", "none (summary.json)", w0, sim_s / w0,
              "-");
  const double w1 = bestWall(logs, reps, "logs");
  std::printf("%-46s %9.3f %7.0fx %+8.1f%%\n",
              "logs: CSVs, rawlog, simplemap, gridmap, octomap", w1, sim_s / w1,
              100.0 * (w1 / w0 - 1.0));
  const double w2 = bestWall(all, reps, "all");
  std::printf("%-46s %9.3f %7.0fx %+8.1f%%\n",
              "all: logs + plots, overview, GIF, 3-D scene", w2, sim_s / w2,
              100.0 * (w2 / w0 - 1.0));
  return 0;
}
