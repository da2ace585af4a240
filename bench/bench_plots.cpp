// What the native figures cost, apart from the run: config/
// seed_rounded_lyapunov.ini (the default scenario, 200 s) simulated once
// with the plots' recorder, then its figures drawn REPS times into a
// scratch directory, as the app draws them (io::writePlots: the four plots
// as PNG, PDF and SVG, overview.png, formation.gif). Prints the median wall
// time of a call and each figure's median thread CPU time (the pages run
// on up to 4 threads). The figures go in docs/benchmarks.md with
//   ./build/bench/bench_plots [REPS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "formsim/io/output.h"
#include "formsim/io/plots.h"
#include "formsim/run/run.h"
#include "formsim/sim/simulation.h"

using namespace formsim;

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::max(1, std::atoi(argv[1])) : 9;
  const std::string path =
      std::string(FORMSIM_SOURCE_DIR) + "/config/seed_rounded_lyapunov.ini";
  const run::RunConfig cfg = run::loadRunConfig(path, {}, nullptr);
  sim::Simulation simu(cfg.scenario);
  io::PlotRecorder rec(cfg.scenario, simu.robotNames(), 4000, true,
                       cfg.output.animation && cfg.output.plot.animation_scans);
  simu.addObserver(&rec);
  const sim::Result r = simu.run();
  const auto dir =
      std::filesystem::temp_directory_path() / "formsim_bench_plots";
  std::vector<double> walls;
  std::map<std::string, std::vector<double>> cpu;
  std::vector<std::string> order;
  std::vector<double> totals;
  for (int k = 0; k < reps; ++k) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    io::PlotCpu each;
    std::ostringstream log;
    const auto t0 = std::chrono::steady_clock::now();
    io::writePlots(dir.string(), cfg.output, rec, simu.world(),
                   io::PlotContext{&r, &cfg.scenario, true, &log, &each});
    walls.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count());
    double total = 0;
    for (const auto& [name, s] : each) {
      if (!cpu.count(name)) order.push_back(name);
      cpu[name].push_back(s);
      total += s;
    }
    totals.push_back(total);
  }
  std::filesystem::remove_all(dir);
  std::printf(
      "bench_plots: %s, %d draws: wall %.1f ms a draw (median), "
      "CPU %.1f ms\n",
      path.c_str(), reps, 1e3 * median(walls), 1e3 * median(totals));
  for (const auto& name : order)
    std::printf("  %-28s %7.1f ms CPU\n", name.c_str(),
                1e3 * median(cpu[name]));
}
