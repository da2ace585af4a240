// The LDS-01 laser: ranges against analytic geometry (a square room, a
// robot in front), min/max range, and noise statistics.
#include <gtest/gtest.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/poses/CPose2D.h>

#include <cmath>

#include "formsim/sensors/laser.h"
#include "formsim/world/world.h"

using namespace formsim;
using namespace formsim::sensors;

namespace {

/// A 4 m x 4 m room (inner faces at x, y = +-2 m) in a 6 m grid, 5 cm cells.
world::OccupancyWorld squareRoom() {
  mrpt::maps::COccupancyGridMap2D g(-3.0f, 3.0f, -3.0f, 3.0f, 0.05f);
  for (unsigned cx = 0; cx < g.getSizeX(); ++cx)
    for (unsigned cy = 0; cy < g.getSizeY(); ++cy) {
      const double x = g.idx2x(cx), y = g.idx2y(cy);
      const bool wall =
          (std::abs(x) > 2.0 && std::abs(x) < 2.2 && std::abs(y) < 2.2) ||
          (std::abs(y) > 2.0 && std::abs(y) < 2.2 && std::abs(x) < 2.2);
      g.setCell(cx, cy, wall ? 0.0f : 1.0f);
    }
  return world::OccupancyWorld::fromGrid(g, 0.5, true, 0.5);
}

/// Analytic distance from (sx, sy) along bearing a to the square's faces.
double roomRange(double sx, double sy, double a) {
  const double dx = std::cos(a), dy = std::sin(a);
  double t = 1e9;
  if (dx > 1e-12) t = std::min(t, (2.0 - sx) / dx);
  if (dx < -1e-12) t = std::min(t, (-2.0 - sx) / dx);
  if (dy > 1e-12) t = std::min(t, (2.0 - sy) / dy);
  if (dy < -1e-12) t = std::min(t, (-2.0 - sy) / dy);
  return t;
}

// The scan against MRPT's own ray casting and a brute-force robot test
// from poses all over a room and near the range limit (walls 3.2-3.9 m
// away, where the culling that skips MRPT with no wall in reach decides),
// robots around: the culling, the reused scan object and the beam
// windows of the robots change no range and no validity.
TEST(Laser, SameAsMrptAndEveryRobotOnEveryBeam) {
  mrpt::maps::COccupancyGridMap2D g(-6.0f, 6.0f, -6.0f, 6.0f, 0.05f);
  for (unsigned cx = 0; cx < g.getSizeX(); ++cx)
    for (unsigned cy = 0; cy < g.getSizeY(); ++cy) {
      const double x = g.idx2x(cx), y = g.idx2y(cy);
      g.setCell(cx, cy, std::abs(x) > 5.5 && std::abs(y) < 1.0 ? 0.0f : 1.0f);
    }
  const auto w = world::OccupancyWorld::fromGrid(g, 0.5, false, 0.5);
  LaserParams p;
  p.range_noise_m = 0.0;
  LaserSimulator las(p, &w);
  Rng rng(3);
  LaserScan s;
  std::size_t hits = 0, robot_hits = 0;
  for (int k = 0; k < 400; ++k) {
    // x from 1.4 to 2.4: the walls at |x| = 5.5 are 3.1-4.1 m away.
    const Pose2 X{1.4 + 0.0025 * k, -0.8 + 0.004 * k, 0.037 * k};
    std::vector<Footprint> others;
    for (int r = 0; r < 3; ++r) {
      const double a = 0.9 * k + 2.1 * r, d = 0.3 + 0.9 * r + 0.001 * k;
      others.push_back(
          {{X.x + d * std::cos(a), X.y + d * std::sin(a), 0.3 * k + r},
           0.069,
           0.089});
    }
    las.scan(X, others, rng, s);
    const Pose2 S = las.sensorPose(X);
    mrpt::obs::CObservation2DRangeScan o;
    o.aperture = static_cast<float>(p.fov_rad);
    o.maxRange = static_cast<float>(
        p.range_max_m /
        mrpt::maps::COccupancyGridMap2D::RAYTRACE_STEP_SIZE_IN_CELL_UNITS);
    o.rightToLeft = true;
    w.grid().laserScanSimulator(o, mrpt::poses::CPose2D(S.x, S.y, S.theta),
                                0.5f, static_cast<std::size_t>(p.beams), 0.0f,
                                1, 0.0f);
    const double step = p.fov_rad / (p.beams - 1.0);
    for (std::size_t i = 0; i < s.ranges.size(); ++i) {
      double r = o.getScanRangeValidity(i) ? o.getScanRange(i) : 1e9;
      const double a = S.theta - 0.5 * p.fov_rad + step * double(i);
      double rr = 1e9;
      for (const Footprint& f : others)
        rr = std::min(rr,
                      rayHitsFootprint(S.x, S.y, std::cos(a), std::sin(a), f));
      r = std::min(r, rr);
      const bool valid = r <= p.range_max_m && r >= p.range_min_m;
      ASSERT_EQ(bool(s.valid[i]), valid) << "pose " << k << " beam " << i;
      if (!valid) continue;
      ++hits;
      robot_hits += rr == r;
      // The beam direction is rotated step by step in the scan, computed
      // directly here: equal to rounding.
      ASSERT_NEAR(s.ranges[i], r, 1e-5) << "pose " << k << " beam " << i;
    }
  }
  EXPECT_GT(hits, 1000u);
  EXPECT_GT(robot_hits, 1000u);
}

}  // namespace

