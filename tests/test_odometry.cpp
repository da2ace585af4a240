// Encoder odometry and MRPT's motion models: noise-free tracking, and noise
// statistics against the configured model (4 sigma / sqrt(N) tolerances).
#include <gtest/gtest.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/poses/CPose2D.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/core/unicycle.h"
#include "formsim/physics/kinematic.h"
#include "formsim/physics/ode_backend.h"
#include "formsim/physics/true_wheels.h"
#include "formsim/sensors/gyro.h"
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
    OdometryParams op;
    op.noise_model = "none";
    WheelOdometry odo(op, start, Rng(1));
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
    OdometryParams op;
    op.noise_model = "none";
    WheelOdometry odo(op, start, Rng(1));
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
  p.noise_model = "none";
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

// ------------------------------- the default: a Burger's wheel odometry --
//
// The drift comes from its source: the plant's true wheels
// (TrueWheelsBackend with the robot's drawn errors), the gyro's errors; the
// odometry integrates the true wheels' ticks with the nominal wheels and
// takes its heading from the gyro (heading = imu) or the wheels.

namespace {
struct Drift {
  double rms_position_m = 0.0;   ///< RMS of the end position error
  double std_lateral_m = 0.0;    ///< std of the cross-track error
  double std_heading_rad = 0.0;  ///< std of the end heading error
  double mean_heading_rad = 0.0;
};

/// End-pose error statistics of the default odometry (with `heading`) over
/// `seeds` robots, each commanded `v` m/s and `w` rad/s for `t_s` s at
/// 100 Hz on the kinematic plant with its true wheels, from the origin.
Drift drift(double v, double w, double t_s, int seeds,
            const std::string& heading = "imu") {
  OdometryParams p;  // the defaults
  p.heading = heading;
  const GyroParams g;
  const double dt = 0.01;
  const int steps = static_cast<int>(std::lround(t_s / dt));
  Drift d;
  double sum_lat = 0.0, sum_lat2 = 0.0, sum_h = 0.0, sum_h2 = 0.0;
  for (int s = 0; s < seeds; ++s) {
    const std::string id = "burger" + std::to_string(s);
    auto plant =
        std::make_unique<physics::KinematicBackend>(physics::BurgerParams{});
    plant->addRobot({0.0, 0.0, 0.0});
    Rng wheel_rng = Rng::stream(2024, "wheels/" + id);
    physics::TrueWheelsBackend be(std::move(plant),
                                  {drawWheelErrors(p, wheel_rng)},
                                  p.wheel_separation_m);
    WheelOdometry odo(p, {}, Rng::stream(2024, "odometry/" + id));
    Gyro gyro(g, 0.0, false, Rng::stream(2024, "imu/" + id));
    double prev = 0.0;
    for (int k = 1; k <= steps; ++k) {
      be.setCommand(0, {v, w});
      be.advance(dt);
      const double th = be.pose(0).theta;
      gyro.update(wrapToPi(th - prev), dt);
      prev = th;
      odo.update(be.wheelAngles(0), dt, gyro.yaw());
    }
    const Pose2 truth = be.pose(0);
    const double ex = odo.pose().x - truth.x, ey = odo.pose().y - truth.y;
    d.rms_position_m += (ex * ex + ey * ey) / seeds;
    // Cross-track: perpendicular to the true end heading.
    const double lat = -std::sin(truth.theta) * ex + std::cos(truth.theta) * ey;
    sum_lat += lat;
    sum_lat2 += lat * lat;
    const double eh = wrapToPi(odo.pose().theta - truth.theta);
    sum_h += eh;
    sum_h2 += eh * eh;
  }
  d.rms_position_m = std::sqrt(d.rms_position_m);
  const double n = seeds;
  d.std_lateral_m = std::sqrt((sum_lat2 - sum_lat * sum_lat / n) / (n - 1));
  d.mean_heading_rad = sum_h / n;
  d.std_heading_rad = std::sqrt((sum_h2 - sum_h * sum_h / n) / (n - 1));
  return d;
}
}  // namespace

