// The ODE Burger against closed-form unicycle motion (as MVSim's tests do),
// its limits, its contacts, and its determinism; both wheel models.
//
// Built twice: test_physics (label unit) runs every closed-form test at the
// default physics step; test_physics_steps (label convergence, built with
// FORMSIM_PHYSICS_STEPS) runs the same tests at every step of the
// convergence study up to the default (0.25 ms ... default), which is what
// "the default step passes every closed-form test unchanged" means. With
// FORMSIM_ALL_STEPS=1 in the environment it runs them at every step of the
// study (0.25 ... 10 ms), some of which fail by design:
// scripts/convergence.sh tabulates which.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/core/unicycle.h"
#include "formsim/physics/kinematic.h"
#include "formsim/physics/ode_backend.h"

using namespace formsim;
using namespace formsim::physics;

namespace {

struct ModelStep {
  const char* model;
  double step_s;
};

void PrintTo(const ModelStep& p, std::ostream* os) {
  *os << p.model << " at " << p.step_s * 1e3 << " ms";
}

std::string paramName(const ::testing::TestParamInfo<ModelStep>& info) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s_%dus", info.param.model,
                static_cast<int>(std::lround(info.param.step_s * 1e6)));
  return buf;
}

class OdeBurger : public ::testing::TestWithParam<ModelStep> {
 protected:
  std::unique_ptr<OdeBackend> make() {
    BurgerParams b;
    OdeParams o;
    // "leanOde": the lean model with ODE stepping it at every step (no
    // closed-form free rolling).
    b.model = lean() ? "lean" : GetParam().model;
    if (std::string(GetParam().model) == "leanOde") o.free_rolling = "ode";
    o.step_s = GetParam().step_s;
    // FORMSIM_NO_SUBSTEP=1: the hinged model at the step given, not split
    // by hinged_max_step_s (to show what the rule is for).
    const char* raw = std::getenv("FORMSIM_NO_SUBSTEP");
    if (raw && std::string(raw) == "1") o.hinged_max_step_s = 0.0;
    return std::make_unique<OdeBackend>(b, o);
  }
  bool lean() const {
    return std::string(GetParam().model).rfind("lean", 0) == 0;
  }
  /// Drives robot 0 with u for t seconds in 10 ms control ticks.
  static void drive(OdeBackend& be, const Twist2& u, double t) {
    be.setCommand(0, u);
    for (int k = 0; k < std::lround(t / 0.01); ++k) be.advance(0.01);
  }
};

}  // namespace

TEST_P(OdeBurger, RestsOnItsWheelsAndCaster) {
  auto be = make();
  be->addRobot({1.0, 2.0, 0.5});
  drive(*be, {0.0, 0.0}, 1.0);
  const Pose2 p = be->pose(0);
  // Contact softness sinks it by a fraction of a millimetre, no more.
  EXPECT_NEAR(be->height(0), 0.0, 5e-4);
  EXPECT_NEAR(p.x, 1.0, 1e-3);
  EXPECT_NEAR(p.y, 2.0, 1e-3);
  EXPECT_NEAR(p.theta, 0.5, 1e-3);
}

TEST_P(OdeBurger, StraightLineMatchesTheUnicycle) {
  auto be = make();
  be->addRobot({0.0, 0.0, 0.3});
  drive(*be, {0.2, 0.0}, 5.0);
  const Pose2 p = be->pose(0);
  const Pose2 ref = integrateUnicycle({0, 0, 0.3}, {0.2, 0.0}, 5.0);
  // 1 cm over 1 m: the start-up acceleration lags the ideal by a few mm.
  EXPECT_NEAR(std::hypot(p.x - ref.x, p.y - ref.y), 0.0, 0.01);
  // The hinged model's two motors catch the start-up a little unevenly.
  EXPECT_NEAR(p.theta, 0.3, 0.01);
  EXPECT_NEAR(be->twist(0).v, 0.2, 1e-3);
  EXPECT_NEAR(be->twist(0).w, 0.0, 1e-3);
}