TEST(Laser, BeamLayoutIsOneDegreeOver360) {
  LaserSimulator las(LaserParams{}, nullptr);
  EXPECT_NEAR(las.beamAngle(0), -M_PI + M_PI / 360.0, 1e-12);
  EXPECT_NEAR(las.beamAngle(1) - las.beamAngle(0), M_PI / 180.0, 1e-12);
  EXPECT_NEAR(las.beamAngle(359), M_PI - M_PI / 360.0, 1e-12);
}

TEST(Laser, SquareRoomMatchesTheGeometry) {
  const world::OccupancyWorld room = squareRoom();
  LaserParams p;
  p.range_noise_m = 0.0;
  p.range_max_m = 5.0;
  LaserSimulator las(p, &room);
  const Pose2 X_WB{0.3, -0.4, 0.5};
  Rng rng(1);
  LaserScan s;
  las.scan(X_WB, {}, rng, s);
  ASSERT_EQ(s.ranges.size(), 360u);
  const Pose2 S = las.sensorPose(X_WB);
  int checked = 0;
  for (std::size_t i = 0; i < 360; ++i) {
    const double expect = roomRange(S.x, S.y, S.theta + las.beamAngle(i));
    ASSERT_TRUE(s.valid[i]) << i;
    // Ray casting on 5 cm cells: within one cell (along the beam, up to
    // 1.5 cells at grazing angles near the corners).
    EXPECT_NEAR(s.ranges[i], expect, 0.075) << "beam " << i;
    ++checked;
  }
  EXPECT_EQ(checked, 360);
}

TEST(Laser, SeesWallsOutToTheFullRange) {
  // A wall 3.23 m ahead with the LDS-01's 3.5 m range (MRPT's ray march
  // alone would stop at 0.8 of the range it is given).
  const world::OccupancyWorld room = squareRoom();
  LaserParams p;
  p.range_noise_m = 0.0;
  LaserSimulator las(p, &room);
  const Pose2 X_WB{-1.2, 0.0, 0.0};
  Rng rng(1);
  LaserScan s;
  las.scan(X_WB, {}, rng, s);
  const Pose2 S = las.sensorPose(X_WB);
  const std::size_t ahead = 180;  // +0.5 deg
  const double expect = roomRange(S.x, S.y, S.theta + las.beamAngle(ahead));
  ASSERT_GT(expect, 3.2);
  ASSERT_TRUE(s.valid[ahead]);
  EXPECT_NEAR(s.ranges[ahead], expect, 0.075);
  // And nothing is reported beyond the range: behind, the wall at 0.77 m;
  // diagonally across the room, the corners farther than 3.5 m.
  for (std::size_t i = 0; i < 360; ++i) {
    if (!s.valid[i]) {
      EXPECT_GT(roomRange(S.x, S.y, S.theta + las.beamAngle(i)), 3.5 - 0.075)
          << i;
    } else {
      EXPECT_LE(s.ranges[i], 3.5f);
    }
  }
}

TEST(Laser, SeesAnotherRobot) {
  LaserParams p;
  p.range_noise_m = 0.0;
  LaserSimulator las(p, nullptr);
  const Pose2 X_WB{0.0, 0.0, 0.0};
  // A Burger 1.5 m ahead of the sensor, turned sideways: its long side
  // (0.178 m wide footprint turned 90 deg) faces us, near face 0.069 m
  // before its centre.
  Footprint other{{las.sensorPose(X_WB).x + 1.5, 0.0, M_PI / 2}, 0.069, 0.089};
  Rng rng(1);
  LaserScan s;
  las.scan(X_WB, {other}, rng, s);
  // The beams closest to straight ahead (+-0.5 deg) see it at 1.5 - 0.089.
  EXPECT_TRUE(s.valid[179] && s.valid[180]);
  EXPECT_NEAR(s.ranges[180], 1.5 - 0.089, 1e-4);
  // Beams past its edge (atan(0.069 / 1.41) = 2.8 deg) see nothing.
  EXPECT_FALSE(s.valid[180 + 4]);
  EXPECT_FALSE(s.valid[0]);  // straight behind: nothing within 3.5 m
}

