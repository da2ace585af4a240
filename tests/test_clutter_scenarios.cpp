// The shipped cluttered scenarios end to end, per command filter: with an
// avoidance filter (cbf, apf) no robot collides and every leader waypoint
// is reached (with apf also nobody stuck and everybody settled); with
// saturation only (no avoidance) followers collide, as they did before the
// filters existed. Also the event switching of the corridor's wedge
// (hysteresis) and the random-clutter scenario.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_util.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
const std::string kApp = FORMSIM_APP;
const std::string kSrc = FORMSIM_SOURCE_DIR;

/// Runs a shipped config with every follower on `filters` and only the
/// summary (and formation events) written; returns the summary.
json runScenario(const std::string& config, const std::string& filters,
                 const fs::path& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> argv{kApp, kSrc + "/config/" + config + ".ini",
                                "--quiet", "--out", out.string()};
  for (const char* k : {"plots", "rawlog", "simplemap", "gridmap", "octomap",
                        "scene3d", "metrics_csv", "trajectories_csv"}) {
    argv.push_back("--set");
    argv.push_back(std::string("output.") + k + "=false");
  }
  // The followers of the config, from its [scenario] followers line.
  std::ifstream in(kSrc + "/config/" + config + ".ini");
  std::string line, names;
  while (std::getline(in, line))
    if (line.rfind("followers", 0) == 0) {
      names = line.substr(line.find('=') + 1);
      names = names.substr(0, names.find("//"));
      break;
    }
  std::istringstream is(names);
  for (std::string f; is >> f;) {
    argv.push_back("--set");
    argv.push_back(f + ".filters=" + filters);
  }
  argv.insert(argv.end(), extra.begin(), extra.end());
  const auto r = formsim::test::run(argv, config + "_" + filters);
  EXPECT_EQ(r.code, 0) << r.err;
  return json::parse(formsim::test::slurp(out / "summary.json"));
}

struct Case {
  const char* config;
  const char* filters;
};
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.config << " with " << c.filters;
}

class ClutterScenario : public ::testing::TestWithParam<Case> {};

std::string caseName(const ::testing::TestParamInfo<Case>& p) {
  std::string n = std::string(p.param.config) + "_" + p.param.filters;
  for (char& ch : n)
    if (ch == ' ') ch = '_';
  return n;
}

TEST_P(ClutterScenario, AvoidanceKeepsEveryRobotClear) {
  const Case c = GetParam();
  const std::string tag =
      std::string(c.config) + "_" +
      (std::string(c.filters) == "apf saturation" ? "apf"
                                                  : std::string(c.filters));
  const json s = runScenario(c.config, c.filters, formsim::test::scratch(tag));
  EXPECT_EQ(s["leader"]["waypoints_reached"], s["leader"]["waypoints_total"]);
  if (std::string(c.filters) == "saturation") {
    // Without avoidance the wedge hits the corridor's clutter; elsewhere
    // the path-following column may get through on its own (the README's
    // table has the counts).
    if (std::string(c.config) == "corridor_wedge") {
      EXPECT_GT(s["collisions"].get<int>(), 0) << tag;
    }
    return;
  }
  // Both avoidance filters: nobody held in the clutter, and the formation
  // back within the 5 cm settle threshold at most 20 s after the leader's
  // last waypoint (apf used to collide in the corridor: 12 collisions, f4
  // against the pillar at x = 6 m, 186.7 s stuck at 2 ms).
  const json& done = s["leader"]["navigation_finished_at_s"];
  ASSERT_FALSE(done.is_null()) << tag;
  for (const json& f : s["followers"]) {
    EXPECT_EQ(f["stuck_time_s"], 0.0) << tag << " " << f["name"];
    ASSERT_FALSE(f["settle_time_s"].is_null()) << tag << " " << f["name"];
    EXPECT_LE(f["settle_time_s"].get<double>(), done.get<double>() + 20.0)
        << tag << " " << f["name"];
  }
  EXPECT_EQ(s["collisions"], 0) << tag;
  EXPECT_EQ(s["leader"]["collisions"], 0) << tag;
  for (const json& f : s["followers"]) {
    EXPECT_EQ(f["collisions"], 0) << tag << " " << f["name"];
    EXPECT_GT(f["min_wall_clearance_m"].get<double>(), 0.0) << f["name"];
    EXPECT_GT(f["min_robot_clearance_m"].get<double>(), 0.0) << f["name"];
  }
}