TEST_P(OdeBurger, SpinInPlace) {
  auto be = make();
  be->addRobot({0.0, 0.0, 0.0});
  drive(*be, {0.0, 1.0}, 3.0);
  const Pose2 p = be->pose(0);
  EXPECT_NEAR(p.theta, 3.0, 0.02);
  EXPECT_LT(std::hypot(p.x, p.y), 0.01);  // stays on the spot
  EXPECT_NEAR(be->twist(0).w, 1.0, 0.01);
}

TEST_P(OdeBurger, ConstantCurvatureArc) {
  auto be = make();
  be->addRobot({0.0, 0.0, 0.0});
  drive(*be, {0.15, 0.3}, 10.0);
  const Pose2 p = be->pose(0);
  const Pose2 ref = integrateUnicycle({0, 0, 0}, {0.15, 0.3}, 10.0);
  // 2 cm and 0.02 rad after 1.5 m on a 0.5 m radius circle.
  EXPECT_LT(std::hypot(p.x - ref.x, p.y - ref.y), 0.02);
  EXPECT_NEAR(wrapToPi(p.theta - ref.theta), 0.0, 0.02);
}

TEST_P(OdeBurger, TopSpeedSaturatesAt022) {
  auto be = make();
  be->addRobot({0.0, 0.0, 0.0});
  drive(*be, {0.5, 0.0}, 4.0);
  EXPECT_NEAR(be->twist(0).v, 0.22, 2e-3);
  EXPECT_NEAR(be->pose(0).x, 0.22 * 4.0, 0.02);
  // A turn beyond the wheel limit keeps its curvature (w / v = 2).
  auto be2 = make();
  be2->addRobot({0.0, 0.0, 0.0});
  drive(*be2, {0.4, 0.8}, 2.0);
  const Twist2 u = be2->twist(0);
  EXPECT_NEAR(u.w / u.v, 2.0, 0.05);
  EXPECT_LE(u.v + 0.08 * u.w, 0.22 + 2e-3);  // outer wheel at the limit
}

TEST_P(OdeBurger, StopsAtAWall) {
  auto be = make();
  be->addStaticBox(1.0, -2.0, 1.2, 2.0, 0.5);  // wall face at x = 1
  be->addRobot({0.0, 0.0, 0.0});
  drive(*be, {0.2, 0.0}, 10.0);
  const Pose2 p = be->pose(0);
  // The footprint's front is 0.138/2 - 0.032 = 0.037 m ahead of B.
  const double front = p.x + 0.5 * 0.138 - 0.032;
  EXPECT_NEAR(front, 1.0, 0.005);  // no tunnelling, penetration < 5 mm
  EXPECT_NEAR(be->twist(0).v, 0.0, 0.01);
  EXPECT_TRUE(be->inContact(0));
  EXPECT_EQ(be->collisions(), 1u);         // one onset, however long it pushes
  EXPECT_LT(be->maxPenetration(), 0.005);  // the collider's depth, too
  EXPECT_NEAR(p.y, 0.0, 0.02);
}

TEST_P(OdeBurger, RobotsCollideAndPush) {
  auto be = make();
  be->addRobot({0.0, 0.0, 0.0});
  be->addRobot({0.6, 0.0, 0.0});  // parked ahead
  drive(*be, {0.2, 0.0}, 5.0);
  EXPECT_GE(be->collisions(), 1u);
  // The parked one was pushed (the driver has traction, the other rolls).
  EXPECT_GT(be->pose(1).x, 0.6 + 0.05);
  EXPECT_GT(be->pose(1).x - be->pose(0).x, 0.138 - 0.005);  // no overlap
  EXPECT_LT(be->maxPenetration(), 0.005);
}

TEST_P(OdeBurger, EncodersMeasureTheWheels) {
  auto be = make();
  be->addRobot({0.0, 0.0, 0.0});
  drive(*be, {0.1, 0.0}, 3.0);
  const WheelAngles a = be->wheelAngles(0);
  const double dist = be->pose(0).x;
  EXPECT_NEAR(a.left_rad * 0.033, dist, 0.003);
  EXPECT_NEAR(a.right_rad * 0.033, dist, 0.003);
}

