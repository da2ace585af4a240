// Encoder odometry and MRPT's motion models: noise-free tracking, and noise
// statistics against the configured model (4 sigma / sqrt(N) tolerances).
#include <gtest/gtest.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/poses/CPose2D.h>

#include <cmath>
#include <vector>

#include "formsim/physics/ode_backend.h"
#include "formsim/sensors/odometry.h"

using namespace formsim;
using namespace formsim::sensors;

TEST(Odometry, NoiseFreeTracksGroundTruthOver30s) {
  for (const char* model : {"lean", "hinged"}) {
    physics::BurgerParams b;
    b.model = model;
    physics::OdeBackend be(b, physics::OdeParams{});
    const Pose2 start{1.0, -2.0, 0.4};
    be.addRobot(start);
    WheelOdometry odo(OdometryParams{}, start, Rng(1));
    double worst = 0.0;
    for (int k = 0; k < 3000; ++k) {
      const double t = k * 0.01;
      be.setCommand(0, {0.15, 0.4 * std::sin(0.3 * t)});
      be.advance(0.01);
      odo.update(be.wheelAngles(0), 0.01);
      const Pose2 p = be.pose(0);
      worst =
          std::max(worst, std::hypot(odo.pose().x - p.x, odo.pose().y - p.y));
    }
    // 4.5 m driven; encoder quantisation (0.05 mm/tick) and the contact
    // model's small slip keep odometry within 2 cm of truth.
    EXPECT_LT(worst, 0.02) << model;
    EXPECT_NEAR(odo.twist().v, 0.15, 0.005) << model;
  }
}

// A controller's worst case: full-speed steps in v and w every second. With
// the servo's acceleration limit ([burger] max_wheel_accel_radps2) the
// wheels keep their grip and odometry stays on the truth; without it each
// step asks for an unbounded acceleration, the wheels slip, and the
// encoders drift.
TEST(Odometry, StepCommandsKeepGripWithTheServoAccelerationLimit) {
  const auto worstDrift = [](const char* model, double accel) {
    physics::BurgerParams b;
    b.model = model;
    b.max_wheel_accel_radps2 = accel;
    physics::OdeBackend be(b, physics::OdeParams{});
    const Pose2 start{0.0, 0.0, 0.0};
    be.addRobot(start);
    WheelOdometry odo(OdometryParams{}, start, Rng(1));
    double worst = 0.0;
    for (int k = 0; k < 2000; ++k) {
      const int phase = (k / 100) % 4;  // 1 s each
      const Twist2 u = phase == 0   ? Twist2{0.22, 0.0}
                       : phase == 1 ? Twist2{0.0, 2.84}
                       : phase == 2 ? Twist2{-0.22, 0.0}
                                    : Twist2{0.1, -2.0};
      be.setCommand(0, u);
      be.advance(0.01);
      odo.update(be.wheelAngles(0), 0.01);
      const Pose2 p = be.pose(0);
      worst =
          std::max(worst, std::hypot(odo.pose().x - p.x, odo.pose().y - p.y));
    }
    return worst;
  };
  for (const char* model : {"lean", "hinged"}) {
    const double limited =
        worstDrift(model, physics::BurgerParams{}.max_wheel_accel_radps2);
    const double unlimited = worstDrift(model, 0.0);
    EXPECT_LT(limited, 0.005) << model;
    std::printf("%s: worst odometry error %.4f m limited, %.4f m unlimited\n",
                model, limited, unlimited);
    EXPECT_GT(unlimited, 10.0 * limited) << model;
  }
}

TEST(Odometry, TicksAreQuantised) {
  WheelOdometry odo(OdometryParams{}, {}, Rng(1));
  odo.update({2.0 * M_PI, M_PI}, 0.1);  // one and a half revolutions
  EXPECT_EQ(odo.ticksLeft(), 4096);
  EXPECT_EQ(odo.ticksRight(), 2048);
  odo.update({2.0 * M_PI + 1e-4, M_PI}, 0.1);  // less than a tick
  EXPECT_EQ(odo.ticksLeft(), 4096);
  EXPECT_EQ(odo.lastIncrement().x, 0.0);
}

namespace {
struct Stats {
  double mean[3] = {0, 0, 0}, var[3] = {0, 0, 0};
};
Stats sample(const OdometryParams& p, const Pose2& inc, int n,
             std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Pose2> s(n);
  Stats st;
  for (auto& x : s) {
    x = sampleMotionModel(p, inc, rng);
    st.mean[0] += x.x / n;
    st.mean[1] += x.y / n;
    st.mean[2] += x.theta / n;
  }
  for (const auto& x : s) {
    const double d[3] = {x.x - st.mean[0], x.y - st.mean[1],
                         x.theta - st.mean[2]};
    for (int i = 0; i < 3; ++i) st.var[i] += d[i] * d[i] / (n - 1);
  }
  return st;
}
}  // namespace

