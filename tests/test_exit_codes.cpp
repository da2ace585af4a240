// formsim's exit codes a script can trust: [checks] (exit code 4 when the
// run completed but a check failed, summary.json saying which and why),
// navigation failures reported as they happen, the path driver's input
// errors (exit code 2).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "formsim/core/files.h"
#include "test_util.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
const std::string kSrc = FORMSIM_SOURCE_DIR;

/// A room with a closed pocket (tests/data/pocket.ini), the leader on
/// MRPT's navigator, a first waypoint inside the pocket (free space, so it
/// passes the world checks, but walled in) and a reachable second one.
fs::path columnConfig() {
  const fs::path p = formsim::test::scratch("column.ini");
  std::ofstream(p) << "[scenario]\nname = column\nduration_s = 120\n"
                      "world = "
                   << kSrc
                   << "/tests/data/pocket.ini\nfollowers = f1\n"
                      "[leader]\nx_m = -1.5\ny_m = 0\ndriver = reactive_nav\n"
                      "nav_waypoints_m = 2 0, -1.5 1.2\n"
                      "[f1]\nx_m = -2.2\ny_m = 0\nseparation_m = 0.5\n"
                      "[laser]\ncarriers = leader\n"
                      // kinematic: no collisions; drifting odometry could
                      // put the leader inside the column
                      "[odometry]\nnoise_model = none\n"
                      "[output]\nplots = false\nrawlog = false\n";
  return p;
}

struct App {
  formsim::test::Run run;
  json summary;
};

App runApp(const fs::path& config, const std::string& tag,
           const std::vector<std::string>& sets = {}) {
  const fs::path out = formsim::test::scratch("out_" + tag);
  std::vector<std::string> argv{FORMSIM_APP, config.string(), "--out",
                                out.string()};
  for (const auto& s : sets) argv.insert(argv.end(), {"--set", s});
  App a;
  a.run = formsim::test::run(argv, tag);
  std::ifstream f(out / "summary.json");
  if (f) a.summary = json::parse(f);
  return a;
}
}  // namespace

TEST(ExitCodes, AFailedNavigationIsExitCode4WithTheReason) {
  const App a = runApp(columnConfig(), "nav_fail");
  ASSERT_EQ(a.run.code, 4) << a.run.err;
  // summary.json: the leader's failure and the check that failed.
  const json& lead = a.summary.at("leader");
  EXPECT_TRUE(lead.at("navigation_failed").get<bool>());
  const std::string why = lead.at("navigation_failure").get<std::string>();
  EXPECT_NE(why.find("waypoint 0 (2 0)"), std::string::npos) << why;
  EXPECT_EQ(lead.at("waypoints_reached"), 0);
  const json& chk = a.summary.at("checks");
  EXPECT_FALSE(chk.at("passed").get<bool>());
  ASSERT_EQ(chk.at("failed").size(), 1u);
  EXPECT_EQ(chk.at("failed")[0].at("name"), "navigation");
  EXPECT_NE(chk.at("failed")[0].at("reason").get<std::string>().find(why),
            std::string::npos);
  // stderr: the events as they happened, about waypoint 0, before the
  // failed check; stdout: waypoints and collisions in the summary.
  const auto err_event =
      a.run.err.find("leader: navigation_error (waypoint 0 of 2");
  const auto err_check = a.run.err.find("formsim: check failed: navigation:");
  ASSERT_NE(err_event, std::string::npos) << a.run.err;
  ASSERT_NE(err_check, std::string::npos) << a.run.err;
  EXPECT_LT(err_event, err_check);
  EXPECT_NE(a.run.err.find("leader: navigation_start"), std::string::npos);
  EXPECT_EQ(a.run.err.find("Call stack backtrace"), std::string::npos)
      << "MRPT's backtraces stay off the console";
  EXPECT_NE(a.run.out.find("0 of 2 waypoints reached"), std::string::npos)
      << a.run.out;
  EXPECT_NE(a.run.out.find("collisions"), std::string::npos) << a.run.out;
  EXPECT_NE(a.run.out.find("checks: FAILED"), std::string::npos);
}