// Each beam says whether its hit is a robot; wallsOnly() leaves those
// beams out and keeps the walls' hits as they were.
TEST(Laser, MarksTheRobotHitsAndWallsOnlyLeavesThemOut) {
  mrpt::maps::COccupancyGridMap2D g(-3.0f, 3.0f, -3.0f, 3.0f, 0.05f);
  for (unsigned j = 0; j < g.getSizeY(); ++j)
    for (unsigned i = 0; i < g.getSizeX(); ++i)
      g.setCell(static_cast<int>(i), static_cast<int>(j),
                std::abs(g.idx2x(i)) > 2.5 || std::abs(g.idx2y(j)) > 2.5
                    ? 0.0f
                    : 1.0f);
  const auto w = world::OccupancyWorld::fromGrid(g);
  LaserParams p;
  p.range_noise_m = 0.0;
  LaserSimulator las(p, &w);
  const Pose2 X_WB{0.0, 0.0, 0.0};
  Footprint other{{las.sensorPose(X_WB).x + 1.0, 0.0, M_PI / 2}, 0.069, 0.089};
  Rng rng(1);
  LaserScan s;
  las.scan(X_WB, {other}, rng, s);
  ASSERT_EQ(s.robot_hit.size(), s.ranges.size());
  EXPECT_TRUE(s.robot_hit[180]);  // straight ahead: the robot
  EXPECT_FALSE(s.robot_hit[0]);   // behind: the wall
  EXPECT_TRUE(s.valid[0]);
  const LaserScan walls = wallsOnly(s);
  EXPECT_FALSE(walls.valid[180]);
  EXPECT_TRUE(walls.valid[0]);
  EXPECT_EQ(walls.ranges[0], s.ranges[0]);
  std::size_t robot = 0;
  for (std::size_t i = 0; i < s.valid.size(); ++i) {
    robot += s.robot_hit[i];
    if (!s.robot_hit[i]) {
      EXPECT_EQ(walls.valid[i], s.valid[i]) << i;
    }
  }
  EXPECT_GT(robot, 5u);
}

TEST(Laser, MinAndMaxRange) {
  LaserParams p;
  p.range_noise_m = 0.0;
  LaserSimulator las(p, nullptr);
  Rng rng(1);
  LaserScan s;
  // Nothing around: every beam is a no-return, reported as range_max_m.
  las.scan({0, 0, 0}, {}, rng, s);
  for (std::size_t i = 0; i < s.valid.size(); ++i) {
    EXPECT_FALSE(s.valid[i]);
    EXPECT_FLOAT_EQ(s.ranges[i], 3.5f);
  }
  // A robot closer than range_min_m is not seen (LDS-01 returns nothing).
  const Pose2 S = las.sensorPose({0, 0, 0});
  Footprint near{{S.x + 0.15, 0.0, 0.0}, 0.069, 0.089};  // face at 0.081 m
  las.scan({0, 0, 0}, {near}, rng, s);
  EXPECT_FALSE(s.valid[180]);
  // Farther than range_max_m: not seen either.
  Footprint far{{S.x + 3.7, 0.0, 0.0}, 0.069, 0.089};  // face at 3.631 m
  las.scan({0, 0, 0}, {far}, rng, s);
  EXPECT_FALSE(s.valid[180]);
}

TEST(Laser, RangeNoiseHasTheConfiguredSpread) {
  LaserParams p;
  p.range_noise_m = 0.02;
  LaserSimulator las(p, nullptr);
  const Pose2 S = las.sensorPose({0, 0, 0});
  Footprint wall{{S.x + 2.0 + 0.5, 0.0, 0.0}, 0.5, 3.0};  // face at 2.0 m
  Rng rng(3);
  LaserScan s;
  const int n = 2000;
  double sum = 0, sum2 = 0;
  for (int k = 0; k < n; ++k) {
    las.scan({0, 0, 0}, {wall}, rng, s);
    sum += s.ranges[180];
    sum2 += s.ranges[180] * s.ranges[180];
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 2.0, 4.0 * 0.02 / std::sqrt(n));
  EXPECT_NEAR(sd / 0.02, 1.0, 4.0 * std::sqrt(0.5 / n));
}

TEST(Laser, RayFootprintIntersection) {
  const Footprint f{{2.0, 0.0, 0.0}, 0.5, 0.25};
  EXPECT_NEAR(rayHitsFootprint(0, 0, 1, 0, f), 1.5, 1e-12);
  EXPECT_TRUE(std::isinf(rayHitsFootprint(0, 0, -1, 0, f)));
  EXPECT_TRUE(std::isinf(rayHitsFootprint(0, 1, 1, 0, f)));    // passes by
  EXPECT_TRUE(std::isinf(rayHitsFootprint(2.0, 0, 1, 0, f)));  // inside
  const double d = std::sqrt(0.5);
  EXPECT_NEAR(rayHitsFootprint(1.0, -0.75, d, d, f), std::sqrt(2.0) * 0.5,
              1e-12);  // enters through the bottom face at (1.5, -0.25)
}