TEST(MotionModel, GaussianMatchesMrptCovariance) {
  OdometryParams p;
  p.noise_model = "gaussian";
  p.gaussian_min_std_xy_m = 0.002;
  p.gaussian_min_std_phi_rad = 0.003;
  const Pose2 inc{0.05, 0.0, 0.02};
  const int n = 4000;
  const Stats st = sample(p, inc, n, 42);
  // The model's covariance, straight from MRPT.
  mrpt::obs::CActionRobotMovement2D::TMotionModelOptions o;
  o.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
  o.gaussianModel = {p.gaussian_a1,           p.gaussian_a2,
                     p.gaussian_a3,           p.gaussian_a4,
                     p.gaussian_min_std_xy_m, p.gaussian_min_std_phi_rad};
  mrpt::obs::CActionRobotMovement2D act;
  act.computeFromOdometry(mrpt::poses::CPose2D(inc.x, inc.y, inc.theta), o);
  const auto cov = act.poseChange->getCovariance();
  const double mean_ref[3] = {inc.x, inc.y, inc.theta};
  for (int i = 0; i < 3; ++i) {
    const double sd = std::sqrt(cov(i, i));
    ASSERT_GT(sd, 0.0);
    // Mean within 4 sigma / sqrt(N); variance within 4 * sqrt(2 / N) of
    // itself (the standard error of a Gaussian sample variance).
    EXPECT_NEAR(st.mean[i], mean_ref[i], 4.0 * sd / std::sqrt(n)) << i;
    EXPECT_NEAR(st.var[i] / cov(i, i), 1.0, 4.0 * std::sqrt(2.0 / n)) << i;
  }
}

TEST(MotionModel, ThrunIsUnbiasedAndScalesWithItsParameters) {
  OdometryParams p;
  p.noise_model = "thrun";
  const Pose2 inc{0.05, 0.0, 0.02};
  const int n = 4000;
  const Stats a = sample(p, inc, n, 7);
  EXPECT_NEAR(a.mean[0], inc.x, 4.0 * std::sqrt(a.var[0] / n));
  EXPECT_NEAR(a.mean[2], inc.theta, 4.0 * std::sqrt(a.var[2] / n));
  EXPECT_GT(a.var[0], 0.0);
  p.thrun_alpha3_trans_trans *= 4.0;  // translation noise from translation
  const Stats b = sample(p, inc, n, 7);
  EXPECT_GT(b.var[0], 4.0 * a.var[0]);  // std grows ~linearly with alpha3
}

TEST(MotionModel, NoneIsExactAndStreamsAreSeeded) {
  OdometryParams p;
  Rng r(1);
  const Pose2 inc{0.01, 0.002, 0.03};
  const Pose2 s = sampleMotionModel(p, inc, r);
  EXPECT_EQ(s.x, inc.x);
  EXPECT_EQ(s.theta, inc.theta);
  p.noise_model = "gaussian";
  Rng r1(5), r2(5), r3(6);
  EXPECT_EQ(sampleMotionModel(p, inc, r1).x, sampleMotionModel(p, inc, r2).x);
  Rng r4(5);
  EXPECT_NE(sampleMotionModel(p, inc, r4).x, sampleMotionModel(p, inc, r3).x);
}

TEST(Odometry, DriftSpreadGrowsLikeTheModelSays) {
  // 100 straight increments of 2 cm: the along-track error of the final
  // odometry pose is a sum of 100 independent per-increment errors, so its
  // variance is 100 times the per-increment variance (heading noise adds
  // cross-track drift, not along-track, to first order).
  OdometryParams p;
  p.noise_model = "gaussian";
  p.gaussian_min_std_phi_rad = 0.0;
  p.gaussian_a3 = 0.0;
  p.gaussian_a4 = 0.0;
  const int seeds = 400, steps = 100;
  const double step_rad = 0.02 / p.wheel_radius_m;
  std::vector<double> err(seeds);
  double mean = 0.0;
  for (int s = 0; s < seeds; ++s) {
    WheelOdometry odo(p, {}, Rng::stream(99, "robot" + std::to_string(s)));
    for (int k = 1; k <= steps; ++k)
      odo.update({k * step_rad, k * step_rad}, 0.1);
    err[s] = odo.pose().x - 0.02 * steps;
    mean += err[s] / seeds;
  }
  double var = 0.0;
  for (double e : err) var += (e - mean) * (e - mean) / (seeds - 1);
  // Per increment: std = a1 * 0.02 m (+ a2 * 0 rad). MRPT's Gaussian model
  // has the same std on x and y.
  const double sd1 = p.gaussian_a1 * 0.02 + p.gaussian_min_std_xy_m;
  const double expected_var = steps * sd1 * sd1;
  EXPECT_NEAR(mean, 0.0, 4.0 * std::sqrt(expected_var / seeds));
  EXPECT_NEAR(var / expected_var, 1.0, 4.0 * std::sqrt(2.0 / seeds));
}
