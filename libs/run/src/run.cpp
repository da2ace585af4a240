#include "formsim/run/run.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <ostream>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/io/summary.h"
#include "formsim/nav/reactive_leader.h"
#include "formsim/nav/trajectory.h"
#include "observer_thread.h"

namespace fs = std::filesystem;

namespace formsim::run {

std::vector<std::string> runSections() {
  std::vector<std::string> s = sim::scenarioSections();
  s.push_back("output");
  s.push_back("plots");
  s.push_back("checks");
  return s;
}

void ChecksParams::visit(params::Visitor& v) {
  v.flag("navigation", navigation,
         "driver = reactive_nav: fail the run (exit code 4) if the "
         "navigation failed, did not finish within duration_s, or ground "
         "truth shows a waypoint not reached (the robot never truly came "
         "within nav_tolerance_m + [metrics] waypoint_margin_m of it, "
         "whatever the navigator believed)");
  v.integer("max_collisions", max_collisions, "-",
            "fail the run (exit code 4) with more collisions than this "
            "(backend = ode); -1: no limit",
            params::Range::atLeast(-1));
  v.flag("followers_settle", followers_settle,
         "fail the run (exit code 4) if a follower never settled below "
         "[metrics] settle_threshold_m");
  v.integer("max_waypoints_skipped", max_waypoints_skipped, "-",
            "driver = reactive_nav: fail the run (exit code 4) if more "
            "waypoints than this were skipped; -1: no limit",
            params::Range::atLeast(-1));
  v.flag("localization", localization,
         "fail the run (exit code 4) if a robot's localization was lost "
         "([localization] lost_error_m, lost_spread_m)");
}

namespace {
/// "waypoint 2 never within 0.35 m (closest 1.33 m), ..." for the waypoints
/// the navigator reported reached but the robot never truly came within
/// waypoint_truth_tolerance_m of, or "" (skipped ones are [checks]
/// max_waypoints_skipped's).
std::string notTrulyReached(const sim::LeaderResult& l) {
  const double tolerance_m = l.waypoint_truth_tolerance_m;
  std::string s;
  for (std::size_t w = 0; w < l.waypoint_closest_m.size(); ++w) {
    const double d = l.waypoint_closest_m[w];
    bool believed = false;  // the navigator said it reached it
    for (const auto& e : l.events)
      believed = believed || (e.type == nav::NavEvent::Type::waypoint_reached &&
                              e.waypoint == static_cast<int>(w));
    if (d <= tolerance_m || !believed) continue;
    s += (s.empty() ? "" : ", ") + std::string("waypoint ") +
         std::to_string(w) + " never within " +
         config::formatReal(tolerance_m) + " m (closest " +
         config::formatReal(std::round(d * 1000) / 1000) + " m)";
  }
  return s;
}
}  // namespace

std::vector<io::CheckOutcome> evaluateChecks(const ChecksParams& c,
                                             const sim::Scenario& sc,
                                             const sim::Result& r) {
  std::vector<io::CheckOutcome> out;
  // Every navigating leader ([leader], then the extra leaders); named when
  // there are several.
  const std::vector<const sim::LeaderResult*> leaders = r.leaders();
  const auto who = [&](const sim::LeaderResult& l) {
    return r.extra_leaders.empty() ? std::string() : l.name + ": ";
  };
  for (const sim::LeaderResult* lp : leaders) {
    const sim::LeaderResult& l = *lp;
    if (!c.navigation || l.driver != nav::kReactiveNavDriver) continue;
    const std::string reached =
        std::to_string(l.waypoints_reached) + " of " +
        std::to_string(l.waypoints_total) + " waypoints reached (" +
        std::to_string(l.waypoints_reached_truth) + " by ground truth)";
    const std::string missed = notTrulyReached(l);
    io::CheckOutcome o{"navigation", true,
                       who(l) + "navigation finished, " + reached};
    if (l.navigation_failed) {
      o.passed = false;
      o.reason = who(l) + "navigation failed: " + l.navigation_failure + " (" +
                 reached + ")";
    } else if (!l.navigation_finished) {
      o.passed = false;
      o.reason = who(l) + "navigation not finished at t = " +
                 config::formatReal(r.sim_time_s) + " s (" + reached + ")";
    } else if (!missed.empty()) {
      o.passed = false;
      o.reason = who(l) + "navigation finished, " + reached +
                 "; ground truth: " + missed;
    }
    out.push_back(o);
  }
  if (c.max_collisions >= 0) {
    const bool ok = r.collisions <= static_cast<std::size_t>(c.max_collisions);
    out.push_back({"max_collisions", ok,
                   std::to_string(r.collisions) + " collisions (" +
                       (ok ? "at most " : "more than ") +
                       std::to_string(c.max_collisions) + ")" +
                       (r.collisions_modelled ? ""
                                              : "; collisions are not "
                                                "modelled by this backend")});
  }
  if (c.followers_settle) {
    std::string never;
    for (const auto& f : r.followers)
      if (!f.settle_time_s) never += (never.empty() ? "" : ", ") + f.name;
    const double thr = sc.metrics.settle_threshold_m;
    out.push_back(
        {"followers_settle", never.empty(),
         never.empty()
             ? "every follower settled below " + config::formatReal(thr) + " m"
             : "never settled below " + config::formatReal(thr) +
                   " m: " + never});
  }
  for (const sim::LeaderResult* lp : leaders) {
    const sim::LeaderResult& l = *lp;
    if (c.max_waypoints_skipped < 0 || l.driver != nav::kReactiveNavDriver)
      continue;
    const bool ok = l.waypoints_skipped <=
                    static_cast<std::size_t>(c.max_waypoints_skipped);
    out.push_back({"max_waypoints_skipped", ok,
                   who(l) + std::to_string(l.waypoints_skipped) +
                       " waypoints skipped (" +
                       (ok ? "at most " : "more than ") +
                       std::to_string(c.max_waypoints_skipped) + ")"});
  }
  if (c.localization) {
    std::string lost;
    for (const auto& lr : r.localization)
      if (lr.lost > 0)
        lost += (lost.empty() ? "" : ", ") + lr.robot + " (" +
                std::to_string(lr.lost) + "x, " +
                config::formatReal(std::round(lr.lost_time_s * 100) / 100) +
                " s)";
    out.push_back({"localization", lost.empty(),
                   lost.empty() ? "no robot's localization was lost"
                                : "localization lost: " + lost});
  }
  return out;
}

namespace {
/// [plots] formats checked, and the gnuplot renderer's key (gone) named.
void checkPlotsSection(config::IniDocument& doc, const io::PlotParams& p) {
  if (const auto old = doc.take("plots", "renderer"))
    throw InputError(doc.originOf("plots", "renderer"), "plots", "renderer",
                     *old,
                     "no such key (the gnuplot renderer was removed): the "
                     "figures are drawn by cairo, [plots] formats = png pdf "
                     "svg picks their files, and trajectories.csv and "
                     "metrics.csv hold their data for other tools");
  const std::string problem = io::plotFormatsProblem(p);
  std::string given;
  for (const auto& f : p.formats) given += (given.empty() ? "" : " ") + f;
  if (!problem.empty())
    throw InputError(doc.originOf("plots", "formats"), "plots", "formats",
                     given, problem);
}
}  // namespace

RunConfig loadRunConfig(const std::string& path,
                        const std::vector<std::string>& overrides,
                        const std::int64_t* seed_override) {
  auto doc = config::IniDocument::fromFile(path);
  // The file's own followers, before any --set: an override may drop some
  // (their sections are then checked but not run, see loadScenario).
  struct FileFollowers {
    std::vector<std::string> names;
    void visit(params::Visitor& v) { v.textList("followers", names, ""); }
  } file_followers;
  if (doc.hasSection("scenario")) {
    config::IniLoader peek(doc, "scenario");
    file_followers.visit(peek);
  }
  for (const auto& o : overrides) doc.applyOverride(o);
  RunConfig cfg;
  // "run" is no follower name either: its <robot>.rawlog would be the
  // combined run.rawlog.
  cfg.scenario = sim::loadScenario(doc, {"output", "plots", "checks", "run"},
                                   file_followers.names);
  config::load(doc, "output", cfg.output);
  config::load(doc, "plots", cfg.output.plot);
  checkPlotsSection(doc, cfg.output.plot);
  config::load(doc, "checks", cfg.checks);
  // Rates sampled on the control clock: at most the control rate.
  const double control = cfg.scenario.scenario.control_rate_hz;
  for (const auto& [key, rate] :
       {std::pair<const char*, double>{"rawlog_rate_hz",
                                       cfg.output.rawlog_rate_hz},
        {"map_scan_rate_hz", cfg.output.maps.scan_rate_hz}})
    if (rate > control)
      throw InputError(doc.originOf("output", key), "output", key,
                       config::formatReal(rate),
                       "at most [scenario] control_rate_hz = " +
                           config::formatReal(control) +
                           " Hz (it is sampled on the control clock)");
  std::vector<std::string> known = runSections();
  for (const auto& f : cfg.scenario.followers) known.push_back(f.name);
  for (const auto& f : cfg.scenario.dropped_followers) known.push_back(f);
  for (const auto& e : cfg.scenario.extra_leaders) known.push_back(e.name);
  for (const auto& sh : cfg.scenario.shapes) known.push_back(sh.name);
  doc.checkAllConsumed(known);
  if (seed_override) {
    if (*seed_override < 0)
      throw InputError("--seed", "", "", std::to_string(*seed_override),
                       "a seed >= 0");
    cfg.scenario.scenario.seed = *seed_override;
  }
  return cfg;
}

void writeReferenceConfig(std::ostream& os) {
  config::IniWriter w(os);
  w.comment(
      "formsim reference configuration: every section and key, with its\n"
      "unit, [default] and what it does. Generated by\n"
      "  formsim --write-reference config/reference.ini\n"
      "Do not edit: change the Params structs in the code instead.\n"
      "This file is itself a valid scenario (one follower behind a\n"
      "leader on the rounded trajectory).");
  sim::writeScenarioReference(w);
  io::OutputParams out;
  w.section("output", "What the run writes into --out DIR.");
  out.visit(w);
  w.section("plots", "How the figures look (with [output] plots).");
  out.plot.visit(w);
  ChecksParams checks;
  w.section("checks",
            "What the run must show to succeed: formsim exits with code 4\n"
            "(summary.json \"checks\" says which failed and why) when the\n"
            "run completed but a check failed.");
  checks.visit(w);
}

namespace {
void progressLine(double t, double duration) {
  std::fprintf(stderr, "\r[formsim] t = %8.2f / %.2f s (%3.0f %%)", t, duration,
               duration > 0 ? 100.0 * t / duration : 100.0);
  std::fflush(stderr);
}

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// An observer that times the one it forwards to (--profile).
class TimedObserver final : public sim::Observer {
 public:
  TimedObserver(sim::Observer* o, double* seconds) : o_(o), s_(seconds) {}
  void onTick(const sim::TickView& tick) override {
    const auto t0 = Clock::now();
    o_->onTick(tick);
    *s_ += since(t0);
  }

