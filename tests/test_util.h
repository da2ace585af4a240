// Test helpers: a unique scratch directory per test process, and running
// programs with an argument vector (no shell).
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "formsim/core/process.h"

namespace formsim::test {

/// Every path a test writes lives in one directory of this process's own,
/// made unique by mkdtemp and removed when the tests end (ctest runs each
/// test in a process of its own, so tests never share or collide).
class ScratchRoot : public ::testing::Environment {
 public:
  static const std::filesystem::path& get() {
    static const std::filesystem::path root = [] {
      std::string t =
          (std::filesystem::temp_directory_path() / "formsim_test_XXXXXX")
              .string();
      if (!mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
      return std::filesystem::path(t);
    }();
    return root;
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(get(), ec);
  }
};

/// A fresh path `name` in the scratch root (removed if it existed).
inline std::filesystem::path scratch(const std::string& name) {
  static const auto* const env =
      ::testing::AddGlobalTestEnvironment(new ScratchRoot);
  (void)env;
  const std::filesystem::path p = ScratchRoot::get() / name;
  std::filesystem::remove_all(p);
  return p;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Run {
  int code = -1;  ///< exit code; -1 if killed by a signal or not started
  int signal = 0;
  std::string out, err;
};

/// Runs `argv` (argv[0] on PATH or a path), stdout and stderr kept apart.
inline Run run(const std::vector<std::string>& argv, const std::string& tag) {
  const auto o = scratch(tag + ".stdout"), e = scratch(tag + ".stderr");
  ProcessOptions opt;
  opt.stdout_file = o.string();
  opt.stderr_file = e.string();
  const ProcessResult pr = runProcess(argv, opt);
  Run r;
  r.code = pr.started && pr.signal == 0 ? pr.exit_code : -1;
  r.signal = pr.signal;
  r.out = slurp(o);
  r.err = slurp(e);
  return r;
}

/// A program started without waiting for it (fork + execv, no shell):
/// signal it, then wait(). Killed and reaped if destroyed still running.
class Child {
 public:
  /// Starts `argv` (argv[0] a path), stdout and stderr to files of `tag`.
  /// `max_file_bytes` > 0: the child's RLIMIT_FSIZE (SIGXFSZ ignored, so a
  /// write past it fails with EFBIG, as on a full disk).
  Child(const std::vector<std::string>& argv, const std::string& tag,
        rlim_t max_file_bytes = 0)
      : out_(scratch(tag + ".stdout")), err_(scratch(tag + ".stderr")) {
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int o = open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int n = open("/dev/null", O_RDONLY);
      if (o < 0 || e < 0 || n < 0) _exit(126);
      dup2(n, 0);
      dup2(o, 1);
      dup2(e, 2);
      for (int s : {SIGINT, SIGTERM, SIGHUP}) signal(s, SIG_DFL);
      if (max_file_bytes > 0) {
        signal(SIGXFSZ, SIG_IGN);
        const rlimit rl{max_file_bytes, max_file_bytes};
        setrlimit(RLIMIT_FSIZE, &rl);
      }
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int st;
      waitpid(pid_, &st, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  void kill(int sig) { ::kill(pid_, sig); }
  /// Waits for it to end: its exit code (-1 if a signal killed it), output.
  Run wait() {
    int st = 0;
    while (waitpid(pid_, &st, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    Run r;
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.signal = WIFSIGNALED(st) ? WTERMSIG(st) : 0;
    r.out = slurp(out_);
    r.err = slurp(err_);
    return r;
  }

 private:
  std::filesystem::path out_, err_;
  pid_t pid_ = -1;
};

/// True if `program` is found on PATH (as formsim itself finds it).
inline bool onPath(const std::string& program) {
  return formsim::programOnPath(program);
}

}  // namespace formsim::test
