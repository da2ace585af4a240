// Running external programs: an argument vector, never a shell; gnuplot
// string literals that no input can close.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "formsim/core/process.h"

using formsim::gnuplotQuote;
using formsim::runProcess;

TEST(Process, ArgumentsReachTheProgramVerbatim) {
  const auto r =
      runProcess({"printf", "%s|", "a b", "'; touch PWNED; '", "$HOME"});
  ASSERT_TRUE(r.ok()) << r.describe();
  EXPECT_EQ(r.output, "a b|'; touch PWNED; '|$HOME|");
}

TEST(Process, RunsInTheGivenDirectory) {
  const auto r = runProcess({"pwd"}, "/");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.output, "/\n");
}

TEST(Process, ReportsExitCodesSignalsAndMissingPrograms) {
  auto r = runProcess({"sh", "-c", "echo oops >&2; exit 3"});
  EXPECT_TRUE(r.started);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.output, "oops\n");
  EXPECT_EQ(r.describe(), "exit 3");
  r = runProcess({"sh", "-c", "kill -9 $$"});
  EXPECT_EQ(r.signal, 9);
  EXPECT_FALSE(r.ok());
  r = runProcess({"formsim-no-such-program"});
  EXPECT_FALSE(r.started);
  EXPECT_NE(r.describe().find("No such file"), std::string::npos)
      << r.describe();
  r = runProcess({"true"}, "/no/such/dir");
  EXPECT_FALSE(r.started);
}

TEST(Process, ProgramOnPathFindsWhatExecvpWouldRun) {
  namespace fs = std::filesystem;
  using formsim::programOnPath;
  EXPECT_TRUE(programOnPath("sh"));
  EXPECT_TRUE(programOnPath("/bin/sh"));
  EXPECT_FALSE(programOnPath("formsim-no-such-program"));
  EXPECT_FALSE(programOnPath(""));
  EXPECT_FALSE(programOnPath("/tmp"));  // a directory
  // A directory of our own as the whole PATH: an executable file is found,
  // one without the execute bit is not, nor are the system's programs; an
  // empty entry is the current directory.
  const fs::path dir = fs::temp_directory_path() / "formsim_test_onpath";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* f : {"tool", "plain"})
    std::ofstream(dir / f) << "#!/bin/sh\n";
  ::chmod((dir / "tool").c_str(), 0755);
  ::chmod((dir / "plain").c_str(), 0644);
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  ::setenv("PATH", dir.c_str(), 1);
  EXPECT_TRUE(programOnPath("tool"));
  EXPECT_FALSE(programOnPath("plain"));
  EXPECT_FALSE(programOnPath("sh"));
  // The same as runProcess, which finds "tool" and no "sh" there.
  EXPECT_TRUE(runProcess({"tool"}).started);
  EXPECT_FALSE(runProcess({"sh", "-c", "true"}).started);
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  ::setenv("PATH", ":/no/such/dir", 1);
  EXPECT_TRUE(programOnPath("tool"));
  fs::current_path(cwd);
  ::setenv("PATH", saved.c_str(), 1);
  fs::remove_all(dir);
}

TEST(Process, GnuplotQuoteCannotBeClosed) {
  EXPECT_EQ(gnuplotQuote("fol1"), "'fol1'");
  EXPECT_EQ(gnuplotQuote("x';system\"touch PWNED\";#"),
            "'x'';system\"touch PWNED\";#'");
  EXPECT_EQ(gnuplotQuote("a\nsystem 'x'"), "'a?system ''x'''");
}

TEST(Process, GnuplotReadsTheQuotedStringBack) {
  const std::string hostile = "x';system \"touch PWNED\";#";
  const auto r =
      runProcess({"gnuplot", "-e", "print " + gnuplotQuote(hostile)}, "/tmp");
  if (!r.started) GTEST_SKIP() << "gnuplot not installed";
  ASSERT_TRUE(r.ok()) << r.output;
  EXPECT_EQ(r.output, hostile + "\n");
}
