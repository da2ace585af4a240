// formsim: runs one leader-follower formation scenario headless.
//
//   formsim CONFIG.ini [--out DIR] [--seed N] [--set SECTION.KEY=VALUE]...
//           [--gui [--speed X] [--gui-snapshot FILE@T]...]
//   formsim --write-reference FILE
//   formsim --describe-world WORLD.ini
//
// Exit codes: see kExitCodes (formsim --help).
#include <dlfcn.h>
#include <link.h>
#include <tclap/CmdLine.h>
#include <time.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "app_main.h"
#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/io/summary.h"
#include "formsim/nav/trajectory.h"
#include "formsim/run/run.h"
#include "formsim/viz/options.h"
#include "formsim/world/world.h"

#ifndef FORMSIM_VERSION
#define FORMSIM_VERSION "0.0.0"
#endif

namespace {

constexpr int kExitNonFinite = 3;
const char* const kExitCodes =
    " Exit codes: 0 success; 1 failure (an output that cannot be written "
    "included: full disk, read-only file system, no permission); 2 bad "
    "input (config, world, command line); 3 the run stopped on a non-finite "
    "robot state (outputs written up to there, summary.json \"stopped\"); "
    "4 the run completed but a [checks] item failed (outputs written, "
    "summary.json \"checks\" lists which and why; stderr too); "
    "130, 143, 129 interrupted by SIGINT, SIGTERM, SIGHUP (the current tick "
    "finished, outputs written up to there, summary.json \"interrupted\": "
    "true).";

volatile std::sig_atomic_t g_signal = 0;  // the stop signal received, or 0

extern "C" void onStopSignal(int sig) {
  // The first stop signal is kept; more (a second Ctrl-C while the outputs
  // are written) change nothing: the run still ends at the tick after the
  // first, writes its files whole and exits with that signal's code.
  if (g_signal == 0) g_signal = sig;
}

void installStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &sa, nullptr);
}

/// formsim --describe-world: the world's figures (summary.json's "world"
/// block) and how long it took to load.
int describeWorld(const std::string& path) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto w = formsim::world::OccupancyWorld::load(path);
  const double load_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  auto j = formsim::io::worldToJson(w, path);
  j["load_time_s"] = load_s;
  std::cout << j.dump(2) << "\n";
  return 0;
}

/// CPU time the process has used so far [s].
double processCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// formsim --profile: where the run's time went, on stderr.
void printProfile(double pre_main_cpu_s, const formsim::run::Profile& p,
                  double total_s) {
  int objects = 0;
  dl_iterate_phdr(
      [](dl_phdr_info*, std::size_t, void* n) {
        ++*static_cast<int*>(n);
        return 0;
      },
      &objects);
  const double startup = pre_main_cpu_s + p.config_s + p.setup_s +
                         p.outputs_setup_s + p.first_tick_s;
  const auto ms = [](double s) { return 1e3 * s; };
  std::fprintf(stderr,
               "formsim: profile [ms]: start-up %.1f = before main %.1f (CPU: "
               "loading %d shared objects, static initialisers) + config %.1f "
               "+ set-up %.1f (world, bodies, robots, navigator) + outputs "
               "set-up %.1f + first tick %.1f\n",
               ms(startup), ms(pre_main_cpu_s), objects, ms(p.config_s),
               ms(p.setup_s), ms(p.outputs_setup_s), ms(p.first_tick_s));
  std::fprintf(stderr,
               "formsim: profile [ms]: simulation %.1f, outputs' thread "
               "catching up %.1f, outputs after it %.1f, summary %.1f; main "
               "to exit %.1f\n",
               ms(p.simulation_s), ms(p.drain_s), ms(p.finish_s),
               ms(p.summary_s), ms(total_s));
  for (const auto& o : p.outputs)
    std::fprintf(stderr,
                 "formsim: profile [ms]:   %-26s in the loop %7.1f, after "
                 "it %7.1f\n",
                 o.name.c_str(), ms(o.observe_s), ms(o.finish_s));
  if (p.plot_cpu.empty()) return;
  double all = 0;
  std::string each;
  for (const auto& [name, s] : p.plot_cpu) {
    all += s;
    char b[160];
    std::snprintf(b, sizeof b, "%s%s %.1f", each.empty() ? "" : ", ",
                  name.c_str(), ms(s));
    each += b;
  }
  std::fprintf(stderr,
               "formsim: profile [ms]: plots' CPU %.1f (thread CPU, on up to "
               "4 threads): %s\n",
               ms(all), each.c_str());
}

