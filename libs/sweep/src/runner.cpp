#include "formsim/sweep/runner.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/io/summary.h"
#include "formsim/run/run.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace formsim::sweep {

namespace {

/// JSON has no NaN or infinity: store them as strings.
nlohmann::ordered_json number(double v) {
  if (std::isfinite(v)) return v;
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

double toNumber(const json& j, const char* what) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const auto s = j.get<std::string>();
    if (s == "nan") return std::nan("");
    if (s == "inf") return HUGE_VAL;
    if (s == "-inf") return -HUGE_VAL;
  }
  throw std::runtime_error(std::string(what) + " is not a number");
}

/// The record in `text`; throws (std::exception) if it is none.
RunRecord parseRecord(const std::string& text) {
  RunRecord r;
  const json j = json::parse(text);
  r.id = j.at("id").get<std::string>();
  r.key = j.at("key").get<std::string>();
  r.seed = j.at("seed").get<std::int64_t>();
  r.collisions = j.at("collisions").get<std::uint64_t>();
  r.sim_time_s = toNumber(j.at("sim_time_s"), "sim_time_s");
  r.wall_time_s = toNumber(j.at("wall_time_s"), "wall_time_s");
  for (const auto& o : j.at("followers"))
    r.followers.push_back(io::followerFromJson(o));
  return r;
}

/// `why` for a one-line message: control characters as '?', at most 300
/// bytes.
std::string oneLine(const std::string& why) {
  std::string s = why.substr(0, 300);
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return why.size() > 300 ? s + "..." : s;
}

[[noreturn]] void badRunFile(const std::string& path, const std::string& why) {
  throw InputError(path, "", "", "",
                   "a run record: a regular file of at most " +
                       std::to_string(kMaxRunFileBytes >> 20) + " MiB (" +
                       std::to_string(kMaxRunFileBytes) +
                       " bytes) written by formsim-sweep (" + oneLine(why) +
                       "; remove it to run that run again)");
}

const char* fileKind(mode_t m) {
  if (S_ISDIR(m)) return "this is a directory";
  if (S_ISFIFO(m)) return "this is a FIFO";
  if (S_ISCHR(m) || S_ISBLK(m)) return "this is a device";
  if (S_ISSOCK(m)) return "this is a socket";
  return "this is not a regular file";
}

/// Why core's bounded read of a run file failed, in this file's words.
std::string whyBad(const BoundedFile& f) {
  using P = BoundedFile::Problem;
  switch (f.problem) {
    case P::cannot_stat:
      return std::string("a symbolic link that leads nowhere: ") +
             std::strerror(f.error);
    case P::not_regular:
      return fileKind(f.mode);
    case P::too_large:
      return f.grew ? "it grew past the limit while it was read"
                    : "this one has " + std::to_string(f.size) + " bytes";
    case P::cannot_open:
      return std::string("open: ") + std::strerror(f.error);
    case P::replaced:
      return f.error ? std::strerror(f.error) : fileKind(f.mode);
    case P::cannot_read:
      return std::string("read: ") + std::strerror(f.error);
    case P::none:
      break;
  }
  return {};
}

/// The bytes of the run file `path`, nullopt if there is none. A symbolic
/// link is followed: to a regular file it is one.
std::optional<std::string> readRunFile(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return std::nullopt;
    badRunFile(path, std::strerror(errno));
  }
  BoundedFile f = readBoundedFile(path, kMaxRunFileBytes);
  if (f.problem != BoundedFile::Problem::none) badRunFile(path, whyBad(f));
  return std::move(f.text);
}

}  // namespace

std::string recordToJson(const RunRecord& r) {
  nlohmann::ordered_json j;
  j["id"] = r.id;
  j["seed"] = r.seed;
  j["collisions"] = r.collisions;
  j["sim_time_s"] = number(r.sim_time_s);
  j["wall_time_s"] = number(r.wall_time_s);
  nlohmann::ordered_json fol = nlohmann::ordered_json::array();
  for (const auto& f : r.followers) fol.push_back(io::followerToJson(f));
  j["followers"] = fol;
  j["key"] = r.key;
  return j.dump(1) + "\n";
}

RunRecord recordFromJson(const std::string& text, const std::string& source) {
  try {
    return parseRecord(text);
  } catch (const std::exception& e) {
    throw std::runtime_error(source + ": not a run record (" + e.what() + ")");
  }
}

