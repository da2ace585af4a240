// formsim-sweep: runs a study (a grid of scenario overrides x seeds) in
// parallel processes or MPI ranks, resumably, and writes results.csv and a
// report.
//
//   formsim-sweep STUDY.ini [--jobs N] [--out DIR] [--quiet]
//   mpirun -np N formsim-sweep STUDY.ini [--out DIR]
//   formsim-sweep --write-reference FILE
//
// Exit codes: 0 success, 1 a run failed (the others are kept: run again to
// retry), 2 bad input (the study, beyond its limits too; --jobs beyond 1 to
// sweep::kMaxJobs; a bad run file under DIR/runs/: one line naming it,
// nothing run), 130/143/129 interrupted by SIGINT/SIGTERM/SIGHUP
// (children killed and reaped, finished runs kept). Children die with the
// parent even when it is killed with SIGKILL (PR_SET_PDEATHSIG).
#include <tclap/CmdLine.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "app_main.h"
#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/sweep/report.h"
#include "formsim/sweep/runner.h"
#include "formsim/sweep/study.h"

#ifdef FORMSIM_WITH_MPI
#include <mpi.h>
#endif

#ifndef FORMSIM_VERSION
#define FORMSIM_VERSION "0.0.0"
#endif

namespace fs = std::filesystem;
using namespace formsim;

