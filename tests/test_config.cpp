// Strict .ini loading: types, ranges, unknown sections/keys, overrides, and
// the messages users see (they must name file, section, key and value).
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/formation/controller.h"
#include "formsim/run/run.h"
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
  for (const auto& e : sc.extra_leaders) known.push_back(e.name);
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
[link]
rate_hz = $eval{2*5}
)");
  EXPECT_DOUBLE_EQ(sc.link.rate_hz, 10.0);
  EXPECT_EQ(load("[scenario]\nfollowers = f1\n"
                 "name =         // empty text value, comment only (MRPT "
                 "would read the comment)\n[f1]\n")
                .scenario.name,
            "");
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
  std::string msg =
      errorOf("[scenario]\nfollowers = f1\n[f1]\ncontroller = pid\n");
  EXPECT_NE(msg.find("lyapunov, feedback_linearization"), std::string::npos)
      << msg;
  msg = errorOf("[scenario]\nfollowers = f1\n[f1]\nestimator = kalman\n");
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

// [scenario] extra_leaders: more leaders, each a section with [leader]'s
// keys, that followers may follow; robots are indexed leader, followers,
// extra leaders.
TEST(Config, ExtraLeaders) {
  const char* two = R"(
[scenario]
followers     = a b
extra_leaders = head
[leader]
v_mps = 0.1
[head]
x_m       = 3
y_m       = -4
theta_rad = 1.5
driver    = constant
v_mps     = 0.2
[a]
[b]
leader = head
)";
  const auto sc = load(two);
  ASSERT_EQ(sc.extra_leaders.size(), 1u);
  EXPECT_EQ(sc.extra_leaders[0].name, "head");
  EXPECT_EQ(sc.extra_leaders[0].params.start.y, -4.0);
  EXPECT_EQ(sc.extra_leaders[0].params.trajectory.v_mps, 0.2);
  EXPECT_EQ(formsim::sim::robotCount(sc), 4u);
  EXPECT_EQ(formsim::sim::robotName(sc, 3), "head");
  EXPECT_EQ(formsim::sim::robotStart(sc, 3).theta, 1.5);
  EXPECT_NE(formsim::sim::leaderParams(sc, 3), nullptr);
  EXPECT_EQ(formsim::sim::leaderParams(sc, 1), nullptr);

  const auto err = [&](const std::string& from, const std::string& to) {
    std::string text = two;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return errorOf(text.replace(at, from.size(), to));
  };
  // A missing section, a clash with a follower or 'leader', a bad name.
  std::string msg = err("[head]", "[other]");
  EXPECT_NE(msg.find("a section [head] for leader 'head'"), std::string::npos)
      << msg;
  msg = err("extra_leaders = head", "extra_leaders = a");
  EXPECT_NE(msg.find("[scenario] extra_leaders = 'a'"), std::string::npos)
      << msg;
  msg = err("extra_leaders = head", "extra_leaders = leader");
  EXPECT_NE(msg.find("not 'leader'"), std::string::npos) << msg;
  msg = err("extra_leaders = head", "extra_leaders = 9head");
  EXPECT_NE(msg.find("a robot name"), std::string::npos) << msg;
  msg = err("extra_leaders = head", "extra_leaders = head head");
  EXPECT_NE(msg.find("unique leader names"), std::string::npos) << msg;
  // Its section is checked like [leader]'s: keys, bounds, dead keys.
  msg = err("driver    = constant", "driver    = warp");
  EXPECT_NE(msg.find("[head] driver"), std::string::npos) << msg;
  msg = err("driver    = constant", "driver = constant\nturn_radius_m = 2");
  EXPECT_NE(msg.find("[head] turn_radius_m"), std::string::npos) << msg;
  msg = err("driver    = constant", "driver = reactive_nav");
  EXPECT_NE(msg.find("[head] nav_waypoints_m"), std::string::npos) << msg;
  msg = err("driver    = constant",
            "driver = reactive_nav\nnav_waypoints_m = 1 1");
  EXPECT_NE(msg.find("'head' among the carriers"), std::string::npos) << msg;
  // Followers, carriers and fault lists may name it; a typo is an error.
  msg = err("leader = head", "leader = heed");
  EXPECT_NE(msg.find("an extra leader"), std::string::npos) << msg;
  EXPECT_NO_THROW(load(std::string(two) + "[laser]\ncarriers = head\n"));
  msg = errorOf(std::string(two) + "[laser]\ncarriers = heed\n");
  EXPECT_NE(msg.find("extra_leaders"), std::string::npos) << msg;
}

