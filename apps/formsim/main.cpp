// formsim: runs one leader-follower formation scenario headless.
//
//   formsim CONFIG.ini [--out DIR] [--seed N] [--set SECTION.KEY=VALUE]...
//   formsim --write-reference FILE
//
// Exit codes: 0 success, 2 bad input (config, world, command line),
// 1 any other failure.
#include <tclap/CmdLine.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "formsim/core/error.h"
#include "formsim/run/run.h"

#ifndef FORMSIM_VERSION
#define FORMSIM_VERSION "0.0.0"
#endif

int main(int argc, char** argv) {
  try {
    TCLAP::CmdLine cmd(
        "formsim: leader-follower formation simulator for TurtleBot3 "
        "Burgers. Runs the scenario in CONFIG.ini headless and writes "
        "metrics.csv, trajectories.csv, summary.json and plots into --out.",
        ' ', FORMSIM_VERSION);
    TCLAP::UnlabeledValueArg<std::string> config("config", "Scenario .ini file",
                                                 false, "", "CONFIG.ini", cmd);
    TCLAP::ValueArg<std::string> out("o", "out", "Output directory", false,
                                     "out", "DIR", cmd);
    TCLAP::ValueArg<long long> seed("", "seed",
                                    "Master seed (overrides [scenario] seed)",
                                    false, 0, "N", cmd);
    TCLAP::MultiArg<std::string> set("", "set",
                                     "Override a config value (repeatable)",
                                     false, "SECTION.KEY=VALUE", cmd);
    TCLAP::SwitchArg quiet("q", "quiet", "No progress line", cmd);
    TCLAP::ValueArg<std::string> write_ref(
        "", "write-reference",
        "Write the reference config (every key, unit, default) and exit", false,
        "", "FILE", cmd);
    cmd.setExceptionHandling(false);
    cmd.parse(argc, argv);

    if (write_ref.isSet()) {
      std::ostringstream os;
      formsim::run::writeReferenceConfig(os);
      if (write_ref.getValue() == "-") {
        std::cout << os.str();
      } else {
        std::ofstream f(write_ref.getValue(), std::ios::binary);
        f << os.str();
        if (!f) {
          std::cerr << "formsim: cannot write " << write_ref.getValue() << "\n";
          return 1;
        }
      }
      return 0;
    }
    if (config.getValue().empty())
      throw formsim::InputError(
          "command line: missing CONFIG.ini (see formsim --help)");

    const std::int64_t seed_value = seed.getValue();
    const auto cfg =
        formsim::run::loadRunConfig(config.getValue(), set.getValue(),
                                    seed.isSet() ? &seed_value : nullptr);
    formsim::run::RunOptions opt;
    opt.out_dir = out.getValue();
    opt.quiet = quiet.getValue();
    opt.progress = true;
    const auto r = formsim::run::runScenario(cfg, opt);

    if (!opt.quiet) {
      std::printf("formsim: %s: %.1f s simulated in %.3f s (%.0fx real time)\n",
                  cfg.scenario.scenario.name.c_str(), r.sim_time_s,
                  r.wall_time_s, r.real_time_factor);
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
    }
    return 0;
  } catch (const TCLAP::ExitException& e) {
    return e.getExitStatus();  // --help / --version
  } catch (const TCLAP::ArgException& e) {
    std::cerr << "formsim: command line: " << e.error() << " (" << e.argId()
              << "); see formsim --help\n";
    return 2;
  } catch (const formsim::InputError& e) {
    std::cerr << "formsim: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "formsim: failure: " << e.what() << "\n";
    return 1;
  }
}
