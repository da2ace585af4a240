// Real-time factor of the ODE backend: the thesis's rounded Lyapunov
// scenario (4 Burgers, 60 s) with and without outputs, and the scaling with
// the number of Burgers. Prints a table; the figures go in
// docs/benchmarks.md with this command:
//   ./build/bench/bench_ode [--quick]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "formsim/run/run.h"
#include "formsim/sim/simulation.h"

using namespace formsim;

namespace {

/// Best of `reps` runs (least disturbed by the machine's other load).
double bestRtf(const sim::Scenario& sc, int reps) {
  double best = 0.0;
  for (int r = 0; r < reps; ++r) {
    sim::Simulation s(sc);
    best = std::max(best, s.run().real_time_factor);
  }
  return best;
}

/// A leader and n - 1 followers in rows of up to 5, 1 m apart, behind it,
/// each following the leader (the thesis's flat formation, scaled up).
sim::Scenario swarm(const sim::Scenario& base, int n, double duration_s) {
  sim::Scenario sc = base;
  sc.scenario.duration_s = duration_s;
  sc.followers.clear();
  sc.scenario.followers.clear();
  sc.leader.start = {0.0, 0.0, 0.0};
  for (int i = 0; i < n - 1; ++i) {
    const int row = i / 5 + 1, col = i % 5 - 2;
    sim::FollowerParams f;
    f.name = "f" + std::to_string(i);
    const double x_d = -1.0 * row, y_d = 1.0 * col;
    f.slot.separation_m = std::hypot(x_d, y_d);
    f.slot.bearing_rad = std::atan2(y_d, x_d);
    f.start = {x_d - 0.2, y_d + 0.1, 0.0};
    f.controller = "lyapunov";
    f.estimator = "svsf";
    sc.followers.push_back(f);
    sc.scenario.followers.push_back(f.name);
  }
  sc.leader.trajectory.driver = "rounded";
  sc.leader.trajectory.turn_radius_m = 8.0;
  return sc;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int reps = quick ? 1 : 3;
  const std::string cfg_path =
      std::string(FORMSIM_SOURCE_DIR) + "/config/seed_rounded_lyapunov.ini";
  run::RunConfig cfg = run::loadRunConfig(
      cfg_path, {"scenario.backend=ode", "scenario.duration_s=60"}, nullptr);

  std::printf("formsim ODE benchmark (physics step %.0f ms, control %.0f Hz)\n",
              cfg.scenario.scenario.physics_dt_s * 1e3,
              cfg.scenario.scenario.control_rate_hz);
  std::printf("%-44s %10s\n", "case", "RTF");
  for (const char* model : {"lean", "hinged"}) {
    sim::Scenario sc = cfg.scenario;
    sc.burger.model = model;
    std::printf(
        "%-44s %9.0fx\n",
        (std::string("seed_rounded_lyapunov, 60 s, ") + model + ", no output")
            .c_str(),
        bestRtf(sc, reps));
  }
  {
    // The whole run as the app does it: CSV, plots off (gnuplot is a
    // separate process), summary.
    run::RunConfig c = cfg;
    c.output.plots = false;
    run::RunOptions opt;
    opt.out_dir =
        (std::filesystem::temp_directory_path() / "formsim_bench").string();
    opt.quiet = true;
    double best = 0.0;
    for (int r = 0; r < reps; ++r)
      best = std::max(best, run::runScenario(c, opt).real_time_factor);
    std::printf("%-44s %9.0fx\n", "seed_rounded_lyapunov, 60 s, lean, CSV out",
                best);
  }
  std::printf("\n%-10s %-8s %12s %16s\n", "burgers", "model", "RTF",
              "us/physics step");
  for (int n : {4, 16, 64, 100}) {
    for (const char* model : {"lean", "hinged"}) {
      if (quick && n > 16) continue;
      sim::Scenario sc = swarm(cfg.scenario, n, n >= 64 ? 10.0 : 20.0);
      sc.burger.model = model;
      const double rtf = bestRtf(sc, n >= 64 ? 1 : reps);
      std::printf("%-10d %-8s %11.1fx %16.1f\n", n, model, rtf,
                  1e6 * sc.scenario.physics_dt_s / rtf);
    }
  }
  return 0;
}