namespace {

/// Set by mpirun (OpenMPI), or by other MPI launchers (PMI, PMIx).
bool launchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

struct Comm {
  int rank = 0, size = 1;
  bool mpi = false;
  /// The largest of every rank's `v` (every rank gets it).
  int agreeMax(int v) const {
#ifdef FORMSIM_WITH_MPI
    if (mpi) {
      int out = v;
      MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
      return out;
    }
#endif
    return v;
  }
  /// Concatenates every rank's text on rank 0 (in rank order).
  std::vector<std::string> gather(const std::string& mine) const {
#ifdef FORMSIM_WITH_MPI
    if (mpi) {
      int len = static_cast<int>(mine.size());
      std::vector<int> lens(size), offs(size);
      MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
      std::string all;
      if (rank == 0) {
        long long total = 0;
        for (int r = 0; r < size; ++r) {
          offs[r] = static_cast<int>(total);
          total += lens[r];
        }
        all.resize(static_cast<std::size_t>(total));
      }
      MPI_Gatherv(mine.data(), len, MPI_CHAR, all.data(), lens.data(),
                  offs.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
      std::vector<std::string> out;
      if (rank == 0)
        for (int r = 0; r < size; ++r)
          out.push_back(all.substr(offs[r], lens[r]));
      return out;
    }
#endif
    return {mine};
  }
  void finish(int code) const {
#ifdef FORMSIM_WITH_MPI
    if (mpi) {
      if (code > 128) MPI_Abort(MPI_COMM_WORLD, code);
      MPI_Finalize();
    }
#endif
    (void)code;
  }
};

/// --jobs, or its default: the cores (at most kMaxJobs), 1 under mpirun.
std::size_t jobsToUse(const TCLAP::ValueArg<int>& jobs, const Comm& comm) {
  if (jobs.isSet()) return static_cast<std::size_t>(jobs.getValue());
  if (comm.mpi) return 1;
  const std::size_t cores = std::thread::hardware_concurrency();
  return std::clamp<std::size_t>(cores, 1, sweep::kMaxJobs);
}

int sweepMain(int argc, char** argv, Comm& comm) {
  TCLAP::CmdLine cmd(
      "formsim-sweep: runs a study (a grid over scenario keys x seeds on a "
      "base scenario) in parallel, resumably, and writes results.csv and "
      "report.md into --out. Under mpirun each rank takes runs i mod N.",
      ' ', FORMSIM_VERSION);
  TCLAP::UnlabeledValueArg<std::string> study_arg("study", "Study .ini file",
                                                  false, "", "STUDY.ini", cmd);
  TCLAP::ValueArg<std::string> out_arg(
      "o", "out", "Output directory (default: out/<study name>)", false, "",
      "DIR", cmd);
  const std::string jobs_help =
      "Runs at a time, each in its own process, 1 to " +
      std::to_string(sweep::kMaxJobs) +
      " (default: the number of cores, at most " +
      std::to_string(sweep::kMaxJobs) +
      "; under mpirun 1 per rank, in the rank's process)";
  TCLAP::ValueArg<int> jobs_arg("j", "jobs", jobs_help, false, 0, "N", cmd);
  TCLAP::SwitchArg quiet("q", "quiet", "No progress lines", cmd);
  TCLAP::ValueArg<std::string> write_ref(
      "", "write-reference",
      "Write the reference study (every key, unit, default) and exit", false,
      "", "FILE", cmd);
  cmd.setExceptionHandling(false);
  cmd.parse(argc, argv);

  if (write_ref.isSet()) {
    std::ostringstream os;
    sweep::writeStudyReference(os);
    if (write_ref.getValue() == "-") {
      std::cout << os.str();
      return 0;
    }
    writeNamedFile("--write-reference", write_ref.getValue(), os.str());
    return 0;
  }
  if (study_arg.getValue().empty())
    throw InputError(
        "command line: missing STUDY.ini (see formsim-sweep --help)");
  if (jobs_arg.isSet() &&
      (jobs_arg.getValue() < 1 ||
       static_cast<std::size_t>(jobs_arg.getValue()) > sweep::kMaxJobs))
    throw InputError(
        "--jobs", "", "", std::to_string(jobs_arg.getValue()),
        "a number of jobs from 1 to " + std::to_string(sweep::kMaxJobs));

  const auto t0 = std::chrono::steady_clock::now();
  // Every rank reads and validates the study; all stop if any fails (a
  // rank alone in the collectives below would wait forever).
  sweep::Study st;
  std::string out;
  int status = 0;
  try {
    st = sweep::loadStudy(study_arg.getValue());
    out = out_arg.getValue().empty() ? "out/" + st.study.name
                                     : out_arg.getValue();
    std::error_code ec;
    if (fs::exists(out, ec) && !fs::is_directory(out, ec))
      throw InputError("--out", "", "", out,
                       "a directory (a file of that name exists)");
    fs::create_directories(fs::path(out) / "runs", ec);
    if (ec)
      throw InputError(
          "--out", "", "", out,
          "a directory that can be created (" + ec.message() + ")");
  } catch (const InputError& e) {
    if (comm.rank == 0 || !comm.mpi)
      std::cerr << "formsim-sweep: error: " << e.what() << "\n";
    else
      std::cerr << "formsim-sweep: rank " << comm.rank
                << ": error: " << e.what() << "\n";
    status = 2;
  }
  if (comm.agreeMax(status) != 0) return 2;
  // One study per --out: rank 0 (or the only process) holds the lock for
  // the whole sweep; the runs' processes share it.
  std::optional<DirectoryLock> lock;
  if (comm.rank == 0 || !comm.mpi) {
    try {
      lock.emplace(out);
    } catch (const OutputError& e) {
      std::cerr << "formsim-sweep: error: " << e.what() << "\n";
      status = 1;
    }
  }
  if (comm.agreeMax(status) != 0) return 1;

  // My share: every run locally, run i -> rank i mod N under MPI.
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < st.runs.size(); ++i)
    if (i % static_cast<std::size_t>(comm.size) ==
        static_cast<std::size_t>(comm.rank))
      mine.push_back(i);
  sweep::ExecOptions opt;
  opt.jobs = jobsToUse(jobs_arg, comm);
  // Under MPI with one job per rank the rank runs them itself (no fork in
  // an MPI process); otherwise one child process per run.
  opt.fork = !(comm.mpi && opt.jobs == 1);
  const std::string prefix =
      comm.mpi ? "[rank " + std::to_string(comm.rank) + "] " : "";
  if (!quiet.getValue())
    opt.log = [&](const std::string& line) {
      std::printf("%s%s\n", prefix.c_str(), line.c_str());
      std::fflush(stdout);
    };
  std::vector<std::optional<sweep::RunRecord>> records(st.runs.size());
  if (!quiet.getValue() && comm.rank == 0)
    std::printf(
        "formsim-sweep: %s: %zu cells x %zu seeds = %zu runs, %s, "
        "into %s/\n",
        st.study.name.c_str(), st.cells.size(), st.seeds.size(), st.runs.size(),
        comm.mpi ? (std::to_string(comm.size) + " MPI ranks").c_str()
                 : (std::to_string(opt.jobs) + " jobs").c_str(),
        out.c_str());
  sweep::ExecStats ex;
  int run_status = 0;
  bool bad_run_file = false;  // nothing ran: its one line says why
  try {
    ex = sweep::executeRuns(st, mine, out, opt, records);
  } catch (const sweep::Interrupted&) {
    throw;
  } catch (const InputError& e) {
    std::cerr << "formsim-sweep: " << prefix << "error: " << e.what() << "\n";
    run_status = 2;
    bad_run_file = true;
  } catch (const std::exception& e) {
    std::cerr << "formsim-sweep: " << prefix << "failure: " << e.what() << "\n";
    run_status = 1;
  }
  if (ex.failed) run_status = 1;
  if (ex.input_error) run_status = 2;