TEST(Config, PhysicsStepMustDivideControlPeriod) {
  const std::string msg = errorOf(
      "[scenario]\nfollowers = f1\ncontrol_rate_hz = 100\n"
      "physics_dt_s = 0.003\n[f1]\n");
  EXPECT_NE(msg.find("physics_dt_s"), std::string::npos) << msg;
}

TEST(Config, RobotsAreCapped) {
  // 10 001 robots: refused before any follower section is looked for.
  std::string names;
  for (int i = 1; i <= 10000; ++i) names += " f" + std::to_string(i);
  const std::string msg = errorOf("[scenario]\nfollowers =" + names + "\n");
  EXPECT_NE(msg.find("at most 10000 robots"), std::string::npos)
      << msg.substr(0, 300);
  EXPECT_NE(msg.find("followers"), std::string::npos) << msg.substr(0, 300);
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
  formsim::run::writeReferenceConfig(os);
  std::ifstream f(std::string(FORMSIM_SOURCE_DIR) + "/config/reference.ini");
  ASSERT_TRUE(f) << "config/reference.ini missing";
  std::stringstream committed;
  committed << f.rdbuf();
  EXPECT_EQ(committed.str(), os.str())
      << "config/reference.ini is stale: regenerate it with\n"
         "  formsim --write-reference config/reference.ini";
  // It documents every key with a unit and default and loads as a scenario.
  const auto cfg = formsim::run::loadRunConfig(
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

// ---------------------------------------------------------- strictness ----

namespace {

/// The InputError message of parsing `text` (no scenario loading).
std::string parseError(const std::string& text) {
  try {
    IniDocument::fromString(text, "strict.ini");
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError for:\n" << text;
  return {};
}

/// A fresh directory (mkdtemp) removed at scope exit.
class ScratchDir {
 public:
  ScratchDir() {
    std::string t =
        (std::filesystem::temp_directory_path() / "formsim_test_config.XXXXXX")
            .string();
    if (!::mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
    path_ = t;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

bool has(const std::string& msg, const std::string& part) {
  return msg.find(part) != std::string::npos;
}

}  // namespace

TEST(ConfigStrict, NulByteIsAnErrorWithItsLine) {
  const std::string msg =
      parseError(std::string("[a]\nx = 1\ny = 2\0 3\n[b]\n", 20));
  EXPECT_TRUE(has(msg, "strict.ini:3")) << msg;
  EXPECT_TRUE(has(msg, "NUL")) << msg;
}

TEST(ConfigStrict, InvalidUtf8IsAnErrorWithItsLine) {
  for (const std::string bad : {"\xff", "\xc3", "\xc0\xaf", "\xed\xa0\x80",
                                "\xf4\x90\x80\x80", "\xe2\x82"}) {
    const std::string msg = parseError("[a]\n\nname = x" + bad + "y\n");
    EXPECT_TRUE(has(msg, "strict.ini:3")) << msg;
    EXPECT_TRUE(has(msg, "UTF-8")) << msg;
  }
  // Valid UTF-8 is fine.
  EXPECT_NO_THROW(IniDocument::fromString(
      "[a]\nname = caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80\n", "ok.ini"));
}

TEST(ConfigStrict, LoneCrIsAnErrorCrlfIsFine) {
  std::string msg = parseError("[scenario]\rfollowers = f1\r[f1]\r");
  EXPECT_TRUE(has(msg, "strict.ini:1")) << msg;
  EXPECT_TRUE(has(msg, "CR")) << msg;
  msg = parseError("[a]\nx = 1\ny = 2\rz = 3\n");
  EXPECT_TRUE(has(msg, "strict.ini:3")) << msg;
  const auto sc = load("[scenario]\r\nfollowers = f1\r\n[f1]\r\nx_m = -3\r\n");
  EXPECT_DOUBLE_EQ(sc.followers[0].start.x, -3.0);
}

TEST(ConfigStrict, DuplicateKeysAndSectionsNameBothLines) {
  std::string msg = parseError("[leader]\nx_m = 1\n\nX_M = 2\n");
  EXPECT_TRUE(has(msg, "strict.ini:4")) << msg;
  EXPECT_TRUE(has(msg, "line 2")) << msg;
  EXPECT_TRUE(has(msg, "[leader]")) << msg;
  EXPECT_TRUE(has(msg, "x_m")) << msg;
  msg = parseError("[leader]\nx_m = 1\n[f1]\n[ Leader ]\ny_m = 2\n");
  EXPECT_TRUE(has(msg, "strict.ini:4")) << msg;
  EXPECT_TRUE(has(msg, "line 1")) << msg;
  EXPECT_TRUE(has(msg, "[leader]")) << msg;
  // The same key in two sections is fine; so is an override of a file key.
  auto doc = IniDocument::fromString("[a]\nx = 1\n[b]\nx = 2\n", "ok.ini");
  doc.applyOverride("a.x=3");
  EXPECT_EQ(doc.take("a", "x").value_or(""), "3");
}

TEST(ConfigStrict, LinesThatAreNotKeyValueAreErrors) {
  std::string msg = parseError("[leader]\njunk\n");
  EXPECT_TRUE(has(msg, "strict.ini:2")) << msg;
  EXPECT_TRUE(has(msg, "[leader]")) << msg;
  EXPECT_TRUE(has(msg, "junk")) << msg;
  msg = parseError("[leader]\n= 5\n");
  EXPECT_TRUE(has(msg, "strict.ini:2")) << msg;
  EXPECT_TRUE(has(msg, "key name")) << msg;
  msg = parseError("[a]\n  =5\n");
  EXPECT_TRUE(has(msg, "strict.ini:2")) << msg;
  msg = parseError("@define\n[a]\n");
  EXPECT_TRUE(has(msg, "strict.ini:1")) << msg;
  EXPECT_TRUE(has(msg, "@define")) << msg;
  msg = parseError("[a]\n@define   \t\nx = 1\n");
  EXPECT_TRUE(has(msg, "strict.ini:2")) << msg;
  msg = parseError("@include other.ini\n");
  EXPECT_TRUE(has(msg, "strict.ini:1")) << msg;
  msg = parseError("[]\nx = 1\n");
  EXPECT_TRUE(has(msg, "strict.ini:1")) << msg;
  // An empty @define value is fine (MRPT's own syntax).
  EXPECT_NO_THROW(IniDocument::fromString("@define EMPTY\n[a]\n", "ok.ini"));
}

TEST(ConfigStrict, HexInfNanAreNotNumbers) {
  for (const char* v :
       {"0x10", "0x1p3", "0X1P-2", "inf", "-inf", "nan", "infinity", "1e999"}) {
    const std::string msg =
        errorOf(std::string(kMinimal) + "[lyapunov]\nk1 = " + v + "\n");
    EXPECT_TRUE(has(msg, "[lyapunov] k1")) << v << ": " << msg;
    EXPECT_TRUE(has(msg, "a number")) << v << ": " << msg;
  }
  const std::string msg =
      errorOf(std::string(kMinimal) + "[leader]\nnav_waypoints_m = 1 0x2\n");
  EXPECT_TRUE(has(msg, "nav_waypoints_m")) << msg;
}

TEST(ConfigStrict, EvalLoopsAreRejectedBeforeMrptRunsThem) {
  for (const char* e :
       {"var x := 0; repeat x += 1; until (x > 1e18); 5",
        "var x := 0; while (x < 1e18) { x += 1 }; 5",
        "for (var i := 0; i < 1e18; i += 1) { 1 }; 5", "WHILE (1) 1"}) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string msg =
        parseError(std::string("[a]\n\nx = $eval{") + e + "}\n");
    EXPECT_LT(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count(),
        1.0);
    EXPECT_TRUE(has(msg, "strict.ini:3")) << msg;
    EXPECT_TRUE(has(msg, "loops")) << msg;
  }
  // In a @define too (MRPT evaluates those at once).
  EXPECT_TRUE(has(parseError("@define X $eval{repeat 1; until (0)}\n"),
                  "strict.ini:1"));
  // Deep nesting and very long expressions.
  EXPECT_TRUE(has(parseError("[a]\nx = $eval{" + std::string(5000, '(') + "1" +
                             std::string(5000, ')') + "}\n"),
                  "strict.ini:2"));
  EXPECT_TRUE(has(parseError("[a]\nx = $eval{" + std::string(40, '(') + "1" +
                             std::string(40, ')') + "}\n"),
                  "nested"));
  // Words that merely contain a loop keyword are fine.
  auto doc = IniDocument::fromString(
      "@define format 2\n[a]\nx = $eval{format*3 + floor(2.5)}\n", "ok.ini");
  double v = 0;
  ASSERT_TRUE(formsim::config::parseReal(doc.take("a", "x").value_or(""), v));
  EXPECT_DOUBLE_EQ(v, 8.0);
}

TEST(ConfigStrict, DefineExpansionIsBounded) {
  // 1 MiB define expanded 100 times would be 100 MiB of text.
  std::string text = "@define BIG " + std::string(1 << 20, 'x') + "\n[a]\n";
  for (int i = 0; i < 100; ++i) text += "k" + std::to_string(i) + " = ${BIG}\n";
  const std::string msg = parseError(text);
  EXPECT_TRUE(has(msg, "64 MiB")) << msg.substr(0, 300);
  EXPECT_TRUE(has(msg, "strict.ini:")) << msg.substr(0, 300);
}

TEST(ConfigStrict, TheEnvironmentIsNoInput) {
  // $env{...} would make the run depend on who runs it (and put their
  // home directory into summary.json).
  const std::string msg =
      parseError("[scenario]\nname = x\nworld = $env{HOME}/w.ini\n");
  EXPECT_TRUE(has(msg, "strict.ini:3")) << msg;
  EXPECT_TRUE(has(msg, "$env{")) << msg;
  EXPECT_TRUE(has(msg, "environment")) << msg;
}

TEST(ConfigStrict, ASelfReferentialDefineIsAnError) {
  const std::string msg = parseError("@define X ${X}/a\n[a]\nk = ${X}\n");
  EXPECT_TRUE(has(msg, "strict.ini:1")) << msg;
  EXPECT_TRUE(has(msg, "${X}")) << msg;
}

TEST(ConfigStrict, ABadEvalNamesItsLine) {
  // MRPT's parser fails on the whole text; the line is found again.
  const std::string msg = parseError("[a]\nk = 1\n\nx = $eval{\"abc\"}\n");
  EXPECT_TRUE(has(msg, "strict.ini:4")) << msg;
  EXPECT_TRUE(has(msg, "Error compiling expression")) << msg;
  EXPECT_FALSE(has(msg, "==== MRPT exception")) << msg;
}

TEST(ConfigStrict, LongValuesAndKeysAreTruncatedInMessages) {
  const std::string key(1 << 20, 'k');
  std::string msg = parseError("[a]\n" + key + "\n");
  EXPECT_LT(msg.size(), 400u) << msg.substr(0, 400);
  EXPECT_TRUE(has(msg, "\u2026")) << msg;
  msg = parseError("[a]\n" + key + " = 1\n" + key + " = 2\n");
  EXPECT_LT(msg.size(), 600u) << msg.substr(0, 600);
  EXPECT_TRUE(has(msg, "strict.ini:3")) << msg;
  msg = errorOf(std::string(kMinimal) +
                "[lyapunov]\nk1 = " + std::string(100000, '9') + "x\n");
  EXPECT_LT(msg.size(), 400u) << msg.substr(0, 400);
  EXPECT_TRUE(has(msg, "[lyapunov] k1")) << msg;
  msg = errorOf(std::string(kMinimal) + "[" + std::string(5000, 's') +
                "]\nk = 1\n");
  EXPECT_LT(msg.size(), 1000u) << msg.substr(0, 1000);
}

TEST(ConfigStrict, ConfigMustBeABoundedRegularFile) {
  for (const char* dev : {"/dev/zero", "/dev/null", "/dev/urandom"}) {
    try {
      IniDocument::fromFile(dev);
      ADD_FAILURE() << dev;
    } catch (const InputError& e) {
      EXPECT_TRUE(has(e.what(), dev)) << e.what();
      EXPECT_TRUE(has(e.what(), "regular")) << e.what();
    }
  }
  ScratchDir dir;
  const std::string fifo = dir.file("fifo.ini");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    IniDocument::fromFile(fifo);  // would block for ever if opened
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_TRUE(has(e.what(), "fifo.ini")) << e.what();
  }
  const std::string big = dir.file("big.ini");
  {
    std::ofstream f(big, std::ios::binary);
    f << "[a]\n";
    f.seekp((std::streamoff{16} << 20) + 10);
    f << "x = 1\n";
  }
  try {
    IniDocument::fromFile(big);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_TRUE(has(e.what(), "16 MiB")) << e.what();
  }
  try {
    IniDocument::fromFile(dir.file(""));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_TRUE(has(e.what(), "directory")) << e.what();
  }
}

TEST(ConfigStrict, EveryShippedIniStillParses) {
  namespace fs = std::filesystem;
  const fs::path src(FORMSIM_SOURCE_DIR);
  int n = 0;
  for (const char* dir :
       {"config", "config/studies", "worlds", "share/formsim", "tests/data"})
    for (const auto& e : fs::directory_iterator(src / dir))
      if (e.path().extension() == ".ini") {
        EXPECT_NO_THROW(IniDocument::fromFile(e.path().string())) << e.path();
        ++n;
      }
  EXPECT_GT(n, 20);
}