TEST_P(OdeBurger, SameInputsSameBits) {
  const auto run = [&] {
    auto be = make();
    be->addStaticBox(2.0, -1.0, 2.5, 1.0, 0.3);
    be->addRobot({0.0, 0.0, 0.0});
    be->addRobot({0.5, 0.5, 1.0});
    be->setCommand(1, {0.1, -0.2});
    drive(*be, {0.2, 0.1}, 8.0);
    return std::make_pair(be->pose(0), be->pose(1));
  };
  const auto a = run(), b = run();
  EXPECT_EQ(a.first.x, b.first.x);
  EXPECT_EQ(a.first.theta, b.first.theta);
  EXPECT_EQ(a.second.y, b.second.y);
}

/// Both models at one step.
class OdeBurgerModels : public ::testing::TestWithParam<double> {};

TEST_P(OdeBurgerModels, LeanAndHingedAgree) {
  // Both models at this step, the same wavy path: within 1 cm after 10 s.
  Pose2 p[2];
  const char* models[] = {"lean", "hinged"};
  for (int k = 0; k < 2; ++k) {
    BurgerParams b;
    b.model = models[k];
    OdeParams o;
    o.step_s = GetParam();
    OdeBackend be(b, o);
    be.addRobot({0, 0, 0});
    for (int i = 0; i < 1000; ++i) {
      const double t = i * 0.01;
      be.setCommand(0, {0.15, 0.5 * std::sin(0.5 * t)});
      be.advance(0.01);
    }
    p[k] = be.pose(0);
  }
  EXPECT_LT(std::hypot(p[0].x - p[1].x, p[0].y - p[1].y), 0.01);
}

TEST_P(OdeBurger, FrictionChangesAtRuntime) {
  // Two robots side by side; robot 1 on ice (mu = 0) from the start. Told
  // to drive at 0.2 m/s, robot 0 does; robot 1's wheels spin (its encoders
  // count the commanded rotation) but nothing pushes it: it stays put.
  // Back on mu = 1 it drives like robot 0 did.
  auto be = make();
  be->addRobot({0.0, 0.0, 0.0});
  be->addRobot({0.0, 2.0, 0.0});
  drive(*be, {0.0, 0.0}, 0.5);  // settle on the ground
  ASSERT_TRUE(be->setWheelFriction(1, 0.0));
  be->setCommand(1, {0.2, 0.0});
  drive(*be, {0.2, 0.0}, 2.0);
  EXPECT_NEAR(be->pose(0).x, 0.4, 0.02);
  EXPECT_NEAR(be->pose(1).x, 0.0, 2e-3);
  EXPECT_NEAR(be->pose(1).y, 2.0, 2e-3);
  const double spun =
      0.5 * (be->wheelAngles(1).left_rad + be->wheelAngles(1).right_rad) *
      0.033;
  if (lean()) {
    EXPECT_NEAR(spun, 0.4, 0.01);  // the servo turns the wheel regardless
  } else {
    EXPECT_GT(spun, 0.3);  // free wheels on ice spin up to speed
  }
  ASSERT_TRUE(be->setWheelFriction(1, 1.0));
  const double x1 = be->pose(1).x;
  for (int k = 0; k < 200; ++k) be->advance(0.01);
  EXPECT_NEAR(be->pose(1).x - x1, 0.4, 0.02);
}

#ifndef FORMSIM_PHYSICS_STEPS
INSTANTIATE_TEST_SUITE_P(
    Models, OdeBurger,
    ::testing::Values(ModelStep{"lean", OdeParams{}.step_s},
                      ModelStep{"leanOde", OdeParams{}.step_s},
                      ModelStep{"hinged", OdeParams{}.step_s}),
    paramName);
INSTANTIATE_TEST_SUITE_P(DefaultStep, OdeBurgerModels,
                         ::testing::Values(OdeParams{}.step_s));