 private:
  sim::Observer* o_;
  double* s_;
};
}  // namespace

sim::Result runScenario(const RunConfig& cfg, const RunOptions& opt) {
  Profile* prof = opt.profile;
  auto t0 = Clock::now();
  // Build everything first (this loads the world: a bad world file must
  // fail before anything is written).
  sim::Simulation simu(cfg.scenario);
  if (prof) prof->setup_s = since(t0);
  t0 = Clock::now();
  // The live view (formsim --gui) observes the simulation thread itself
  // (it paces the run); the outputs observe through their own thread.
  if (opt.observe)
    if (sim::Observer* o = opt.observe(simu)) simu.addObserver(o);
  const fs::path dir(opt.out_dir);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError("--out", "", "", opt.out_dir,
                     "a directory (a file of that name exists)");
  fs::create_directories(dir, ec);
  if (ec)
    throw InputError("--out", "", "", opt.out_dir,
                     "a directory that can be created (" + ec.message() + ")");
  // One run per directory, for the whole run (released on return or exit).
  const DirectoryLock lock(dir.string());
  // No file of an earlier run stays beside this run's; only what formsim
  // recorded as its own is removed, and a user's file with an output's
  // name (or an input of this run there) is an error.
  std::vector<std::string> inputs{cfg.scenario.source};
  if (!cfg.scenario.world_path.empty())
    inputs.push_back(cfg.scenario.world_path);
  io::prepareOutputDir(dir.string(), simu.robotNames(), inputs);

  io::OutputContext ctx;
  ctx.out_dir = dir.string();
  ctx.scenario = &cfg.scenario;
  ctx.output = &cfg.output;
  ctx.robot_names = simu.robotNames();
  ctx.world = simu.world();
  ctx.quiet = opt.quiet;
  if (prof) {
    prof->plot_cpu.clear();
    ctx.plot_cpu = &prof->plot_cpu;
  }
  std::vector<std::unique_ptr<io::OutputWriter>> writers;
  std::vector<std::unique_ptr<TimedObserver>> timers;
  std::vector<sim::Observer*> observers;  // on the outputs' thread
  if (prof) {
    prof->outputs.clear();
    prof->outputs.reserve(io::outputWriters().size());
  }
  for (const io::OutputSpec& spec : io::outputWriters()) {
    if (!spec.enabled(cfg.output, cfg.scenario)) continue;
    writers.push_back(spec.make(ctx));
    sim::Observer* o = writers.back()->observer();
    if (prof) {
      prof->outputs.push_back({spec.name});
      if (o) {
        timers.push_back(std::make_unique<TimedObserver>(
            o, &prof->outputs.back().observe_s));
        o = timers.back().get();
      }
    }
    if (!o) continue;
    if (writers.back()->observesSimulationThread())
      simu.addObserver(o);
    else
      observers.push_back(o);
  }
  // The outputs observe the ticks on a thread of their own (declared after
  // the writers: it stops before they go).
  std::unique_ptr<detail::ObserverThread> feed;
  if (!observers.empty()) {
    feed = std::make_unique<detail::ObserverThread>(std::move(observers));
    simu.addObserver(feed.get());
  }
  const bool show = opt.progress && !opt.quiet && isatty(STDERR_FILENO);
  // The progress callback runs at the end of tick 0 (and every 1 %): it
  // also marks the first tick for the profile.
  Clock::time_point run0;
  bool first = true;
  if (show || prof)
    simu.setProgress([&](double t, double duration) {
      if (prof && first) prof->first_tick_s = since(run0);
      first = false;
      if (show) progressLine(t, duration);
    });
  simu.setStopFlag(opt.stop);
  if (prof) prof->outputs_setup_s = since(t0);

  // MRPT's navigation events stream to stderr as they happen.
  nav::streamEventsTo(opt.quiet ? nullptr : stderr);
  run0 = Clock::now();
  sim::Result r = simu.run();
  nav::streamEventsTo(nullptr);
  if (prof) prof->simulation_s = r.wall_time_s;
  // The writers that observed the simulation thread have all they need:
  // those working in the background (the plots) start now, beside the
  // outputs' thread catching up. On any failure from here on, the writers
  // go (waiting for their background work) while the result they read is
  // still there.
  const auto dropWriters = [&writers] { writers.clear(); };
  try {
    for (auto& w : writers)
      if (w->observesSimulationThread()) w->start(r);
    t0 = Clock::now();
    if (feed) feed->drain();
  } catch (...) {
    dropWriters();
    throw;
  }
  if (prof) prof->drain_s = since(t0);
  // A signal after the last tick still marks the run (its exit code says
  // interrupted), before the outputs and again before the summary.
  const auto markSignal = [&opt, &r] {
    if (opt.stop && *opt.stop && !r.interrupted) {
      r.interrupted = true;
      if (r.stopped.empty()) r.stopped = "interrupted";
    }
  };
  markSignal();
  if (show) std::fprintf(stderr, "\n");
  // What was simulated is written, whether the run reached its end or not
  // (r.stopped); summary.json last.
  // The writers that work in the background (the plots' drawing threads)
  // start first, then each finishes in the table's order.
  t0 = Clock::now();
  try {
    for (auto& w : writers)
      if (!w->observesSimulationThread()) w->start(r);
    for (std::size_t i = 0; i < writers.size(); ++i) {
      const auto tw = Clock::now();
      writers[i]->finish(r);
      if (prof) prof->outputs[i].finish_s = since(tw);
    }
  } catch (...) {
    dropWriters();
    throw;
  }
  if (prof) prof->finish_s = since(t0);
  // A signal while the outputs were written: the summary and the exit
  // code then agree.
  markSignal();
  t0 = Clock::now();
  io::writeSummary((dir / "summary.json").string(), cfg.scenario, r,
                   evaluateChecks(cfg.checks, cfg.scenario, r));
  if (prof) prof->summary_s = since(t0);
  return r;
}

}  // namespace formsim::run