// Two formations crossing (an extra leader): without avoidance B's leader
// and A's rear follower collide; with apf and with cbf every robot stays
// clear, both leaders arrive and nobody is stuck (cbf by its escape from
// the deadlock B's leader and A's rear follower get into).
TEST(ClutterScenarios, CrossingFormations) {
  for (const char* filters : {"saturation", "apf saturation", "cbf"}) {
    const std::string f = filters;
    const std::string tag = "crossing_" + f.substr(0, f.find(' '));
    // Without avoidance B's leader is blocked: not failed by the navigation
    // check, its figures are what is tested. With avoidance every check
    // holds (runScenario asserts exit 0).
    std::vector<std::string> extra;
    if (f == "saturation") extra = {"--set", "checks.navigation=false"};
    const json s =
        runScenario("crossing", f, formsim::test::scratch(tag), extra);
    ASSERT_EQ(s["extra_leaders"].size(), 1u) << tag;
    const json& b = s["extra_leaders"][0];
    EXPECT_EQ(b["name"], "lead_b");
    EXPECT_EQ(s["leader"]["waypoints_reached"], 1) << tag;
    if (f == "saturation") {
      EXPECT_GT(s["collisions"].get<int>(), 0) << tag;
      continue;
    }
    EXPECT_EQ(s["collisions"], 0) << tag;
    for (const json& fo : s["followers"])
      EXPECT_GT(fo["min_robot_clearance_m"].get<double>(), 0.0) << fo["name"];
    // Both avoidance filters: B's leader gets through the crossing too and
    // no follower is held (cbf: its escape frees A's rear follower, which
    // B's leader's navigator had stopped against, docs/avoidance.md).
    EXPECT_EQ(b["waypoints_reached"], 1) << tag;
    for (const json& fo : s["followers"])
      EXPECT_EQ(fo["stuck_time_s"], 0.0) << tag << " " << fo["name"];
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shipped, ClutterScenario,
    ::testing::Values(
        Case{"corridor_wedge", "cbf"}, Case{"corridor_wedge", "apf saturation"},
        Case{"corridor_wedge", "saturation"}, Case{"office_wedge", "cbf"},
        Case{"office_wedge", "apf saturation"},
        Case{"office_wedge", "saturation"}, Case{"hexagon_pillars", "cbf"},
        Case{"hexagon_pillars", "apf saturation"},
        Case{"hexagon_pillars", "saturation"}),
    caseName);

// The corridor's wedge switches to a column below narrow_width_m of free
// width and back above wide_width_m, never in between (hysteresis), and
// forms up again after the clutter: every follower settles within 20 s of
// the leader's last waypoint.
TEST(ClutterScenarios, CorridorWedgeSwitchesShapeAndFormsUpAgain) {
  const fs::path out = formsim::test::scratch("corridor_switch");
  const json s = runScenario("corridor_wedge", "cbf", out);
  std::ifstream f(out / "formation_events.csv");
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "t_s,event,from,to,free_width_m");
  std::size_t narrow = 0, wide = 0;
  std::string last = "wide";
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    ASSERT_EQ(c.size(), 5u) << line;
    const double w = std::stod(c[4]);
    if (c[1] == "narrow") {
      ++narrow;
      EXPECT_LT(w, 2.0) << line;
      EXPECT_EQ(c[3], "column") << line;
    } else {
      ++wide;
      EXPECT_EQ(c[1], "wide") << line;
      EXPECT_GT(w, 2.5) << line;
      EXPECT_EQ(c[3], "") << line;
    }
    EXPECT_NE(c[1], last) << "two " << c[1] << " in a row: " << line;
    last = c[1];
  }
  // It goes back to the wedge only once the leader has driven the column's
  // length with the way wide, so the clutter keeps it a column for long.
  EXPECT_GE(narrow, 1u);
  EXPECT_GE(wide, 1u);
  ASSERT_TRUE(s["leader"]["navigation_finished_at_s"].is_number());
  const double done = s["leader"]["navigation_finished_at_s"].get<double>();
  for (const json& fl : s["followers"]) {
    ASSERT_TRUE(fl["settle_time_s"].is_number()) << fl["name"];
    EXPECT_LT(fl["settle_time_s"].get<double>(), done + 20.0) << fl["name"];
    EXPECT_LT(fl["final_error_m"].get<double>(), 0.05) << fl["name"];
  }
}