#else
namespace {
/// The study's steps (each divides the 10 ms control period), up to the
/// default or, with FORMSIM_ALL_STEPS=1, all of them.
std::vector<ModelStep> studySteps() {
  const char* all = std::getenv("FORMSIM_ALL_STEPS");
  const bool every = all && std::string(all) == "1";
  std::vector<ModelStep> out;
  for (const char* model : {"lean", "leanOde", "hinged"})
    for (double s : {0.00025, 0.0005, 0.001, 0.002, 0.0025, 0.005, 0.01})
      if (every || s <= OdeParams{}.step_s + 1e-12) out.push_back({model, s});
  return out;
}
}  // namespace
INSTANTIATE_TEST_SUITE_P(Steps, OdeBurger, ::testing::ValuesIn(studySteps()),
                         paramName);
namespace {
std::vector<double> studyStepsOnly() {
  std::vector<double> out;
  for (const ModelStep& m : studySteps())
    if (std::string(m.model) == "lean") out.push_back(m.step_s);
  return out;
}
}  // namespace
INSTANTIATE_TEST_SUITE_P(Steps, OdeBurgerModels,
                         ::testing::ValuesIn(studyStepsOnly()));
#endif

#ifndef FORMSIM_PHYSICS_STEPS
namespace {

/// One lean-Burger run at the default step, free rolling in closed form or
/// ODE stepping every robot: the poses of every robot at every 10 ms tick,
/// and the backend's own figures at the end.
struct FreeRun {
  std::vector<std::vector<Pose2>> poses;  // [tick][robot]
  std::size_t collisions = 0;
  double max_depth = 0.0, ode_share = 0.0;
  std::vector<bool> in_ode;  // [tick] robot 0 stepped by ODE
};

template <class Setup, class Command>
FreeRun freeRun(const char* free_rolling, Setup setup, Command command,
                int ticks, double wheel_mu = 1.0) {
  BurgerParams b;
  OdeParams o;
  o.free_rolling = free_rolling;
  OdeBackend be(b, o);
  setup(be);
  for (std::size_t i = 0; i < be.robotCount(); ++i)
    be.setWheelFriction(i, wheel_mu);
  FreeRun out;
  for (int k = 0; k < ticks; ++k) {
    command(be, k);
    be.advance(0.01);
    std::vector<Pose2> row;
    for (std::size_t i = 0; i < be.robotCount(); ++i) row.push_back(be.pose(i));
    out.poses.push_back(row);
    out.in_ode.push_back(be.steppedByOde(0));
  }
  out.collisions = be.collisions();
  out.max_depth = be.maxPenetration();
  out.ode_share = be.odeShare();
  return out;
}

/// Largest position [m] and heading [rad] difference of any robot at any
/// tick between two runs.
std::pair<double, double> deviation(const FreeRun& a, const FreeRun& b) {
  double dp = 0.0, dh = 0.0;
  for (std::size_t k = 0; k < a.poses.size(); ++k)
    for (std::size_t i = 0; i < a.poses[k].size(); ++i) {
      const Pose2 &p = a.poses[k][i], &q = b.poses[k][i];
      dp = std::max(dp, std::hypot(p.x - q.x, p.y - q.y));
      dh = std::max(dh, std::abs(wrapToPi(p.theta - q.theta)));
    }
  return {dp, dh};
}

/// A wavy drive with speed changes, both turn directions and spins.
Twist2 wavy(int k) {
  const double t = k * 0.01;
  if ((k / 1000) % 3 == 2) return {0.0, 2.0};
  return {0.11 + 0.11 * std::sin(0.3 * t),
          0.8 * std::sin(0.17 * t) + ((k / 300) % 2 ? 0.5 : -0.5)};
}

}  // namespace

