// Strict .ini loading: types, ranges, unknown sections/keys, overrides, and
// the messages users see (they must name file, section, key and value).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "formsim/config/ini.h"
#include "formsim/formation/controller.h"
#include "formsim/core/error.h"
#include "formsim/io/run.h"
#include "formsim/sim/scenario.h"

using formsim::InputError;
using formsim::config::IniDocument;

namespace {

const char* kMinimal = R"(
[scenario]
followers = f1
[f1]
x_m = -2
)";

formsim::sim::Scenario load(const std::string& text,
                            const std::vector<std::string>& sets = {}) {
  auto doc = IniDocument::fromString(text, "test.ini");
  for (const auto& s : sets) doc.applyOverride(s);
  auto sc = formsim::sim::loadScenario(doc);
  std::vector<std::string> known = formsim::sim::scenarioSections();
  for (const auto& f : sc.followers) known.push_back(f.name);
  doc.checkAllConsumed(known);
  return sc;
}

/// Loads and returns the error message; fails the test if it loads.
std::string errorOf(const std::string& text,
                    const std::vector<std::string>& sets = {}) {
  try {
    load(text, sets);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError for:\n" << text;
  return {};
}

}  // namespace

TEST(Config, MinimalScenarioTakesDefaults) {
  const auto sc = load(kMinimal);
  ASSERT_EQ(sc.followers.size(), 1u);
  EXPECT_EQ(sc.followers[0].name, "f1");
  EXPECT_DOUBLE_EQ(sc.followers[0].start.x, -2.0);
  EXPECT_DOUBLE_EQ(
      sc.components.get<formsim::formation::LyapunovParams>("lyapunov").k1,
      5.0);
  EXPECT_EQ(sc.followers[0].controller, "lyapunov");
  EXPECT_EQ(sc.followers[0].leader, "leader");
}

TEST(Config, MrptSyntaxWorks) {
  // @define, ${var} and $eval{} are MRPT's; comments with '=' are comments.
  const auto sc = load(R"(
@define GAIN 7
// a comment with k1 = 3 in it
[scenario]
followers = f1
[f1]
bearing_rad = $eval{pi/2}
[lyapunov]
k1 = ${GAIN}   // trailing comment
[scenario]
name =         // empty text value, comment only (MRPT would read the comment)
)");
  EXPECT_EQ(sc.scenario.name, "");
  // An empty number is not a number.
  EXPECT_NE(errorOf(std::string(kMinimal) + "[lyapunov]\nk2 =   // none\n")
                .find("[lyapunov] k2 = ''"),
            std::string::npos);
  EXPECT_DOUBLE_EQ(
      sc.components.get<formsim::formation::LyapunovParams>("lyapunov").k1,
      7.0);
  EXPECT_NEAR(sc.followers[0].slot.bearing_rad, M_PI / 2, 1e-6);
}