/// The GUI module (formsim/viz/options.h): beside the executable (a build
/// tree) or in <exe>/../<libdir>/formsim (an install). Throws InputError
/// naming --gui if it cannot be loaded.
const formsim::viz::GuiPlugin& loadGui() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  std::string tried, why;
  for (const fs::path& p : {exe_dir / formsim::viz::kGuiPluginFile,
                            exe_dir / ".." / FORMSIM_LIBDIR / "formsim" /
                                formsim::viz::kGuiPluginFile}) {
    tried += (tried.empty() ? "" : ", ") + p.string();
    if (!fs::exists(p)) continue;
    void* h = dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) {
      why = dlerror();
      continue;
    }
    using Entry = const formsim::viz::GuiPlugin* (*)();
    auto entry =
        reinterpret_cast<Entry>(dlsym(h, formsim::viz::kGuiPluginEntry));
    if (entry != nullptr) return *entry();
    why = p.string() + " has no " + formsim::viz::kGuiPluginEntry;
  }
  throw formsim::InputError("--gui: cannot load the GUI module (tried " +
                            tried + (why.empty() ? "" : "; " + why) + ")");
}

}  // namespace

int main(int argc, char** argv) {
  const double pre_main_cpu_s = processCpuSeconds();
  const auto main0 = std::chrono::steady_clock::now();
  installStopHandlers();
  return formsim::app::runMain("formsim", [&]() -> int {
    TCLAP::CmdLine cmd(
        std::string("formsim: leader-follower formation simulator for "
                    "TurtleBot3 Burgers. Runs the scenario in CONFIG.ini "
                    "headless and writes metrics.csv, trajectories.csv, "
                    "summary.json and plots into --out.") +
            kExitCodes,
        ' ', FORMSIM_VERSION);
    TCLAP::UnlabeledValueArg<std::string> config("config", "Scenario .ini file",
                                                 false, "", "CONFIG.ini", cmd);
    TCLAP::ValueArg<std::string> out("o", "out", "Output directory", false,
                                     "out", "DIR", cmd);
    // Read as text and parsed whole (TCLAP's own reading takes "" as 0).
    TCLAP::ValueArg<std::string> seed(
        "", "seed", "Master seed (overrides [scenario] seed): an integer",
        false, "", "N", cmd);
    TCLAP::MultiArg<std::string> set("", "set",
                                     "Override a config value (repeatable)",
                                     false, "SECTION.KEY=VALUE", cmd);
    TCLAP::SwitchArg quiet("q", "quiet", "No progress line", cmd);
    TCLAP::SwitchArg profile(
        "", "profile",
        "Print where the time went on stderr: start-up phases (CPU before "
        "main, config, set-up, first tick), the simulation, each output in "
        "the loop and after it",
        cmd);
    TCLAP::ValueArg<std::string> write_ref(
        "", "write-reference",
        "Write the reference config (every key, unit, default) and exit", false,
        "", "FILE", cmd);
    TCLAP::ValueArg<std::string> describe_world(
        "", "describe-world",
        "Load a world .ini, print its bounds, resolution, cells (occupied, "
        "unknown, free), wall boxes and load time as JSON, and exit",
        false, "", "WORLD.ini", cmd);
    TCLAP::SwitchArg gui("", "gui",
                         "Show the run in a live 3-D window (docs/gui.md); "
                         "needs an X display",
                         cmd);
    TCLAP::ValueArg<double> speed(
        "", "speed",
        "With --gui: sim seconds per wall second (default 1, real time; 0: "
        "as fast as possible; 0 by default with --gui-snapshot)",
        false, 1.0, "X", cmd);
    TCLAP::MultiArg<std::string> snapshot(
        "", "gui-snapshot",
        "Write a PNG of the view (top-down) at sim time T, and FILE.json "
        "with its camera (repeatable; implies --gui; the run continues to "
        "its end, then the window closes)",
        false, "FILE@T", cmd);
    cmd.setExceptionHandling(false);
    cmd.parse(argc, argv);

    if (write_ref.isSet()) {
      std::ostringstream os;
      formsim::run::writeReferenceConfig(os);
      if (write_ref.getValue() == "-") {
        std::cout << os.str();
      } else {
        formsim::writeNamedFile("--write-reference", write_ref.getValue(),
                                os.str());
      }
      return 0;
    }
    if (describe_world.isSet()) return describeWorld(describe_world.getValue());
    if (config.getValue().empty())
      throw formsim::InputError(
          "command line: missing CONFIG.ini (see formsim --help)");

    formsim::viz::LiveOptions live_opt;
    const bool show = gui.getValue() || snapshot.isSet();
    for (const auto& q : snapshot.getValue())
      live_opt.snapshots.push_back(
          formsim::viz::parseSnapshot(q, "--gui-snapshot"));
    if (speed.isSet() && !show)
      throw formsim::InputError("--speed", "", "",
                                std::to_string(speed.getValue()),
                                "--speed only with --gui");
    if (!(speed.getValue() >= 0.0) || !std::isfinite(speed.getValue()))
      throw formsim::InputError("--speed", "", "",
                                std::to_string(speed.getValue()),
                                "a finite speed >= 0 (0: as fast as possible)");
    live_opt.speed =
        speed.isSet() ? speed.getValue() : (snapshot.isSet() ? 0.0 : 1.0);
    live_opt.stop = &g_signal;

    std::int64_t seed_value = 0;
    if (seed.isSet()) {
      const std::string& t = seed.getValue();
      const auto [end, ec] =
          std::from_chars(t.data(), t.data() + t.size(), seed_value);
      if (t.empty() || ec != std::errc() || end != t.data() + t.size())
        throw formsim::InputError("--seed", "", "", t,
                                  "an integer from 0 to 9223372036854775807");
    }
    formsim::run::Profile prof;
    const auto config0 = std::chrono::steady_clock::now();
    const auto cfg =
        formsim::run::loadRunConfig(config.getValue(), set.getValue(),
                                    seed.isSet() ? &seed_value : nullptr);
    prof.config_s = std::chrono::duration<double>(
                        std::chrono::steady_clock::now() - config0)
                        .count();
    formsim::run::RunOptions opt;
    opt.out_dir = out.getValue();
    opt.quiet = quiet.getValue();
    opt.progress = true;
    opt.stop = &g_signal;
    if (profile.getValue()) opt.profile = &prof;
    // The GUI only when asked for: headless runs create no window object
    // and add no observer.
    const formsim::viz::GuiPlugin* gui_api = show ? &loadGui() : nullptr;
    std::unique_ptr<formsim::sim::Observer> live;
    if (gui_api) {
      gui_api->require_display("--gui");
      opt.observe = [&](const formsim::sim::Simulation& simu) {
        live = gui_api->make_live_view(simu, cfg.scenario, live_opt);
        return live.get();
      };
    }
    const auto r = formsim::run::runScenario(cfg, opt);
    if (live) gui_api->finish(*live, r);
    if (profile.getValue())
      printProfile(pre_main_cpu_s, prof,
                   std::chrono::duration<double>(
                       std::chrono::steady_clock::now() - main0)
                       .count());
    // The exit code says what summary.json says: a signal after the
    // summary was written (the run's files all complete) is not an
    // interruption.
    if (r.interrupted && g_signal != 0) {
      std::fprintf(stderr,
                   "formsim: interrupted (%s) at t = %.2f s; outputs written "
                   "up to there in %s/\n",
                   strsignal(g_signal), r.sim_time_s, opt.out_dir.c_str());
      return 128 + g_signal;
    }
    if (!r.stopped.empty()) {
      std::fprintf(stderr,
                   "formsim: error: %s; outputs written up to t = %.2f s in "
                   "%s/\n",
                   r.stopped.c_str(), r.sim_time_s, opt.out_dir.c_str());
      return kExitNonFinite;
    }

    const auto checks =
        formsim::run::evaluateChecks(cfg.checks, cfg.scenario, r);
    bool checks_ok = true;
    for (const auto& c : checks)
      if (!c.passed) {
        checks_ok = false;
        std::fprintf(stderr, "formsim: check failed: %s: %s\n", c.name.c_str(),
                     c.reason.c_str());
      }
    if (!opt.quiet) {
      std::printf("formsim: %s: %.1f s simulated in %.3f s (%.0fx real time)\n",
                  cfg.scenario.scenario.name.c_str(), r.sim_time_s,
                  r.wall_time_s, r.real_time_factor);
      const auto& L = r.leader;
      for (const auto* lp : r.leaders())
        if (lp->driver == formsim::nav::kReactiveNavDriver)
          std::printf(
              "  %-12s %zu of %zu waypoints reached (%zu by ground truth)%s%s, "
              "%.2f m driven\n",
              lp->name.c_str(), lp->waypoints_reached, lp->waypoints_total,
              lp->waypoints_reached_truth,
              lp->waypoints_skipped
                  ? (", " + std::to_string(lp->waypoints_skipped) + " skipped")
                        .c_str()
                  : "",
              lp->navigation_failed
                  ? (", navigation failed: " + lp->navigation_failure).c_str()
                  : "",
              lp->path_length_m);
      if (r.collisions_modelled) {
        std::string in = "leader in " + std::to_string(L.collisions);
        for (const auto& e : r.extra_leaders)
          in += ", " + e.name + " in " + std::to_string(e.collisions);
        std::printf("  collisions   %zu (%s)\n", r.collisions, in.c_str());
      } else
        std::printf("  collisions   not modelled (backend = %s)\n",
                    cfg.scenario.scenario.backend.c_str());
      // The filters, and any robot whose localization was lost (the rest
      // are in summary.json).
      for (const auto& l : r.localization)
        if (l.method == "pf" || l.lost > 0)
          std::printf(
              "  %-12s localization %s: rms %.4f m, max %.4f m, lost %zu "
              "times\n",
              l.robot.c_str(), l.method.c_str(), l.rms_m, l.max_m, l.lost);
      for (const auto& f : r.followers) {
        if (f.settle_time_s)
          std::printf(
              "  %-12s settled (< %.3g m) at %7.2f s, rms %.4f m, "
              "final %.4f m\n",
              f.name.c_str(), f.settle_threshold_m, *f.settle_time_s,
              f.rms_error_m, f.final_error_m);
        else
          std::printf(
              "  %-12s not settled (< %.3g m), rms %.4f m, final "
              "%.4f m\n",
              f.name.c_str(), f.settle_threshold_m, f.rms_error_m,
              f.final_error_m);
      }
      std::printf(
          "outputs in %s/ (summary.json, metrics.csv, "
          "trajectories.csv, *.png, run.rawlog, maps)\n",
          opt.out_dir.c_str());
      if (!checks.empty())
        std::printf("checks: %s\n", checks_ok ? "all passed" : "FAILED");
    }
    return checks_ok ? 0 : formsim::run::kExitCheckFailed;
  });
}