TEST(FreeRolling, ClosedFormIsOdesStepOfARollingBody) {
  // 100 s of wavy driving in the open: the closed form alone moves the
  // robot (ODE never steps it), within 0.1 mm and 0.05 mrad of ODE
  // stepping it all the way (measured: 0.03 mm, 0.006 mrad; ODE at 2 ms is
  // itself 1.05 mm and 2.2 mrad from ODE at 0.25 ms here).
  const auto one = [](OdeBackend& be) { be.addRobot({0.5, -1.0, 0.3}); };
  const auto drive = [](OdeBackend& be, int k) { be.setCommand(0, wavy(k)); };
  const FreeRun cf = freeRun("closed_form", one, drive, 10000);
  const FreeRun ode = freeRun("ode", one, drive, 10000);
  EXPECT_EQ(cf.ode_share, 0.0);
  EXPECT_EQ(ode.ode_share, 1.0);
  const auto [dp, dh] = deviation(cf, ode);
  EXPECT_LT(dp, 1e-4);
  EXPECT_LT(dh, 5e-5);
}

TEST(FreeRolling, HandedToOdeAtAWallAndReleasedAwayFromIt) {
  // Drive into a wall, push against it, back away: ODE steps the robot
  // from a margin before the wall until it is clear again; the contact is
  // ODE's (one collision, < 5 mm deep) and the motion as with ODE stepping
  // all the way.
  const auto wall = [](OdeBackend& be) {
    be.addStaticBox(1.0, -2.0, 1.2, 2.0, 0.5);
    be.addRobot({0.0, 0.0, 0.0});
  };
  const auto drive = [](OdeBackend& be, int k) {
    be.setCommand(0, k < 800 ? Twist2{0.2, 0.0} : Twist2{-0.2, 0.3});
  };
  const FreeRun cf = freeRun("closed_form", wall, drive, 1400);
  const FreeRun ode = freeRun("ode", wall, drive, 1400);
  EXPECT_FALSE(cf.in_ode[100]);  // 0.2 m driven: 0.74 m to the wall
  EXPECT_TRUE(cf.in_ode[700]);   // pushing against it
  EXPECT_FALSE(cf.in_ode.back());
  EXPECT_GT(cf.ode_share, 0.0);
  EXPECT_LT(cf.ode_share, 1.0);
  EXPECT_EQ(cf.collisions, 1u);
  EXPECT_EQ(cf.collisions, ode.collisions);
  EXPECT_LT(cf.max_depth, 0.005);
  const auto [dp, dh] = deviation(cf, ode);
  EXPECT_LT(dp, 2e-4);  // measured 0.03 mm, 1.3 urad
  EXPECT_LT(dh, 2e-3);
}

TEST(FreeRolling, PushBetweenRobotsIsOdes) {
  // One robot drives into a parked one and pushes it; both are handed to
  // ODE before they touch, and the push is as with ODE stepping all along.
  const auto two = [](OdeBackend& be) {
    be.addRobot({0.0, 0.0, 0.0});
    be.addRobot({0.6, 0.05, 0.2});  // parked ahead, slightly off-line
  };
  const auto drive = [](OdeBackend& be, int) { be.setCommand(0, {0.2, 0.0}); };
  const FreeRun cf = freeRun("closed_form", two, drive, 500);
  const FreeRun ode = freeRun("ode", two, drive, 500);
  ASSERT_GE(ode.collisions, 1u);
  EXPECT_EQ(cf.collisions, ode.collisions);
  EXPECT_GT(cf.poses.back()[1].x, 0.6 + 0.05);  // pushed
  const auto [dp, dh] = deviation(cf, ode);
  EXPECT_LT(dp, 1e-3);  // measured 0.27 mm, 1.1 mrad
  EXPECT_LT(dh, 5e-3);
}

TEST(FreeRolling, BeyondItsGripOdeStepsIt) {
  // On a slippery floor (mu = 0.3: a wheel's grip 1.6 N) a start from rest
  // to full speed asks more than the wheels can give without slipping:
  // ODE steps it while it accelerates; rolling again at speed it leaves
  // ODE. The motion is as with ODE stepping all along.
  const auto one = [](OdeBackend& be) { be.addRobot({0.0, 0.0, 0.0}); };
  const auto drive = [](OdeBackend& be, int k) {
    be.setCommand(0, k < 300 ? Twist2{0.22, 0.0} : Twist2{0.0, 2.5});
  };
  const FreeRun cf = freeRun("closed_form", one, drive, 600, 0.3);
  const FreeRun ode = freeRun("ode", one, drive, 600, 0.3);
  EXPECT_TRUE(cf.in_ode[1]);
  EXPECT_FALSE(cf.in_ode[250]);  // cruising
  EXPECT_GT(cf.ode_share, 0.0);
  const auto [dp, dh] = deviation(cf, ode);
  EXPECT_LT(dp, 1e-5);  // measured 0.3 um, 0.7 urad
  EXPECT_LT(dh, 1e-4);
}

