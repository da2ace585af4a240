// Test helpers: a unique scratch directory per test process, and running
// programs with an argument vector (no shell).
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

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

/// True if `program` is found on PATH.
inline bool onPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  for (std::string dir; std::getline(ss, dir, ':');)
    if (!dir.empty() && access((dir + "/" + program).c_str(), X_OK) == 0)
      return true;
  return false;
}

}  // namespace formsim::test
