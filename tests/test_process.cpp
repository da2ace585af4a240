// Running external programs: an argument vector, never a shell; gnuplot
// string literals that no input can close.
#include <gtest/gtest.h>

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
