// formsim sweep: executing a study's runs, resumably.
//
// Each run writes into OUT/runs/<id>/: summary.json (io::runScenario, with
// the per-run outputs the study leaves on) and, last, result.json: the
// run's key and figures, written to a temporary name and renamed, so its
// presence means the run finished. On restart a run whose result.json
// exists and holds the same key is skipped. A result.json is read as
// untrusted input (see loadFinished).
//
// Runs execute in child processes (fork), never in threads of one process:
// Debian's ODE is built with fake threading primitives (two ODE simulations
// in two threads abort in WaitWakeup(), tried), and the odometry noise
// reseeds and draws from MRPT's global CRandomGenerator, documented for
// single-thread use (thread_local in MRPT 2.5.8, but not by contract). A
// process per run also isolates crashes.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "formsim/sim/simulation.h"
#include "formsim/sweep/study.h"

namespace formsim::sweep {

/// The most runs at a time (--jobs): each is a process of its own.
inline constexpr std::size_t kMaxJobs = 256;

/// The largest result.json read or written: a run record holds about 800
/// bytes per follower, so a scenario's most robots (sim::kMaxRobots) fit.
inline constexpr std::uintmax_t kMaxRunFileBytes = 16ull << 20;

/// A follower's figures in a run: the simulator's own record (serialised
/// as in summary.json).
using FollowerFigures = sim::FollowerResult;

/// What one finished run leaves in result.json.
struct RunRecord {
  std::string id, key;
  std::int64_t seed = 0;
  std::uint64_t collisions = 0;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;  ///< not in the CSV: it differs run to run
  std::vector<FollowerFigures> followers;
};

std::string recordToJson(const RunRecord& r);
/// Throws std::runtime_error naming `source` if `text` is not a record.
RunRecord recordFromJson(const std::string& text, const std::string& source);

/// OUT/runs/<id>
std::string runDir(const std::string& out_dir, const Run& run);

/// The record of a finished run, or nullopt if it has not finished (no
/// result.json, or a record of another key: then it is run again).
/// Anything else named result.json is a bad run file: InputError naming it
/// (one line) if it is not a regular file (a symbolic link to one is
/// followed; to a device, a FIFO or nothing it is not), is larger than
/// kMaxRunFileBytes, cannot be read or is not a run record. It is opened
/// without blocking, so a FIFO put in its place cannot hang the sweep.
std::optional<RunRecord> loadFinished(const std::string& out_dir,
                                      const Run& run);

/// Writes OUT/runs/<id>/result.json atomically (temporary file + rename);
/// a record larger than kMaxRunFileBytes is not written (runtime_error).
void saveRecord(const std::string& out_dir, const RunRecord& r);

/// Runs one run in this process and saves its record.
RunRecord executeRun(const Study& st, const Run& run,
                     const std::string& out_dir);

struct ExecOptions {
  std::size_t jobs = 1;  ///< taken as 1 to kMaxJobs
  bool fork = true;      ///< false: run in this process, one after the other
  /// Progress lines (one per finished run); none if empty.
  std::function<void(const std::string&)> log;
};

struct ExecStats {
  std::size_t skipped = 0;  ///< already finished before
  std::size_t ran = 0;
  std::size_t failed = 0;
  bool input_error = false;  ///< a run failed on bad input: stopped early
};

/// Thrown when SIGINT/SIGTERM/SIGHUP stopped the runs (children killed and
/// reaped; finished runs are kept). `signal` is the one received; the app
/// exits 128 + signal (130, 143, 129).
struct Interrupted : std::runtime_error {
  explicit Interrupted(int sig = 2)
      : std::runtime_error("interrupted"), signal(sig) {}
  int signal;
};

/// Executes the runs `which` (indices into st.runs) that have not finished,
/// up to opt.jobs at a time; records[i] is set for every finished one
/// (records has st.runs.size() entries). Every result.json of `which` is
/// read first: a bad one throws InputError (loadFinished) before any run.
ExecStats executeRuns(const Study& st, const std::vector<std::size_t>& which,
                      const std::string& out_dir, const ExecOptions& opt,
                      std::vector<std::optional<RunRecord>>& records);

/// "key=value key=value seed=N" for messages.
std::string describeRun(const Study& st, const Run& run);

}  // namespace formsim::sweep
