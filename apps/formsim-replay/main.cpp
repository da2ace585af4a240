// formsim-replay: the 3-D view of formsim --gui over a finished run.
//
//   formsim-replay OUTDIR [--config FILE] [--speed X] [--start T]
//                  [--gui-snapshot FILE@T]...
//
// Reads OUTDIR's trajectories.csv, metrics.csv and run.rawlog; the world,
// footprint and slot offsets from the run's config (summary.json names it;
// --config overrides). No simulation is run. Exit codes: 0 success, 1
// failure (a snapshot that cannot be written), 2 bad input (command line,
// missing or malformed run files, no X display).
#include <tclap/CmdLine.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app_main.h"
#include "formsim/core/error.h"
#include "formsim/run/run.h"
#include "formsim/viz/live.h"
#include "formsim/viz/replay.h"

#ifndef FORMSIM_VERSION
#define FORMSIM_VERSION "0.0.0"
#endif

namespace fs = std::filesystem;

namespace {

/// The run's config: --config, or summary.json's "config" as given to
/// formsim (tried from here, then from OUTDIR and its parent).
std::string configOf(const fs::path& dir, const std::string& given,
                     std::int64_t& seed) {
  const fs::path summary = dir / "summary.json";
  std::ifstream in(summary);
  if (!in)
    throw formsim::InputError(summary.string(), "", "", "",
                              "a finished run's summary.json (is " +
                                  dir.string() +
                                  " a formsim --out directory?)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw formsim::InputError(summary.string(), "", "", "",
                              std::string("JSON (") + e.what() + ")");
  }
  if (!j.contains("config") || !j["config"].is_string() ||
      !j.contains("seed") || !j["seed"].is_number_integer())
    throw formsim::InputError(summary.string(), "", "config", "",
                              "\"config\" (a path) and \"seed\" (an integer)");
  seed = j["seed"].get<std::int64_t>();
  if (!given.empty()) return given;
  const fs::path c = j["config"].get<std::string>();
  for (const fs::path& p : {c, dir / c, dir.parent_path() / c})
    if (fs::is_regular_file(p)) return p.string();
  throw formsim::InputError(summary.string(), "", "config", c.string(),
                            "a config file found from here, from " +
                                dir.string() +
                                " or its parent; give it with --config");
}

}  // namespace

int main(int argc, char** argv) {
  return formsim::app::runMain("formsim-replay", [&]() -> int {
    TCLAP::CmdLine cmd(
        "formsim-replay: the live 3-D view (formsim --gui) over a finished "
        "run's files, with keys to play, pause, step and jump "
        "(docs/gui.md). Exit codes: 0 success; 1 failure; 2 bad input "
        "(command line, run files, no X display).",
        ' ', FORMSIM_VERSION);
    TCLAP::UnlabeledValueArg<std::string> dir(
        "outdir", "A run's --out directory", true, "", "OUTDIR", cmd);
    TCLAP::ValueArg<std::string> config(
        "", "config", "The run's config (default: summary.json's)", false, "",
        "FILE", cmd);
    TCLAP::ValueArg<double> speed("", "speed",
                                  "Sim seconds per wall second (default 1; "
                                  "0: every frame as fast as possible)",
                                  false, 1.0, "X", cmd);
    TCLAP::ValueArg<double> start("", "start", "Start at sim time T [s]", false,
                                  0.0, "T", cmd);
    TCLAP::MultiArg<std::string> snapshot(
        "", "gui-snapshot",
        "Write a PNG of the view (top-down) at sim time T and FILE.json with "
        "its camera, then exit (repeatable)",
        false, "FILE@T", cmd);
    cmd.setExceptionHandling(false);
    cmd.parse(argc, argv);

    formsim::viz::ReplayOptions opt;
    for (const auto& q : snapshot.getValue())
      opt.snapshots.push_back(formsim::viz::parseSnapshot(q, "--gui-snapshot"));
    if (!(speed.getValue() >= 0.0) || !std::isfinite(speed.getValue()))
      throw formsim::InputError("--speed", "", "",
                                std::to_string(speed.getValue()),
                                "a finite speed >= 0 (0: as fast as possible)");
    if (!(start.getValue() >= 0.0) || !std::isfinite(start.getValue()))
      throw formsim::InputError("--start", "", "",
                                std::to_string(start.getValue()),
                                "a finite time >= 0 [s]");
    opt.speed = speed.getValue();
    opt.start_s = start.getValue();
    const fs::path out(dir.getValue());
    std::int64_t seed = 0;
    const std::string cfg_path = configOf(out, config.getValue(), seed);
    const auto cfg = formsim::run::loadRunConfig(cfg_path, {}, &seed);
    formsim::viz::requireDisplay("formsim-replay");
    // Built, never run: the world as the run had it (clutter included) and
    // the robots' names.
    formsim::sim::Simulation simu(cfg.scenario);
    const auto names = simu.robotNames();
    const auto rec =
        formsim::viz::loadRecording(out.string(), cfg.scenario, names);
    opt.title = out.filename().empty() ? out.parent_path().filename().string()
                                       : out.filename().string();
    formsim::viz::replay(
        rec, formsim::viz::sceneInfo(cfg.scenario, names, simu.world()), opt);
    return 0;
  });
}