// Random clutter: the layout follows the seed (other seed, other boxes:
// other results) and the barrier filter keeps the run collision-free on a
// few layouts (the full study is config/studies/random_clutter.ini).
TEST(ClutterScenarios, RandomLayoutsFollowTheSeed) {
  std::vector<double> rms;
  for (int seed : {1, 2, 3}) {
    const json s =
        runScenario("clutter_random", "cbf",
                    formsim::test::scratch("random" + std::to_string(seed)),
                    {"--seed", std::to_string(seed)});
    EXPECT_EQ(s["collisions"], 0) << "seed " << seed;
    EXPECT_EQ(s["leader"]["waypoints_reached"], 2) << "seed " << seed;
    rms.push_back(s["followers"][0]["rms_error_m"].get<double>());
  }
  EXPECT_NE(rms[0], rms[1]);
  EXPECT_NE(rms[1], rms[2]);
}

// The robustness studies' base formation (config/studies/formation3.ini,
// open space) under their harshest link conditions, with and without the
// barrier filter on every follower (and a laser on every robot): in open
// space the filter must cost nothing — no collision, RMS error and settle
// time as without it (no regression of the link and estimator studies).
class OpenSpace : public ::testing::TestWithParam<const char*> {};

TEST_P(OpenSpace, BarrierFilterChangesNothingAwayFromObstacles) {
  const std::string link = GetParam();
  const auto once = [&](bool cbf) {
    const std::string tag = "open_" + std::to_string(cbf) + "_" +
                            link.substr(5, link.find('=') - 5);
    const fs::path out = formsim::test::scratch(tag);
    std::vector<std::string> argv{kApp,
                                  kSrc + "/config/studies/formation3.ini",
                                  "--quiet",
                                  "--out",
                                  out.string(),
                                  "--set",
                                  link,
                                  "--set",
                                  "output.plots=false",
                                  "--set",
                                  "output.rawlog=false",
                                  "--set",
                                  "output.simplemap=false",
                                  "--set",
                                  "output.gridmap=false",
                                  "--set",
                                  "output.octomap=false",
                                  "--set",
                                  "output.scene3d=false",
                                  "--set",
                                  "output.metrics_csv=false",
                                  "--set",
                                  "output.trajectories_csv=false"};
    if (cbf)
      for (const char* f : {"fol1", "fol2", "fol3"}) {
        argv.push_back("--set");
        argv.push_back(std::string(f) + ".filters=cbf saturation");
      }
    argv.push_back("--set");
    argv.push_back(std::string("laser.carriers=") + (cbf ? "all" : "leader"));
    const auto r = formsim::test::run(argv, tag);
    EXPECT_EQ(r.code, 0) << r.err;
    return json::parse(formsim::test::slurp(out / "summary.json"));
  };
  const json plain = once(false), filtered = once(true);
  EXPECT_EQ(filtered["collisions"], 0);
  for (std::size_t i = 0; i < 3; ++i) {
    const json &a = plain["followers"][i], &b = filtered["followers"][i];
    EXPECT_NEAR(b["rms_error_m"].get<double>(), a["rms_error_m"].get<double>(),
                0.1 * a["rms_error_m"].get<double>() + 0.01)
        << link << " " << a["name"];
    EXPECT_EQ(a["settle_time_s"].is_null(), b["settle_time_s"].is_null());
    if (a["settle_time_s"].is_number() && b["settle_time_s"].is_number()) {
      EXPECT_NEAR(b["settle_time_s"].get<double>(),
                  a["settle_time_s"].get<double>(), 10.0)
          << link << " " << a["name"];
    }
    EXPECT_EQ(b["deadlocks"], 0) << link << " " << a["name"];
  }
}

INSTANTIATE_TEST_SUITE_P(HarshestLinks, OpenSpace,
                         ::testing::Values("link.drop_probability=0.6",
                                           "link.position_noise_m=0.1",
                                           "link.latency_s=0.3"));

}  // namespace
