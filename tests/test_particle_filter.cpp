// MRPT's particle filter as formsim runs it (libs/localization): it
// converges from a wrong guess, KLD-sampling brings the particles down, and
// it holds while the robot stands.
#include <gtest/gtest.h>
#include <mrpt/maps/COccupancyGridMap2D.h>

#include <cmath>
#include <string>

#include "formsim/localization/particle_filter.h"
#include "formsim/sensors/laser.h"
#include "formsim/world/world.h"

using namespace formsim;

// A 12 x 12 m room with boxes in it; the robot drives a loop, scanned by
// the simulator at its true pose, the filter fed with exact increments.
TEST(ParticleFilter, ConvergesFromAHalfMetreWrongGuess) {
  mrpt::maps::COccupancyGridMap2D g(-6.0f, 6.0f, -6.0f, 6.0f, 0.05f);
  for (unsigned j = 0; j < g.getSizeY(); ++j)
    for (unsigned i = 0; i < g.getSizeX(); ++i) {
      const double x = g.idx2x(i), y = g.idx2y(j);
      const bool wall = std::abs(x) > 5.8 || std::abs(y) > 5.8;
      const bool box1 = x > 1.0 && x < 1.6 && y > -0.5 && y < 2.5;
      const bool box2 = x > -3.0 && x < -2.0 && y > 2.0 && y < 2.4;
      const bool box3 = x > -1.0 && x < 0.0 && y > -4.0 && y < -3.0;
      g.setCell(static_cast<int>(i), static_cast<int>(j),
                wall || box1 || box2 || box3 ? 0.0f : 1.0f);
    }
  const world::OccupancyWorld w = world::OccupancyWorld::fromGrid(g);
  const localization::LocalizationParams p;
  const sensors::LaserParams laser;
  const sensors::LaserSimulator sim(laser, &w);
  Pose2 truth{-2.0, -1.0, 0.3};
  const Pose2 guess{truth.x + 0.35, truth.y - 0.35, truth.theta};  // 0.49 m
  localization::ParticleFilter pf(p, localization::likelihoodMap(w, p, laser),
                                  laser, guess, truth, Rng(7));
  Rng noise(3);
  sensors::LaserScan scan;
  double worst_late = 0.0;
  for (int k = 1; k <= 100; ++k) {  // 20 s at 5 Hz, 0.2 m/s, gently turning
    truth = compose(truth, {0.04, 0.0, 0.02});
    sim.scan(truth, {}, noise, scan);
    pf.update(scan, truth);  // exact odometry: the truth itself
    const Pose2 e = pf.poseNow(truth);
    if (k > 10)
      worst_late =
          std::max(worst_late, std::hypot(e.x - truth.x, e.y - truth.y));
  }
  EXPECT_LT(worst_late, 0.05) << "not converged from 0.49 m";
  EXPECT_LT(pf.spreadXY(), 0.05);
  // KLD-sampling has brought the particle count down.
  EXPECT_LT(pf.particles(), 1000u);
  EXPECT_GE(pf.particles(), static_cast<std::size_t>(p.min_particles));
}

TEST(ParticleFilter, HoldsWhileTheRobotStands) {
  const world::OccupancyWorld w = world::OccupancyWorld::load(
      std::string(FORMSIM_SOURCE_DIR) + "/worlds/office.ini");
  const localization::LocalizationParams p;
  const sensors::LaserParams laser;
  const sensors::LaserSimulator sim(laser, &w);
  const Pose2 at{-7.0, 0.0, 0.0};
  localization::ParticleFilter pf(p, localization::likelihoodMap(w, p, laser),
                                  laser, at, at, Rng(1));
  Rng noise(2);
  sensors::LaserScan scan;
  sim.scan(at, {}, noise, scan);
  EXPECT_TRUE(pf.update(scan, at));  // the first scan always
  const Pose2 m = pf.mean();
  for (int k = 0; k < 50; ++k) EXPECT_FALSE(pf.update(scan, at));
  EXPECT_EQ(pf.updates(), 1u);
  EXPECT_EQ(pf.mean().x, m.x);
}
