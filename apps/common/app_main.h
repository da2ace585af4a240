// formsim apps: the one way every app turns what its body throws into a
// message on stderr and an exit code.
//
//   0 / the body's code   done (the body decides, e.g. 3 for failed checks)
//   TCLAP's status        --help, --version
//   2                     bad input: command line, config, world, files
//   1                     an output could not be written, or a failure
#pragma once

#include <tclap/CmdLine.h>

#include <csignal>
#include <exception>
#include <iostream>
#include <string>

#include "formsim/core/error.h"

namespace formsim::app {

/// Runs `body` (returning the exit code) and maps what it throws. With
/// `report` false (an MPI rank other than 0) nothing is printed for input
/// errors, which every rank sees alike.
template <class Body>
int runMain(const char* app, Body&& body, bool report = true) {
  // A closed pipe on stdout or stderr (formsim ... | head) must not end
  // the run half-way by SIGPIPE: writes there fail with EPIPE instead and
  // are dropped, and the run completes its files. (Programs formsim
  // starts get SIGPIPE's default back: core's runProcess.)
  std::signal(SIGPIPE, SIG_IGN);
  try {
    return body();
  } catch (const TCLAP::ExitException& e) {
    return e.getExitStatus();
  } catch (const TCLAP::ArgException& e) {
    if (report)
      std::cerr << app << ": command line: " << e.error() << " (" << e.argId()
                << "); see " << app << " --help\n";
    return 2;
  } catch (const InputError& e) {
    if (report) std::cerr << app << ": error: " << e.what() << "\n";
    return 2;
  } catch (const OutputError& e) {
    std::cerr << app << ": error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << app << ": failure: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace formsim::app