TEST(Config, NonPositiveGainIsRejectedWithFullContext) {
  const std::string msg =
      errorOf(std::string(kMinimal) + "[lyapunov]\nk1 = -1\n");
  EXPECT_NE(msg.find("test.ini"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[lyapunov]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("k1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'-1'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("> 0"), std::string::npos) << msg;
  EXPECT_NE(errorOf(std::string(kMinimal) + "[lyapunov]\nk2 = 0\n").find("k2"),
            std::string::npos);
}

TEST(Config, GammaOutsideOpenUnitIntervalIsRejected) {
  for (const char* g : {"0", "1", "1.5", "-0.2"}) {
    const std::string msg =
        errorOf(std::string(kMinimal) + "[svsf]\ngamma = " + g + "\n");
    EXPECT_NE(msg.find("gamma"), std::string::npos) << msg;
    EXPECT_NE(msg.find("(0, 1)"), std::string::npos) << msg;
  }
}

TEST(Config, WrongTypesAreRejected) {
  EXPECT_NE(errorOf(std::string(kMinimal) + "[lyapunov]\nk1 = fast\n")
                .find("a number"),
            std::string::npos);
  EXPECT_NE(
      errorOf(std::string(kMinimal) + "[lyapunov]\nk1 = 5 m\n").find("'5 m'"),
      std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "[saturation]\nenabled = maybe\n")
                .find("boolean"),
            std::string::npos);
  EXPECT_NE(
      errorOf("[scenario]\nfollowers = f1\nseed = 1.5\n[f1]\n").find("integer"),
      std::string::npos);
  EXPECT_NE(errorOf(std::string(kMinimal) + "[link]\nrate_hz = nan\n")
                .find("rate_hz"),
            std::string::npos);
}

TEST(Config, NegativeSeparationIsRejected) {
  const std::string msg =
      errorOf("[scenario]\nfollowers = f1\n[f1]\nseparation_m = -1\n");
  EXPECT_NE(msg.find("[f1] separation_m = '-1'"), std::string::npos) << msg;
}

TEST(Config, UnknownNamesAreRejected) {
  std::string msg = errorOf(std::string(kMinimal) + "[f1]\ncontroller = pid\n");
  EXPECT_NE(msg.find("lyapunov, feedback_linearization"), std::string::npos)
      << msg;
  msg = errorOf(std::string(kMinimal) + "[f1]\nestimator = kalman\n");
  EXPECT_NE(msg.find("svsf, ekf, raw"), std::string::npos) << msg;
}

TEST(Config, UnknownSectionAndKeyAreErrors) {
  std::string msg = errorOf(std::string(kMinimal) + "[lyapunof]\nk1 = 2\n");
  EXPECT_NE(msg.find("unknown section [lyapunof]"), std::string::npos) << msg;
  msg = errorOf(std::string(kMinimal) + "[lyapunov]\nk3 = 2\n");
  EXPECT_NE(msg.find("[lyapunov] k3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown key"), std::string::npos) << msg;
}

TEST(Config, ValuesContinueOverBackslashedLines) {
  // As in MRPT's own configs; line numbers after the value stay right.
  const std::string text = std::string(kMinimal) +
                           "[leader]\n"
                           "driver = reactive_nav\n"
                           "nav_waypoints_m = 1 2, \\\n"
                           "                  3 4, \\\n"
                           "   5 6\n"
                           "nav_rate_hz = 10\n";
  const auto sc = load(text);
  EXPECT_EQ(sc.leader.nav.waypoints_m, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_DOUBLE_EQ(sc.leader.nav.rate_hz, 10.0);
  const std::string msg = errorOf(text + "not ini\n");
  EXPECT_NE(msg.find("test.ini:12"), std::string::npos) << msg;
  EXPECT_NE(errorOf(std::string(kMinimal) + "[leader]\nx_m = 1 \\\n")
                .find("file ends"),
            std::string::npos);
}

TEST(Config, GarbageLinesAreErrors) {
  const std::string msg = errorOf(std::string(kMinimal) + "this is not ini\n");
  EXPECT_NE(msg.find("test.ini:6"), std::string::npos) << msg;
}

TEST(Config, FollowerWiring) {
  EXPECT_NE(errorOf("[scenario]\nfollowers = f1 f2\n[f1]\n").find("[f2]"),
            std::string::npos);
  EXPECT_NE(errorOf("[scenario]\nfollowers = f1\n[f1]\nleader = ghost\n")
                .find("ghost"),
            std::string::npos);
  EXPECT_NE(errorOf("[scenario]\nfollowers = a b\n[a]\nleader = b\n[b]\n"
                    "leader = a\n")
                .find("cycle"),
            std::string::npos);
  EXPECT_NE(errorOf("[scenario]\nfollowers = a a\n[a]\n").find("unique"),
            std::string::npos);
  EXPECT_NE(errorOf("[scenario]\nfollowers = svsf\n[svsf]\n").find("followers"),
            std::string::npos);
  // A chain is fine.
  const auto sc = load("[scenario]\nfollowers = a b\n[a]\n[b]\nleader = a\n");
  EXPECT_EQ(sc.followers[1].leader, "a");
}

TEST(Config, PhysicsStepMustDivideControlPeriod) {
  const std::string msg =
      errorOf(std::string(kMinimal) +
              "[scenario]\ncontrol_rate_hz = 100\nphysics_dt_s = 0.003\n");
  EXPECT_NE(msg.find("physics_dt_s"), std::string::npos) << msg;
}

TEST(Config, OverridesApplyAndAreNamedInErrors) {
  const auto sc = load(kMinimal, {"lyapunov.k1=9", "f1.x_m = 4"});
  EXPECT_DOUBLE_EQ(
      sc.components.get<formsim::formation::LyapunovParams>("lyapunov").k1,
      9.0);
  EXPECT_DOUBLE_EQ(sc.followers[0].start.x, 4.0);
  std::string msg = errorOf(kMinimal, {"lyapunov.k1=-3"});
  EXPECT_EQ(msg.rfind("--set:", 0), 0u) << msg;
  msg = errorOf(kMinimal, {"lyapunov.kk=3"});
  EXPECT_NE(msg.find("kk"), std::string::npos) << msg;
  EXPECT_THROW(load(kMinimal, {"no_dot_here=3"}), InputError);
  EXPECT_THROW(load(kMinimal, {"lyapunov.k1"}), InputError);
}

TEST(Config, MissingFileIsAnInputError) {
  try {
    IniDocument::fromFile("/nonexistent/formsim.ini");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/formsim.ini"),
              std::string::npos);
  }
}

TEST(Config, FormatRealRoundTrips) {
  for (double v : {0.1, 1.0 / 3.0, 6.666666666666667, 1e-9, 30.0, -2.5}) {
    EXPECT_EQ(std::stod(formsim::config::formatReal(v)), v);
  }
  EXPECT_EQ(formsim::config::formatReal(30.0), "30");
}

TEST(ReferenceConfig, IsCurrentAndLoads) {
  std::ostringstream os;
  formsim::io::writeReferenceConfig(os);
  std::ifstream f(std::string(FORMSIM_SOURCE_DIR) + "/config/reference.ini");
  ASSERT_TRUE(f) << "config/reference.ini missing";
  std::stringstream committed;
  committed << f.rdbuf();
  EXPECT_EQ(committed.str(), os.str())
      << "config/reference.ini is stale: regenerate it with\n"
         "  formsim --write-reference config/reference.ini";
  // It documents every key with a unit and default and loads as a scenario.
  const auto cfg = formsim::io::loadRunConfig(
      std::string(FORMSIM_SOURCE_DIR) + "/config/reference.ini", {}, nullptr);
  EXPECT_EQ(cfg.scenario.followers.size(), 1u);
  std::istringstream is(os.str());
  std::string line;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '/' || line[0] == '[') continue;
    EXPECT_NE(line.find(" // "), std::string::npos) << line;
    EXPECT_NE(line.find(" ["), std::string::npos) << line;
  }
}