TEST(FreeRolling, SameInputsSameBits) {
  const auto two = [](OdeBackend& be) {
    be.addStaticBox(2.0, -1.0, 2.5, 1.0, 0.3);
    be.addRobot({0.0, 0.0, 0.0});
    be.addRobot({0.5, 0.5, 1.0});
  };
  const auto drive = [](OdeBackend& be, int k) {
    be.setCommand(0, wavy(k));
    be.setCommand(1, {0.1, -0.2});
  };
  const FreeRun a = freeRun("closed_form", two, drive, 2000);
  const FreeRun b = freeRun("closed_form", two, drive, 2000);
  EXPECT_EQ(deviation(a, b), std::make_pair(0.0, 0.0));
}

TEST(OdeBurgerStep, HingedSplitByItsLimit) {
  BurgerParams b;
  OdeParams o;
  o.step_s = 0.01;
  EXPECT_DOUBLE_EQ(OdeBackend(b, o).physicsStep(), 0.01);  // lean: as given
  b.model = "hinged";
  EXPECT_DOUBLE_EQ(OdeBackend(b, o).physicsStep(), 0.0025);
  o.step_s = 0.005;
  EXPECT_DOUBLE_EQ(OdeBackend(b, o).physicsStep(), 0.0025);
  o.step_s = 0.004;  // 2 sub-steps of 2 ms, not 2.5 + 1.5
  EXPECT_DOUBLE_EQ(OdeBackend(b, o).physicsStep(), 0.002);
  o.step_s = 0.002;
  EXPECT_DOUBLE_EQ(OdeBackend(b, o).physicsStep(), 0.002);
  o.step_s = 0.01;
  o.hinged_max_step_s = 0.0;  // never split
  EXPECT_DOUBLE_EQ(OdeBackend(b, o).physicsStep(), 0.01);
  // Split or not, advance() takes whole control periods.
  o.hinged_max_step_s = 0.0025;
  OdeBackend be(b, o);
  be.addRobot({0, 0, 0});
  be.advance(0.01);
  EXPECT_NEAR(be.time(), 0.01, 1e-12);
}

TEST(KinematicBackend, HasNoFrictionToChange) {
  KinematicBackend be;
  be.addRobot({0, 0, 0});
  EXPECT_FALSE(be.setWheelFriction(0, 0.1));
}

TEST(KinematicBackend, EncodersIntegrateTheWheelSpeeds) {
  KinematicBackend be;
  be.addRobot({0, 0, 0});
  be.setCommand(0, {0.1, 0.5});
  be.advance(2.0);
  const WheelAngles a = be.wheelAngles(0);
  EXPECT_NEAR(a.left_rad, (0.1 - 0.08 * 0.5) / 0.033 * 2.0, 1e-12);
  EXPECT_NEAR(a.right_rad, (0.1 + 0.08 * 0.5) / 0.033 * 2.0, 1e-12);
}

TEST(WheelKinematics, RoundTripAndClamp) {
  const Twist2 u{0.13, -0.7};
  const Twist2 back = wheelsToTwist(twistToWheels(u, 0.033, 0.16), 0.033, 0.16);
  EXPECT_NEAR(back.v, u.v, 1e-12);
  EXPECT_NEAR(back.w, u.w, 1e-12);
  const WheelSpeeds c = clampWheels({10.0, 5.0}, 6.0);
  EXPECT_DOUBLE_EQ(c.left_radps, 6.0);
  EXPECT_DOUBLE_EQ(c.right_radps, 3.0);
}
#endif