TEST(ExitCodes, TheNavigationCheckCanBeOffAndWaypointsSkipped) {
  const App off =
      runApp(columnConfig(), "nav_off", {"checks.navigation=false"});
  EXPECT_EQ(off.run.code, 0) << off.run.err;
  EXPECT_TRUE(off.summary.at("checks").at("passed").get<bool>());
  EXPECT_TRUE(off.summary.at("leader").at("navigation_failed").get<bool>());

  const App skip =
      runApp(columnConfig(), "nav_skip", {"leader.nav_skip_unreachable=true"});
  EXPECT_EQ(skip.run.code, 0) << skip.run.err;
  EXPECT_EQ(skip.summary.at("leader").at("waypoints_reached"), 1);
  EXPECT_EQ(skip.summary.at("leader").at("waypoints_skipped"), 1);
  EXPECT_NE(skip.run.out.find(
                "1 of 2 waypoints reached (1 by ground truth), 1 skipped"),
            std::string::npos)
      << skip.run.out;
  EXPECT_NE(skip.run.err.find("leader: waypoint_skipped (waypoint 0 of 2"),
            std::string::npos);
  // ... unless skipping is what the run must not do.
  const App strict = runApp(
      columnConfig(), "nav_skip_strict",
      {"leader.nav_skip_unreachable=true", "checks.max_waypoints_skipped=0"});
  EXPECT_EQ(strict.run.code, 4);
  EXPECT_EQ(strict.summary.at("checks").at("failed")[0].at("name"),
            "max_waypoints_skipped");
}

TEST(ExitCodes, CollisionAndSettleChecks) {
  // The leader drives 3 m straight into the wall of a 4 m arena (ODE).
  const fs::path world = formsim::test::scratch("box4.ini");
  std::ofstream(world) << "[world]\ntype = empty\nwidth_m = 4\nheight_m = 4\n"
                          "resolution_m = 0.05\nborder_walls = true\n";
  const fs::path cfg = formsim::test::scratch("wall.ini");
  std::ofstream(cfg)
      << "[scenario]\nname = wall\nduration_s = 20\nbackend = ode\n"
         "world = "
      << world.string()
      << "\nfollowers = f1\n"
         "[leader]\nx_m = 0\ny_m = 0\ndriver = path\n"
         "path = line 3\npath_v_mps = 0.2\n"
         "[f1]\nx_m = -0.7\ny_m = 0\nseparation_m = 0.5\n"
         "[output]\nplots = false\nrawlog = false\n";
  const App any = runApp(cfg, "coll_any");
  EXPECT_EQ(any.run.code, 0) << any.run.err;
  ASSERT_GE(any.summary.at("collisions").get<int>(), 1);
  const App none = runApp(cfg, "coll_none", {"checks.max_collisions=0"});
  EXPECT_EQ(none.run.code, 4) << none.run.err;
  EXPECT_EQ(none.summary.at("checks").at("failed")[0].at("name"),
            "max_collisions");
  EXPECT_NE(none.run.err.find("formsim: check failed: max_collisions"),
            std::string::npos);
  // 1 s is too short for a follower to settle.
  const App settle =
      runApp(cfg, "settle",
             {"checks.followers_settle=true", "scenario.duration_s=1",
              "metrics.settle_threshold_m=0.001"});
  EXPECT_EQ(settle.run.code, 4) << settle.run.err;
  EXPECT_NE(settle.summary.at("checks")
                .at("failed")[0]
                .at("reason")
                .get<std::string>()
                .find("f1"),
            std::string::npos);
}

TEST(ExitCodes, BadChecksAndPathsAreInputErrors) {
  const fs::path cfg = formsim::test::scratch("path.ini");
  std::ofstream(cfg) << "[scenario]\nname = p\nduration_s = 5\nfollowers = f1\n"
                        "[leader]\ndriver = path\npath = line 1; turn 1.57\n"
                        "[f1]\nx_m = -0.7\n[output]\nplots = false\n";
  const App ok = runApp(cfg, "path_ok");
  EXPECT_EQ(ok.run.code, 0) << ok.run.err;
  const struct {
    std::string set, expect;
  } bad[] = {
      {"checks.max_collisions=-2", "max_collisions"},
      {"checks.nope=1", "nope"},
      {"leader.path=line 1; arc 0.5", "segment 2 'arc 0.5'"},
      {"leader.path=line 1; wiggle 2", "unknown segment 'wiggle'"},
      {"leader.path_v_mps=0.3", "path_v_mps"},
      {"leader.path_w_radps=3", "path_w_radps"},
  };
  for (const auto& b : bad) {
    const App a = runApp(cfg, "bad", {b.set});
    EXPECT_EQ(a.run.code, 2) << b.set << "\n" << a.run.err;
    EXPECT_NE(a.run.err.find(b.expect), std::string::npos) << b.set << "\n"
                                                           << a.run.err;
    EXPECT_TRUE(a.summary.is_null()) << "nothing written for " << b.set;
  }
}