std::string runDir(const std::string& out_dir, const Run& run) {
  return (fs::path(out_dir) / "runs" / run.id).string();
}

std::optional<RunRecord> loadFinished(const std::string& out_dir,
                                      const Run& run) {
  const std::string path =
      (fs::path(runDir(out_dir, run)) / "result.json").string();
  const auto text = readRunFile(path);
  if (!text) return std::nullopt;
  RunRecord r;
  try {
    r = parseRecord(*text);
  } catch (const std::exception& e) {
    badRunFile(path, std::string("not a run record: ") + e.what());
  }
  if (r.key != run.key || r.id != run.id) return std::nullopt;
  return r;
}

void saveRecord(const std::string& out_dir, const RunRecord& r) {
  const fs::path dir = fs::path(out_dir) / "runs" / r.id;
  const fs::path final_path = dir / "result.json";
  const std::string text = recordToJson(r);
  // Never a file the sweep would not read back.
  if (text.size() > kMaxRunFileBytes)
    throw std::runtime_error(
        final_path.string() + ": a run record of " +
        std::to_string(text.size()) + " bytes, more than the " +
        std::to_string(kMaxRunFileBytes) + " a run file may have");
  fs::create_directories(dir);
  // A name of our own: another process (an MPI rank) may save the same run.
  formsim::writeFileAtomic(final_path.string(), text,
                           ".part." + std::to_string(::getpid()));
}

RunRecord executeRun(const Study& st, const Run& run,
                     const std::string& out_dir) {
  const auto cfg =
      run::loadRunConfig(st.base_path, st.cells[run.cell].overrides, &run.seed);
  run::RunOptions opt;
  opt.out_dir = runDir(out_dir, run);
  opt.quiet = true;
  opt.progress = false;
  const sim::Result res = run::runScenario(cfg, opt);
  // A run cut short (a non-finite state) is no result of the study.
  if (!res.stopped.empty())
    throw std::runtime_error(run.id + ": " + res.stopped);
  RunRecord r;
  r.id = run.id;
  r.key = run.key;
  r.seed = run.seed;
  r.collisions = res.collisions;
  r.sim_time_s = res.sim_time_s;
  r.wall_time_s = res.wall_time_s;
  r.followers = res.followers;
  saveRecord(out_dir, r);
  return r;
}

std::string describeRun(const Study& st, const Run& run) {
  std::string s;
  const Cell& c = st.cells[run.cell];
  for (std::size_t a = 0; a < st.grid.size(); ++a)
    s += st.grid[a].key + "=" + st.grid[a].values[c.level[a]] + " ";
  return s + "seed=" + std::to_string(run.seed);
}

namespace {

volatile sig_atomic_t g_stop = 0;  // the signal received, 0: none
// The first stop signal is kept (its code is the exit code); more change
// nothing.
extern "C" void onStopSignal(int sig) {
  if (g_stop == 0) g_stop = sig;
}

/// Installs the stop handlers for the scope (no SA_RESTART: waitpid must
/// return on a signal) and restores the old ones.
class StopSignals {
 public:
  StopSignals() {
    g_stop = 0;
    struct sigaction sa {};
    sa.sa_handler = onStopSignal;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &old_[i]);
  }
  ~StopSignals() {
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &old_[i], nullptr);
  }
  static void resetInChild() {
    for (int s : kSignals) signal(s, SIG_DFL);
  }

 private:
  static constexpr int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};
  struct sigaction old_[3];
};

std::string progressLine(const Study& st, const Run& run, const RunRecord& r,
                         std::size_t done, std::size_t total) {
  double sum2 = 0.0;
  for (const auto& f : r.followers) sum2 += f.rms_error_m * f.rms_error_m;
  const double rms =
      r.followers.empty() ? 0.0 : std::sqrt(sum2 / double(r.followers.size()));
  char buf[128];
  std::snprintf(buf, sizeof buf, ": rms %.4g m, %.2f s", rms, r.wall_time_s);
  return "[" + std::to_string(done) + "/" + std::to_string(total) + "] " +
         run.id + " " + describeRun(st, run) + buf;
}

/// The runs of `which` not finished yet; the finished ones' records are
/// set. A bad run file throws InputError (before any run).
std::vector<std::size_t> pendingRuns(
    const Study& st, const std::vector<std::size_t>& which,
    const std::string& out_dir, std::vector<std::optional<RunRecord>>& records,
    ExecStats& stats) {
  std::vector<std::size_t> pending;
  for (const auto i : which) {
    if (auto r = loadFinished(out_dir, st.runs[i])) {
      records[i] = std::move(r);
      ++stats.skipped;
    } else {
      pending.push_back(i);
    }
  }
  return pending;
}

}  // namespace

