// formsim run: a whole run from a config: assemble it, simulate, write.
//
// The layer between the simulator and what runs scenarios (the formsim app,
// formsim-sweep, benchmarks): it loads and validates everything a run needs
// before anything is written, then runs the scenario with every output of
// io's table that the [output] flags turn on.
#pragma once

#include <csignal>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/io/output.h"
#include "formsim/io/summary.h"
#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"

namespace formsim::run {

/// [checks]: what a run must show to count as a success (exit code 0 of
/// formsim; kExitCheckFailed otherwise). Evaluated after the run on its
/// sim::Result; summary.json lists each check with its outcome.
struct ChecksParams {
  /// driver = reactive_nav: the navigation finished without failing.
  bool navigation = true;
  /// At most this many collisions (backend = ode); -1: any number.
  std::int64_t max_collisions = -1;
  /// Every follower settled (error below [metrics] settle_threshold_m).
  bool followers_settle = false;
  /// driver = reactive_nav: at most this many waypoints skipped; -1: any.
  std::int64_t max_waypoints_skipped = -1;
  /// No robot's localization was lost (LocalizationEvent).
  bool localization = false;
  void visit(params::Visitor& v);
};

/// formsim's exit code when the run completed but a [checks] item failed.
inline constexpr int kExitCheckFailed = 4;

/// Everything a run needs, loaded and validated before anything is written.
struct RunConfig {
  sim::Scenario scenario;
  io::OutputParams output;
  ChecksParams checks;
};

/// Every enabled check of `c` on the result of a run (the navigation checks
/// only for driver = reactive_nav), in key order.
std::vector<io::CheckOutcome> evaluateChecks(const ChecksParams& c,
                                             const sim::Scenario& sc,
                                             const sim::Result& r);

/// The sections a run reads: the scenario's and [output].
std::vector<std::string> runSections();

/// Loads `path`, applies `overrides` ("SECTION.KEY=VALUE") and, if given,
/// the seed; checks that no unknown section or key remains.
/// Throws InputError on any problem.
RunConfig loadRunConfig(const std::string& path,
                        const std::vector<std::string>& overrides,
                        const std::int64_t* seed_override);

/// Writes config/reference.ini: every section and key with unit, default and
/// doc. The result is itself a valid scenario.
void writeReferenceConfig(std::ostream& os);

/// Where a run's time went, phase by phase (formsim --profile). Wall-clock
/// seconds (steady_clock) unless a name says CPU.
struct Profile {
  /// Loading and validating the config (loadRunConfig; the caller times it).
  double config_s = 0.0;
  /// Building the simulation: world, physics bodies, robots, navigator.
  double setup_s = 0.0;
  /// The output directory cleaned and the writers made.
  double outputs_setup_s = 0.0;
  /// From the start of Simulation::run() to the end of the first tick.
  double first_tick_s = 0.0;
  /// The whole simulation loop (Result::wall_time_s), observers included.
  double simulation_s = 0.0;
  /// Per output (io's table name): time in its observer during the loop
  /// (on the outputs' thread), and time to write its files after it (the
  /// plots: the wait for their drawing threads).
  struct Output {
    std::string name;
    double observe_s = 0.0, finish_s = 0.0;
  };
  std::vector<Output> outputs;
  /// Waiting, after the loop, for the outputs' thread to replay the last
  /// ticks to them.
  double drain_s = 0.0;
  /// Writing the outputs after the loop (all of them, as they ran; the
  /// plots are drawn alongside the others).
  double finish_s = 0.0;
  double summary_s = 0.0;
  /// The plots: each figure's (or all the GIF frames') drawing and
  /// encoding, in thread CPU seconds (the pages run on up to 4 threads).
  io::PlotCpu plot_cpu;
};

struct RunOptions {
  std::string out_dir = "out";
  bool quiet = false;     ///< no progress line
  bool progress = false;  ///< progress line on stderr (when it is a TTY)
  /// The simulation stops after the tick during which *stop becomes
  /// non-zero (a signal handler's flag); the outputs are then written for
  /// what was simulated. Null: never.
  const volatile std::sig_atomic_t* stop = nullptr;
  /// Filled with the phases' times if set (it times each observer's ticks,
  /// which costs two clock reads per output per tick).
  Profile* profile = nullptr;
  /// Called once the simulation is built, before the output directory is
  /// touched (an exception leaves nothing written); the observer it returns
  /// (null: none) is told about every tick (formsim --gui).
  std::function<sim::Observer*(const sim::Simulation&)> observe;
};

/// Runs the scenario and writes every enabled output into out_dir (created
/// if needed; formsim's own files of an earlier run removed first).
/// summary.json is written last, atomically: its presence means the outputs
/// are complete for the sim time it gives; Result::stopped says if the run
/// ended before its duration (interrupted, non-finite state). Throws
/// OutputError if an output cannot be written. Returns the result.
sim::Result runScenario(const RunConfig& cfg, const RunOptions& opt);

}  // namespace formsim::run