TEST(ExitCodes, AFollowerCannotBeCalledRun) {
  // Its own rawlog, run.rawlog, would be the combined one.
  const fs::path cfg = formsim::test::scratch("run_named.ini");
  std::ofstream(cfg) << "[scenario]\nfollowers = run\n[run]\nx_m = -1\n";
  const App a = runApp(cfg, "run_named");
  EXPECT_EQ(a.run.code, 2);
  EXPECT_NE(a.run.err.find("followers = 'run'"), std::string::npos)
      << a.run.err;
}

TEST(ExitCodes, HelpDocumentsExitCode4) {
  const auto r = formsim::test::run({FORMSIM_APP, "--help"}, "help");
  EXPECT_EQ(r.code, 0);
  // (TCLAP wraps the text at any space)
  EXPECT_NE(r.out.find("4 the run completed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("item failed"), std::string::npos) << r.out;
}

// One run per --out: while another process holds the directory, formsim
// and formsim-sweep exit 1 at once naming it, and touch nothing there.
TEST(ExitCodes, AnOutputDirectoryInUseIsExitCode1NamingItsHolder) {
  const fs::path out = formsim::test::scratch("out_in_use");
  fs::create_directories(out);
  std::ofstream(out / "summary.json") << "an earlier run's";
  const formsim::DirectoryLock held(out.string());
  const std::string holder = "in use by process " + std::to_string(::getpid());
  const auto r = formsim::test::run(
      {FORMSIM_APP,
       std::string(FORMSIM_SOURCE_DIR) + "/config/seed_rounded_lyapunov.ini",
       "--quiet", "--out", out.string()},
      "in_use");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find(holder), std::string::npos) << r.err;
  EXPECT_EQ(formsim::test::slurp(out / "summary.json"), "an earlier run's");
  const auto s = formsim::test::run(
      {FORMSIM_SWEEP_APP,
       std::string(FORMSIM_SOURCE_DIR) + "/tests/data/sweep_small.ini",
       "--quiet", "--out", out.string()},
      "sweep_in_use");
  EXPECT_EQ(s.code, 1) << s.err;
  EXPECT_NE(s.err.find(holder), std::string::npos) << s.err;
  EXPECT_FALSE(fs::exists(out / "results.csv"));
}

// --seed is read whole: empty or trailing text is an input error, not 0.
TEST(ExitCodes, ASeedThatIsNotAWholeIntegerIsExitCode2) {
  for (const std::string v : {"", "12abc", " 7", "99999999999999999999"}) {
    const auto r = formsim::test::run(
        {FORMSIM_APP,
         std::string(FORMSIM_SOURCE_DIR) + "/config/seed_rounded_lyapunov.ini",
         "--quiet", "--seed", v, "--out",
         formsim::test::scratch("seed_bad").string()},
        "seed_bad");
    EXPECT_EQ(r.code, 2) << "'" << v << "': " << r.err;
    EXPECT_NE(r.err.find("--seed"), std::string::npos) << r.err;
  }
}

// --write-reference never writes through a symbolic link (formsim and
// formsim-sweep): exit 2 naming the option, the link's target untouched.
TEST(ExitCodes, TheReferenceIsNeverWrittenThroughALink) {
  const fs::path dir = formsim::test::scratch("ref_link");
  fs::create_directories(dir);
  std::ofstream(dir / "precious.txt") << "mine";
  fs::create_symlink(dir / "precious.txt", dir / "reference.ini");
  for (const std::string app : {FORMSIM_APP, FORMSIM_SWEEP_APP}) {
    const auto r = formsim::test::run(
        {app, "--write-reference", (dir / "reference.ini").string()},
        "ref_link");
    EXPECT_EQ(r.code, 2) << app << ": " << r.err;
    EXPECT_NE(r.err.find("--write-reference"), std::string::npos) << r.err;
    EXPECT_EQ(formsim::test::slurp(dir / "precious.txt"), "mine") << app;
  }
}
