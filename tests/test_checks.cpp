// libs/sim checks.cpp: values each key accepts but the simulation, MRPT or
// ODE cannot take are rejected, naming the section and key; every shipped
// scenario and every cell of every shipped study passes.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/sim/checks.h"
#include "formsim/sim/scenario.h"
#include "formsim/sweep/study.h"

namespace fs = std::filesystem;
using formsim::InputError;
using formsim::config::IniDocument;

namespace {

const std::string kSrc = FORMSIM_SOURCE_DIR;

void loadAndCheck(IniDocument& doc) {
  const auto sc = formsim::sim::loadScenario(doc);
  formsim::sim::checkScenarioSafety(sc, doc);
}

/// The reference scenario with `sets` applied; the safety check's error.
InputError errorOf(const std::vector<std::string>& sets) {
  auto doc = IniDocument::fromFile(kSrc + "/config/reference.ini");
  for (const auto& s : sets) doc.applyOverride(s);
  try {
    loadAndCheck(doc);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << ::testing::PrintToString(sets);
  return InputError("accepted");
}

void expectRejected(const std::string& set, const std::string& section,
                    const std::string& key, const std::string& needle) {
  const InputError e = errorOf({set});
  const std::string msg = e.what();
  EXPECT_EQ(e.section(), section) << set << ": " << msg;
  EXPECT_EQ(e.key(), key) << set << ": " << msg;
  EXPECT_NE(msg.find("[" + section + "] " + key), std::string::npos)
      << set << ": " << msg;
  EXPECT_NE(msg.find(needle), std::string::npos) << set << ": " << msg;
  EXPECT_EQ(msg.rfind("--set", 0), 0u) << msg;  // names the origin
}

}  // namespace

TEST(ScenarioSafety, ShippedScenariosPass) {
  int n = 0;
  for (const char* dir : {"/config", "/config/studies"})
    for (const auto& e : fs::directory_iterator(kSrc + dir)) {
      if (e.path().extension() != ".ini") continue;
      SCOPED_TRACE(e.path().string());
      auto doc = IniDocument::fromFile(e.path().string());
      if (doc.hasSection("study")) continue;  // a study, not a scenario
      EXPECT_NO_THROW(loadAndCheck(doc));
      ++n;
    }
  EXPECT_GE(n, 8);
}

TEST(ScenarioSafety, EveryCellOfTheShippedStudiesPasses) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kSrc + "/config/studies")) {
    if (e.path().extension() != ".ini" ||
        !IniDocument::fromFile(e.path().string()).hasSection("study"))
      continue;
    SCOPED_TRACE(e.path().string());
    const auto st = formsim::sweep::loadStudy(e.path().string());
    for (const auto& cell : st.cells) {
      auto doc = IniDocument::fromFile(st.base_path);
      for (const auto& o : cell.overrides) doc.applyOverride(o);
      EXPECT_NO_THROW(loadAndCheck(doc))
          << ::testing::PrintToString(cell.overrides);
      ++n;
    }
  }
  EXPECT_GT(n, 10);
}

TEST(ScenarioSafety, PhysicsStepWithinASaneRange) {
  expectRejected("scenario.physics_dt_s=1e-300", "scenario", "physics_dt_s",
                 "[1e-05, 0.05]");
  // 0.1 s divides a 10 Hz control period but is not a sane physics step.
  const InputError e =
      errorOf({"scenario.control_rate_hz=10", "scenario.physics_dt_s=0.1"});
  EXPECT_EQ(e.key(), "physics_dt_s") << e.what();
}

TEST(ScenarioSafety, RatesSampledOnTheControlClockAreAtMostItsRate) {
  for (const char* r : {"1e12", "101", "1e300"}) {
    expectRejected(std::string("link.rate_hz=") + r, "link", "rate_hz",
                   "control_rate_hz = 100");
    expectRejected(std::string("laser.rate_hz=") + r, "laser", "rate_hz",
                   "control_rate_hz = 100");
  }
  expectRejected("metrics.clearance_rate_hz=1e9", "metrics",
                 "clearance_rate_hz", "control_rate_hz");
  // Equal to the control rate is fine.
  auto doc = IniDocument::fromFile(kSrc + "/config/reference.ini");
  doc.applyOverride("link.rate_hz=100");
  doc.applyOverride("laser.rate_hz=100");
  EXPECT_NO_THROW(loadAndCheck(doc));
}

TEST(ScenarioSafety, StartPositionsAndSpeedsWithinDocumentedBounds) {
  expectRejected("leader.x_m=1e6", "leader", "x_m", "1e4 m");
  expectRejected("follower1.y_m=-1e308", "follower1", "y_m", "1e4 m");
  expectRejected("follower1.x_m=10000.5", "follower1", "x_m", "1e4 m");
  expectRejected("leader.theta_rad=1e300", "leader", "theta_rad", "100 rad");
  expectRejected("follower1.separation_m=1e300", "follower1", "separation_m",
                 "1e4 m");
  expectRejected("leader.v_mps=1e308", "leader", "v_mps", "10 m/s");
  expectRejected("leader.w_radps=-1e9", "leader", "w_radps", "100 rad/s");
  const InputError e = errorOf(
      {"leader.driver=reactive_nav", "leader.nav_waypoints_m=1 2 3 1e9"});
  EXPECT_EQ(e.key(), "nav_waypoints_m") << e.what();
  // The bound itself is accepted.
  auto doc = IniDocument::fromFile(kSrc + "/config/reference.ini");
  doc.applyOverride("leader.x_m=10000");
  doc.applyOverride("follower1.y_m=-10000");
  EXPECT_NO_THROW(loadAndCheck(doc));
}

TEST(ScenarioSafety, LaserRangeAndOtherHugeNumbersAreRejected) {
  // range_max_m is bounded by its own key range (MRPT asserts beyond).
  for (const char* v : {"1e308", "100.5"}) {
    auto doc = IniDocument::fromFile(kSrc + "/config/reference.ini");
    doc.applyOverride(std::string("laser.range_max_m=") + v);
    try {
      formsim::sim::loadScenario(doc);
      ADD_FAILURE() << v;
    } catch (const InputError& e) {
      EXPECT_EQ(e.key(), "range_max_m") << e.what();
      EXPECT_NE(std::string(e.what()).find("100]"), std::string::npos)
          << e.what();
    }
  }
  expectRejected("laser.range_min_m=50", "laser", "range_min_m", "range_max_m");
  expectRejected("link.position_noise_m=1e300", "link", "position_noise_m",
                 "1e6");
  expectRejected("ekf.q_xy_m2ps=1e300", "ekf", "q_xy_m2ps", "1e6");
  expectRejected("burger.mass_kg=1e308", "burger", "mass_kg", "1000 kg");
  expectRejected("burger.wheel_radius_m=1e5", "burger", "wheel_radius_m",
                 "10 m");
  expectRejected("lyapunov.k1=1e5", "lyapunov", "k1", "overshoots");
  expectRejected("feedback_linearization.alpha0=1e9", "feedback_linearization",
                 "alpha0", "overshoots");
  expectRejected("faults.stall_duration_s=1e300", "faults", "stall_duration_s",
                 "1e6");
}
