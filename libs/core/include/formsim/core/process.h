// formsim core: running an external program without a shell.
//
// formsim starts helper programs (gnuplot, ffmpeg) with an argument vector
// through fork + execvp: no shell ever sees a string that came from input,
// so output paths, robot and scenario names cannot run commands.
#pragma once

#include <string>
#include <vector>

namespace formsim {

/// How a child program ended.
struct ProcessResult {
  bool started = false;  ///< false: the program could not be executed
  int exit_code = -1;    ///< its exit status, if it exited
  int signal = 0;        ///< the signal that killed it, else 0
  std::string output;    ///< its stdout and stderr (at most 64 KiB kept)
  std::string error;     ///< why it could not be started (errno text)

  bool ok() const { return started && signal == 0 && exit_code == 0; }
  /// One line for a message: "exit 1", "killed by signal 9", "not found".
  std::string describe() const;
};

struct ProcessOptions {
  std::string cwd;          ///< working directory; empty: the current one
  std::string stdout_file;  ///< stdout to this file; empty: captured
  std::string stderr_file;  ///< stderr to this file; empty: captured
};

/// Runs argv[0] (looked up on PATH) with `argv`, stdin from /dev/null,
/// stdout and stderr captured (into ProcessResult::output) or sent to
/// files. Waits for it to end. Never throws for the child's failure.
ProcessResult runProcess(const std::vector<std::string>& argv,
                         const ProcessOptions& opt);
/// The same in directory `cwd`, both streams captured.
inline ProcessResult runProcess(const std::vector<std::string>& argv,
                                const std::string& cwd = {}) {
  ProcessOptions o;
  o.cwd = cwd;
  return runProcess(argv, o);
}

/// True if runProcess would find `program` to execute: a name with a '/'
/// as it is, else in a directory of PATH (an empty entry: the current
/// directory; PATH unset: /bin:/usr/bin, as execvp). No process is
/// started (a fork of a large process costs milliseconds).
bool programOnPath(const std::string& program);

/// `s` as a gnuplot single-quoted string literal: the quote doubled (the
/// only escape gnuplot has there) and control characters replaced by '?',
/// so no text can end the string or the command line.
std::string gnuplotQuote(const std::string& s);
/// gnuplotQuote for text an enhanced terminal draws (titles, keys): its
/// markup characters (_ ^ { } @ & ~ \) escaped, so "lead_b" is not drawn
/// as "lead" with a subscript b.
std::string gnuplotLabel(const std::string& s);

}  // namespace formsim