TEST(BurgerOdometry, IsTheDefaultAndItsWheelsAreDrawnPerRobot) {
  const OdometryParams p;
  EXPECT_EQ(p.noise_model, "burger");
  EXPECT_EQ(p.heading, "imu");
  Rng a = Rng::stream(1, "a"), b = Rng::stream(1, "b"),
      a2 = Rng::stream(1, "a");
  const physics::WheelErrors ea = drawWheelErrors(p, a),
                             eb = drawWheelErrors(p, b),
                             ea2 = drawWheelErrors(p, a2);
  EXPECT_NE(ea.left_radius, 0.0);
  EXPECT_NE(ea.left_radius, eb.left_radius);
  EXPECT_EQ(ea.separation, ea2.separation);
  OdometryParams none = p;
  none.noise_model = "none";
  EXPECT_FALSE(drawWheelErrors(none, a).any());
}

// The ticks count the true wheels' rotation: odometry recomputed from them
// with the nominal wheels (heading from the wheels) is formsim's own, to
// the bit, and drifts from ground truth by the wheel errors alone.
TEST(BurgerOdometry, TicksRecomputedWithTheNominalWheelsGiveTheSameDrift) {
  OdometryParams p;
  p.heading = "wheels";
  auto plant =
      std::make_unique<physics::KinematicBackend>(physics::BurgerParams{});
  plant->addRobot({0.0, 0.0, 0.0});
  physics::TrueWheelsBackend be(std::move(plant), {{0.002, -0.002, 0.01}},
                                p.wheel_separation_m);
  WheelOdometry odo(p, {}, Rng(3));
  Pose2 again;  // from the ticks alone
  std::int64_t tl = 0, tr = 0;
  const double k = p.wheel_radius_m * kTwoPi / p.ticks_per_rev;
  for (int i = 1; i <= 5000; ++i) {
    be.setCommand(0, {0.2, 0.3 * std::sin(0.01 * i)});
    be.advance(0.01);
    odo.update(be.wheelAngles(0), 0.01);
    const double sl = static_cast<double>(odo.ticksLeft() - tl) * k;
    const double sr = static_cast<double>(odo.ticksRight() - tr) * k;
    tl = odo.ticksLeft();
    tr = odo.ticksRight();
    again = compose(
        again, integrateUnicycle(
                   {0.0, 0.0, 0.0},
                   {0.5 * (sl + sr), (sr - sl) / p.wheel_separation_m}, 1.0));
  }
  EXPECT_EQ(again.x, odo.pose().x);
  EXPECT_EQ(again.y, odo.pose().y);
  const Pose2 truth = be.pose(0);
  // 10 m with a 0.4 % radius difference and a 1 % track error: metres off.
  EXPECT_GT(std::hypot(odo.pose().x - truth.x, odo.pose().y - truth.y), 0.5);
}

// The true wheels move the plant as the firmware's wheel speeds on them
// do, and report the rotation those wheels make.
TEST(TrueWheels, PlantMovesOnItsTrueWheelsAndTheEncodersCountThem) {
  const physics::BurgerParams bp;
  auto plant = std::make_unique<physics::KinematicBackend>(bp);
  plant->addRobot({0.0, 0.0, 0.0});
  const physics::WheelErrors e{0.01, -0.02, 0.05};
  physics::TrueWheelsBackend be(std::move(plant), {e}, bp.wheel_separation_m);
  const Twist2 u{0.2, 0.5};
  const physics::WheelSpeeds ws =
      physics::twistToWheels(u, bp.wheel_radius_m, bp.wheel_separation_m);
  const double rl = bp.wheel_radius_m * (1 + e.left_radius);
  const double rr = bp.wheel_radius_m * (1 + e.right_radius);
  const double b = bp.wheel_separation_m * (1 + e.separation);
  const Twist2 want{0.5 * (rl * ws.left_radps + rr * ws.right_radps),
                    (rr * ws.right_radps - rl * ws.left_radps) / b};
  be.setCommand(0, u);
  be.advance(1.0);
  EXPECT_NEAR(be.twist(0).v, want.v, 1e-12);
  EXPECT_NEAR(be.twist(0).w, want.w, 1e-12);
  EXPECT_NEAR(be.wheelAngles(0).left_rad, ws.left_radps, 1e-12);
  EXPECT_NEAR(be.wheelAngles(0).right_rad, ws.right_radps, 1e-12);
}

TEST(Gyro, IsExactWithoutNoiseAndIntegratesTheTrueTurn) {
  Gyro g(GyroParams{}, 0.3, true, Rng(1));
  for (int k = 0; k < 100; ++k) g.update(0.01, 0.01);
  EXPECT_NEAR(g.yaw(), 1.3, 1e-12);
  EXPECT_DOUBLE_EQ(g.rate(), 1.0);
}