ExecStats executeRuns(const Study& st, const std::vector<std::size_t>& which,
                      const std::string& out_dir, const ExecOptions& opt,
                      std::vector<std::optional<RunRecord>>& records) {
  ExecStats stats;
  const std::vector<std::size_t> pending =
      pendingRuns(st, which, out_dir, records, stats);
  const std::size_t total = pending.size();
  const auto finished = [&](std::size_t i, RunRecord r) {
    ++stats.ran;
    if (opt.log)
      opt.log(progressLine(st, st.runs[i], r, stats.ran + stats.failed, total));
    records[i] = std::move(r);
  };
  const auto failed = [&](std::size_t i, const std::string& why) {
    ++stats.failed;
    std::cerr << "formsim-sweep: run " << st.runs[i].id << " ("
              << describeRun(st, st.runs[i]) << ") failed: " << why << "\n";
  };
  // A run's record once its process ended well. A bad result.json now is
  // bad input too: no more runs start (those running are reaped).
  const auto collect = [&](std::size_t i) {
    try {
      if (auto r = loadFinished(out_dir, st.runs[i]))
        finished(i, std::move(*r));
      else
        failed(i, "no result.json after the run");
    } catch (const InputError& e) {
      failed(i, e.what());
      stats.input_error = true;
    }
  };

  if (!opt.fork) {
    StopSignals guard;
    for (const auto i : pending) {
      if (g_stop) throw Interrupted(g_stop);
      try {
        finished(i, executeRun(st, st.runs[i], out_dir));
      } catch (const InputError& e) {
        failed(i, e.what());
        stats.input_error = true;
        break;
      } catch (const std::exception& e) {
        failed(i, e.what());
      }
    }
    if (g_stop) throw Interrupted(g_stop);
    return stats;
  }

  StopSignals guard;
  std::map<pid_t, std::size_t> children;
  std::size_t next = 0;
  const std::size_t jobs = std::clamp<std::size_t>(opt.jobs, 1, kMaxJobs);
  const auto stopAll = [&] {
    for (const auto& c : children) kill(c.first, SIGTERM);
    for (const auto& c : children) {
      int status;
      while (waitpid(c.first, &status, 0) < 0 && errno == EINTR) {
      }
    }
    children.clear();
  };
  while (next < pending.size() || !children.empty()) {
    while (!g_stop && !stats.input_error && next < pending.size() &&
           children.size() < jobs) {
      const std::size_t i = pending[next++];
      std::fflush(nullptr);
      const pid_t parent = getpid();
      const pid_t pid = fork();
      if (pid < 0) {
        stopAll();
        throw std::runtime_error("fork failed");
      }
      if (pid == 0) {
        // Killed when the parent dies, however it dies (even SIGKILL); if
        // it died between fork() and prctl(), the child is already
        // orphaned: getppid() is no longer the parent.
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(1);
        StopSignals::resetInChild();
        int code = 0;
        try {
          executeRun(st, st.runs[i], out_dir);
        } catch (const InputError& e) {
          std::cerr << "formsim-sweep: run " << st.runs[i].id
                    << ": error: " << e.what() << "\n";
          code = 2;
        } catch (const std::exception& e) {
          std::cerr << "formsim-sweep: run " << st.runs[i].id
                    << ": failure: " << e.what() << "\n";
          code = 1;
        }
        std::fflush(nullptr);
        _exit(code);
      }
      children[pid] = i;
    }
    if (g_stop) {
      stopAll();
      throw Interrupted(g_stop);
    }
    if (children.empty()) break;  // stopped early on an input error
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      stopAll();
      throw std::runtime_error("waitpid failed");
    }
    const auto it = children.find(pid);
    if (it == children.end()) continue;
    const std::size_t i = it->second;
    children.erase(it);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      collect(i);
    } else if (WIFEXITED(status)) {
      failed(i, "exit code " + std::to_string(WEXITSTATUS(status)));
      if (WEXITSTATUS(status) == 2) stats.input_error = true;
    } else if (WIFSIGNALED(status)) {
      failed(i, std::string("killed by signal ") + strsignal(WTERMSIG(status)));
    }
  }
  return stats;
}

}  // namespace formsim::sweep
