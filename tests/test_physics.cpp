// The ODE Burger against closed-form unicycle motion (as MVSim's tests do),
// its limits, its contacts, and its determinism; both wheel models.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "formsim/core/unicycle.h"
#include "formsim/physics/kinematic.h"
#include "formsim/physics/ode_backend.h"

using namespace formsim;
using namespace formsim::physics;

namespace {

class OdeBurger : public ::testing::TestWithParam<const char*> {
 protected:
  std::unique_ptr<OdeBackend> make() {
    BurgerParams b;
    b.model = GetParam();
    return std::make_unique<OdeBackend>(b, OdeParams{});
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
  EXPECT_EQ(be->collisions(), 1u);  // one onset, however long it pushes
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

INSTANTIATE_TEST_SUITE_P(Models, OdeBurger,
                         ::testing::Values("lean", "hinged"));

TEST(OdeBurgerModels, LeanAndHingedAgree) {
  Pose2 p[2];
  const char* models[] = {"lean", "hinged"};
  for (int k = 0; k < 2; ++k) {
    BurgerParams b;
    b.model = models[k];
    OdeBackend be(b, OdeParams{});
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
  if (std::string(GetParam()) == "lean") {
    EXPECT_NEAR(spun, 0.4, 0.01);  // the servo turns the wheel regardless
  } else {
    EXPECT_GT(spun, 0.3);  // free wheels on ice spin up to speed
  }
  ASSERT_TRUE(be->setWheelFriction(1, 1.0));
  const double x1 = be->pose(1).x;
  for (int k = 0; k < 200; ++k) be->advance(0.01);
  EXPECT_NEAR(be->pose(1).x - x1, 0.4, 0.02);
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
