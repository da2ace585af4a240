// formsim-compare: overlays several formsim runs.
//
//   formsim-compare OUTDIR... --out DIR [--label NAME]... [--preset P]
//
// Each OUTDIR is a formsim output directory (summary.json, metrics.csv;
// each at most 64 MiB). Writes into DIR: comparison.md / comparison.csv
// (the summary figures of every follower of every run, with its stuck
// time, deadlocks, deadlock time and the avoidance filters that declared
// them), compare_errors.{png,pdf,svg} and compare_velocity.{png,pdf,svg},
// compare.gp. Labels are the runs' scenario names unless given (one
// --label per OUTDIR, in order). README.md, "Comparing runs", lists the
// columns.
// Exit codes: 0 success, 1 an output could not be written or gnuplot
// failed, 2 bad input (nothing written).
#include <cstdio>
#include <iostream>
#include <string>

#include "app_main.h"
#include "formsim/core/error.h"
#include "formsim/io/compare.h"

#ifndef FORMSIM_VERSION
#define FORMSIM_VERSION "0.0.0"
#endif

namespace {
const char* kUsage =
    "usage: formsim-compare OUTDIR... --out DIR [--label NAME]... "
    "[--preset screen|paper]\n";
}

int main(int argc, char** argv) {
  formsim::io::CompareOptions opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&](const char* what) -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "formsim-compare: " << a << " needs " << what << "\n"
                  << kUsage;
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--out")
      opt.out_dir = value("a directory");
    else if (a == "--label")
      opt.labels.push_back(value("a name"));
    else if (a == "--preset")
      opt.preset = value("screen or paper");
    else if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--version") {
      std::cout << "formsim-compare " << FORMSIM_VERSION << "\n";
      return 0;
    } else if (a.size() > 1 && a[0] == '-') {
      std::cerr << "formsim-compare: unknown option " << a << "\n" << kUsage;
      return 2;
    } else {
      opt.runs.push_back(a);
    }
  }
  return formsim::app::runMain("formsim-compare", [&]() -> int {
    return formsim::io::compareRuns(opt) ? 0 : 1;
  });
}
