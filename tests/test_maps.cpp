// Maps built from the leader's scans: the grid agrees with the world on the
// cells it observed, the OctoMap's occupied voxels lie on walls, the
// simplemap holds one keyframe per scan.
#include <gtest/gtest.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/maps/CSimpleMap.h>
#include <mrpt/opengl/CBox.h>
#include <mrpt/opengl/COpenGLScene.h>
#include <mrpt/opengl/CSetOfLines.h>
#include <mrpt/serialization/CArchive.h>

#include <octomap/OcTree.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formsim/world/world.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {
/// Runs the office scenario once per test process, in a directory of its
/// own (ctest runs the tests of this file in parallel processes).
const fs::path& runOffice() {
  static const fs::path out = [] {
    const fs::path o = formsim::test::scratch("office");
    const auto r = formsim::test::run(
        {FORMSIM_APP,
         std::string(FORMSIM_SOURCE_DIR) + "/tests/data/office_map.ini",
         "--quiet", "--out", o.string()},
        "office_app");
    EXPECT_EQ(r.code, 0) << r.err;
    return o;
  }();
  return out;
}
const formsim::world::OccupancyWorld& office() {
  static const auto w = formsim::world::OccupancyWorld::load(
      std::string(FORMSIM_SOURCE_DIR) + "/worlds/office.ini");
  return w;
}
}  // namespace

TEST(Maps, GridmapAgreesWithTheWorldOnObservedCells) {
  mrpt::maps::COccupancyGridMap2D grid;
  mrpt::io::CFileGZInputStream f((runOffice() / "map.gridmap.gz").string());
  auto arch = mrpt::serialization::archiveFrom(f);
  arch >> grid;
  std::size_t observed = 0, agree = 0, occupied_seen = 0;
  for (unsigned cx = 0; cx < grid.getSizeX(); ++cx)
    for (unsigned cy = 0; cy < grid.getSizeY(); ++cy) {
      const float p_free = grid.getCell(cx, cy);
      if (std::abs(p_free - 0.5f) < 0.05f) continue;  // unobserved
      ++observed;
      const bool map_occ = p_free < 0.5f;
      const bool world_occ = office().occupied(grid.idx2x(cx), grid.idx2y(cy));
      agree += map_occ == world_occ;
      occupied_seen += map_occ;
    }
  ASSERT_GT(observed, 2000u);     // it saw a good part of the corridor
  EXPECT_GT(occupied_seen, 50u);  // and walls
  // >= 95 %: scans are noisy (1 cm) and cells on wall faces are shared
  // between a wall and the free space in front of it.
  EXPECT_GE(double(agree) / double(observed), 0.95)
      << agree << " of " << observed;
  EXPECT_TRUE(fs::exists(runOffice() / "map.png"));
}

/// Positions of the follower over the run (robots see each other: the
/// follower is in the leader's scans too).
std::vector<std::pair<double, double>> followerTrack() {
  std::ifstream f(runOffice() / "trajectories.csv");
  std::string line;
  std::getline(f, line);
  std::vector<std::pair<double, double>> pts;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string t, robot, x, y;
    std::getline(ss, t, ',');
    std::getline(ss, robot, ',');
    std::getline(ss, x, ',');
    std::getline(ss, y, ',');
    if (robot == "f1") pts.emplace_back(std::stod(x), std::stod(y));
  }
  return pts;
}

TEST(Maps, OctomapLoadsAndItsOccupiedVoxelsLieOnWallsOrTheFollower) {
  octomap::OcTree tree(0.05);
  ASSERT_TRUE(tree.readBinary((runOffice() / "map.bt").string()));
  const auto track = followerTrack();
  ASSERT_FALSE(track.empty());
  std::size_t occ = 0, on_wall = 0, on_robot = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    ++occ;
    // On a wall: within one voxel (and the 1 cm noise) of an occupied cell.
    if (office().clearance(it.getX(), it.getY()) <= 0.06) {
      ++on_wall;
      continue;
    }
    // Or on the follower: within its footprint's reach of its track.
    for (const auto& [x, y] : track)
      if (std::hypot(it.getX() - x, it.getY() - y) < 0.16) {
        ++on_robot;
        break;
      }
  }
  ASSERT_GT(occ, 50u);
  EXPECT_GT(on_wall, occ / 2);
  EXPECT_GE(double(on_wall + on_robot) / double(occ), 0.95)
      << on_wall << " + " << on_robot << " of " << occ;
}

TEST(Maps, SimplemapHasOneKeyframePerMapScan) {
  mrpt::maps::CSimpleMap sm;
  ASSERT_TRUE(sm.loadFromFile((runOffice() / "run.simplemap").string()));
  // 30 s at [output] map_scan_rate_hz = 1 Hz (of the 5 Hz scans), both ends.
  EXPECT_EQ(sm.size(), 31u);
}

TEST(Maps, Observations2mapReadsTheSimplemap) {
  if (!formsim::test::onPath("observations2map"))
    GTEST_SKIP() << "observations2map (mrpt-apps) not installed";
  const fs::path prefix = runOffice() / "o2m";
  const auto r = formsim::test::run(
      {"observations2map",
       std::string(FORMSIM_SOURCE_DIR) + "/share/formsim/observations2map.ini",
       (runOffice() / "run.simplemap").string(), prefix.string()},
      "o2m");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(fs::exists(runOffice() / "o2m_gridmap_no00.gridmap"));
}

TEST(Maps, SceneHasTheWallsAndEveryTrajectory) {
  mrpt::opengl::COpenGLScene scene;
  ASSERT_TRUE(scene.loadFromFile((runOffice() / "run.3Dscene").string()));
  for (const char* robot : {"leader", "f1"}) {
    auto obj = scene.getByName(robot);
    ASSERT_TRUE(obj) << robot;
    auto traj = std::dynamic_pointer_cast<mrpt::opengl::CSetOfLines>(obj);
    ASSERT_TRUE(traj) << robot;
    EXPECT_GT(traj->getLineCount(), 100u) << robot;
    EXPECT_TRUE(scene.getByName(std::string(robot) + "_final")) << robot;
  }
  // Walls near the run: the office's boxes around the corridor.
  std::size_t boxes = 0;
  for (const auto& o : *scene.getViewport("main"))
    boxes += std::dynamic_pointer_cast<mrpt::opengl::CBox>(o) != nullptr;
  EXPECT_GT(boxes, 10u);
}