// The drift the defaults give, as documented in docs/odometry.md (the
// figures there are the model's closed form; this measures them over 400
// robots: a std estimate from 400 draws is within +-14 % at 4 sigma).
TEST(BurgerOdometry, DriftOver10mStraightMatchesTheDocumentedFigure) {
  const Drift d = drift(0.2, 0.0, 50.0, 400);
  std::printf(
      "10 m straight (imu): end position error rms %.4f m; cross-track std "
      "%.4f m; heading std %.4f rad (%.2f deg)\n",
      d.rms_position_m, d.std_lateral_m, d.std_heading_rad,
      d.std_heading_rad * 180.0 / kPi);
  // Closed form (docs/odometry.md): the heading error is the calibration
  // bias times t, the angle random walk and the wander's integral:
  // sqrt((N t)^2 / Tc + N^2 t + 2 sb^2 tau (t - 2 tau (1 - e^-t/tau) +
  // tau/2 (1 - e^-2t/tau))) = 9.06 mrad; cross-track, without the wander,
  // v sqrt((N t^2 / 2)^2 / Tc + N^2 t^3 / 3) = 0.0442 m (the wander adds
  // about 2 %: 0.045).
  EXPECT_NEAR(d.std_heading_rad, 0.00906, 0.14 * 0.00906);
  EXPECT_NEAR(d.std_lateral_m, 0.045, 0.14 * 0.045);
  EXPECT_NEAR(d.mean_heading_rad, 0.0, 4.0 * 0.00906 / std::sqrt(400.0));
}

TEST(BurgerOdometry, DriftOverOneTurnInPlaceMatchesTheDocumentedFigure) {
  const Drift d = drift(0.0, 1.0, kTwoPi, 400);
  std::printf(
      "one turn in place (imu): heading std %.4f rad (%.2f deg), position "
      "rms %.5f m\n",
      d.std_heading_rad, d.std_heading_rad * 180.0 / kPi, d.rms_position_m);
  // Closed form: the scale error times 2 pi, plus the bias and noise over
  // 2 pi s: sqrt((2 pi ss)^2 + (2 pi N)^2 / Tc + N^2 2 pi) = 0.0314 rad.
  EXPECT_NEAR(d.std_heading_rad, 0.0314, 0.14 * 0.0314);
  EXPECT_LT(d.rms_position_m, 0.002);
}

TEST(BurgerOdometry, DriftOverTenMinutesStandingStillMatchesTheFigure) {
  const Drift d = drift(0.0, 0.0, 600.0, 200);
  std::printf(
      "10 min standing still (imu): heading std %.4f rad (%.2f deg), "
      "position rms %.5f m\n",
      d.std_heading_rad, d.std_heading_rad * 180.0 / kPi, d.rms_position_m);
  // Closed form: the calibration bias over 600 s dominates, N t / sqrt(Tc)
  // = 0.1047 rad; with the random walk and the wander (as above): 0.108
  // rad (6.2 deg; tolerance for 200 draws: +-20 %). The wheels do not
  // turn: no position error.
  EXPECT_NEAR(d.std_heading_rad, 0.108, 0.20 * 0.108);
  EXPECT_EQ(d.rms_position_m, 0.0);
}

TEST(BurgerOdometry, WheelHeadingDriftsAsTheWheelErrorsSay) {
  const Drift d = drift(0.2, 0.0, 50.0, 400, "wheels");
  std::printf(
      "10 m straight (wheels): cross-track std %.4f m; heading std %.4f rad "
      "(%.2f deg)\n",
      d.std_lateral_m, d.std_heading_rad, d.std_heading_rad * 180.0 / kPi);
  // The true robot curves on unequal wheels while the ticks say straight:
  // heading std D sqrt(2) sr / b = 0.0442 rad, cross-track
  // D^2 sqrt(2) sr / (2 b) = 0.221 m.
  EXPECT_NEAR(d.std_heading_rad, 0.0442, 0.14 * 0.0442);
  EXPECT_NEAR(d.std_lateral_m, 0.221, 0.14 * 0.221);
  const Drift t = drift(0.0, 1.0, kTwoPi, 400, "wheels");
  std::printf("one turn in place (wheels): heading std %.4f rad\n",
              t.std_heading_rad);
  // A turn in place with a track error: 2 pi ssep (+ the radii) = 0.0252.
  EXPECT_NEAR(t.std_heading_rad, 0.0252, 0.14 * 0.0252);
}