  // Rank 0 collects every rank's records (and keeps a copy in its runs/:
  // the ranks may not share a file system).
  {
    nlohmann::json mine_j = nlohmann::json::array();
    if (comm.mpi)
      for (const auto i : mine)
        if (records[i])
          mine_j.push_back(
              {{"run", i}, {"record", sweep::recordToJson(*records[i])}});
    nlohmann::json msg = {{"status", run_status},
                          {"skipped", ex.skipped},
                          {"ran", ex.ran},
                          {"failed", ex.failed},
                          {"records", mine_j}};
    const auto all = comm.gather(comm.mpi ? msg.dump() : std::string());
    if (comm.mpi && comm.rank == 0) try {
        ex = {};
        run_status = 0;
        for (const auto& text : all) {
          const auto j = nlohmann::json::parse(text);
          run_status = std::max(run_status, j.at("status").get<int>());
          ex.skipped += j.at("skipped").get<std::size_t>();
          ex.ran += j.at("ran").get<std::size_t>();
          ex.failed += j.at("failed").get<std::size_t>();
          for (const auto& r : j.at("records")) {
            const auto i = r.at("run").get<std::size_t>();
            if (i >= st.runs.size()) throw std::runtime_error("bad run index");
            auto rec = sweep::recordFromJson(r.at("record").get<std::string>(),
                                             "MPI message");
            if (rec.key != st.runs[i].key)
              throw std::runtime_error("a rank sent a record of another run");
            if (!sweep::loadFinished(out, st.runs[i]))
              sweep::saveRecord(out, rec);
            records[i] = std::move(rec);
          }
        }
      } catch (const InputError& e) {
        std::fprintf(stderr, "formsim-sweep: error gathering: %s\n", e.what());
        run_status = 2;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "formsim-sweep: failure gathering: %s\n",
                     e.what());
        run_status = 1;
      }
  }

  int code = run_status;
  if (comm.rank == 0) try {
      std::vector<sweep::RunRecord> recs;
      for (const auto& r : records)
        if (r) recs.push_back(*r);
      if (recs.size() == st.runs.size()) {
        sweep::writeFileAtomic((fs::path(out) / "results.csv").string(),
                               sweep::resultsCsv(st, recs));
        sweep::writeReport(st, recs, out);
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                .count();
        if (!quiet.getValue())
          std::printf(
              "formsim-sweep: %s: %zu runs (%zu already done, %zu run) in "
              "%.1f s; %s/results.csv, %s/report.md\n",
              st.study.name.c_str(), st.runs.size(), ex.skipped, ex.ran, wall,
              out.c_str(), out.c_str());
      } else if (!bad_run_file) {
        std::fprintf(
            stderr,
            "formsim-sweep: %s: %zu of %zu runs finished (%zu failed); "
            "results.csv not written. Run the same command again to "
            "retry the missing runs.\n",
            st.study.name.c_str(), recs.size(), st.runs.size(), ex.failed);
        if (code == 0) code = 1;
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formsim-sweep: failure: %s\n", e.what());
      code = 1;
    }
  // Every rank exits with rank 0's verdict.
  code = comm.agreeMax(comm.rank == 0 ? code : 0);
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  Comm comm;
#ifdef FORMSIM_WITH_MPI
  if (launchedByMpi()) {
    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &comm.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &comm.size);
    comm.mpi = true;
  }
#endif
  const int code = formsim::app::runMain(
      "formsim-sweep",
      [&]() -> int {
        try {
          return sweepMain(argc, argv, comm);
        } catch (const sweep::Interrupted& e) {
          std::cerr << "formsim-sweep: interrupted; finished runs are kept, "
                       "run again to resume\n";
          return 128 + e.signal;  // 130 SIGINT, 143 SIGTERM, 129 SIGHUP
        }
      },
      comm.rank == 0);
  comm.finish(code);
  return code;
}
