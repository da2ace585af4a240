// libs/world: occupancy worlds from .ini + empty / image / MRPT gridmap /
// ROS map yaml; the image origin and resolution mapping; exact box merging;
// clearance() against brute force; the shipped worlds; error messages.
#include <gtest/gtest.h>
#include <mrpt/img/CImage.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/serialization/CArchive.h>
#include <sys/stat.h>

#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "formsim/core/error.h"
#include "formsim/world/world.h"
// The private loaders (header sniffing), tested directly.
#include "../libs/world/src/loaders.h"

// MRPT's yaml parser (libfyaml underneath) leaks its parser state when a
// document does not parse; LeakSanitizer (the ASan build) would flag every
// test that feeds it broken yaml. Suppress leaks allocated by that library
// only.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libfyaml.so\n";
}

namespace formsim::world {
namespace {

namespace fs = std::filesystem;
using mrpt::maps::COccupancyGridMap2D;

const std::string kWorlds = std::string(FORMSIM_SOURCE_DIR) + "/worlds/";

// ---------------------------------------------------------------- helpers --

/// A fresh, unique directory (mkdtemp) under the system temp dir, removed
/// at scope exit.
class TempDir {
 public:
  TempDir() {
    std::string t =
        (fs::temp_directory_path() / "formsim_test_world.XXXXXX").string();
    if (!::mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
    path_ = t;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const {
    return (path_ / name).string();
  }

 private:
  fs::path path_;
};

void writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  ASSERT_TRUE(f.good()) << path;
}

std::string readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

/// Binary PGM, `rows` top row first (image convention), 8-bit grey.
void writePgm(const std::string& path,
              const std::vector<std::vector<std::uint8_t>>& rows) {
  std::string s = "P5\n" + std::to_string(rows[0].size()) + " " +
                  std::to_string(rows.size()) + "\n255\n";
  for (const auto& r : rows) s.append(r.begin(), r.end());
  writeText(path, s);
}

void writeGridmap(const std::string& path, const COccupancyGridMap2D& g,
                  bool gz) {
  if (gz) {
    mrpt::io::CFileGZOutputStream f(path);
    mrpt::serialization::archiveFrom(f) << g;
  } else {
    mrpt::io::CFileOutputStream f(path);
    mrpt::serialization::archiveFrom(f) << g;
  }
}

/// Runs f, which must throw InputError; returns it.
InputError inputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got: " << e.what();
    return InputError("wrong exception");
  }
  ADD_FAILURE() << "expected InputError, nothing thrown";
  return InputError("nothing thrown");
}

/// Loads an .ini written to `dir` as world.ini.
OccupancyWorld loadIni(const TempDir& dir, const std::string& text) {
  writeText(dir.file("world.ini"), text);
  return OccupancyWorld::load(dir.file("world.ini"));
}

InputError loadIniError(const TempDir& dir, const std::string& text) {
  writeText(dir.file("world.ini"), text);
  return inputErrorOf([&] { OccupancyWorld::load(dir.file("world.ini")); });
}

/// Checks that `e` names the world ini, [world], `key`, `value`, and that
/// its message contains `needle`.
void expectNames(const InputError& e, const std::string& ini,
                 const std::string& key, const std::string& value,
                 const std::string& needle) {
  const std::string msg = e.what();
  EXPECT_EQ(e.where(), ini) << msg;
  EXPECT_EQ(e.section(), "world") << msg;
  EXPECT_EQ(e.key(), key) << msg;
  EXPECT_EQ(e.value(), value) << msg;
  EXPECT_NE(msg.find(ini), std::string::npos) << msg;
  EXPECT_NE(msg.find("[world]"), std::string::npos) << msg;
  EXPECT_NE(msg.find(key), std::string::npos) << msg;
  EXPECT_NE(msg.find(needle), std::string::npos) << msg;
}

/// A grid of free cells (P(free) = 1) with the given occupied cells.
COccupancyGridMap2D makeGrid(float x0, float y0, int nx, int ny, float res,
                             const std::vector<std::uint8_t>& occ) {
  COccupancyGridMap2D g(x0, x0 + nx * res, y0, y0 + ny * res, res);
  EXPECT_EQ(g.getSizeX(), static_cast<unsigned>(nx));
  EXPECT_EQ(g.getSizeY(), static_cast<unsigned>(ny));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) g.setCell(i, j, occ[i + j * nx] ? 0.0f : 1.0f);
  return g;
}

std::vector<std::uint8_t> randomOccupancy(int nx, int ny, double density,
                                          std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution cell(density);
  std::vector<std::uint8_t> occ(static_cast<std::size_t>(nx) * ny);
  for (auto& c : occ) c = cell(rng);
  // Some walls too, so that long boxes and straight faces occur.
  std::uniform_int_distribution<int> ux(0, nx - 1), uy(0, ny - 1);
  for (int k = 0; k < 4; ++k) {
    const int i = ux(rng), j = uy(rng), len = std::min(nx, ny) / 2;
    for (int t = 0; t < len; ++t) {
      if (k % 2 == 0 && i + t < nx) occ[i + t + j * nx] = 1;
      if (k % 2 == 1 && j + t < ny) occ[i + (j + t) * nx] = 1;
    }
  }
  return occ;
}

/// Rasterises the cell boxes back onto the map: every box must be a whole
/// number of cells inside the map, and every cell covered exactly as often as
/// it is occupied (0 or 1 times). Border boxes must lie outside the map.
void expectExactCover(const OccupancyWorld& w) {
  const Box b = w.bounds();
  const double r = w.resolution();
  const auto nx = static_cast<long>(w.cellsX()),
             ny = static_cast<long>(w.cellsY());
  std::vector<int> count(static_cast<std::size_t>(nx * ny), 0);
  auto toCell = [&](double v, double v0) {
    const double k = (v - v0) / r;
    EXPECT_NEAR(k, std::round(k), 1e-6) << "box edge off the cell lattice";
    return static_cast<long>(std::lround(k));
  };
  const auto& boxes = w.wallBoxes();
  ASSERT_LE(w.cellBoxCount(), boxes.size());
  for (std::size_t k = 0; k < w.cellBoxCount(); ++k) {
    const Box& x = boxes[k];
    const long i0 = toCell(x.x_min, b.x_min), i1 = toCell(x.x_max, b.x_min);
    const long j0 = toCell(x.y_min, b.y_min), j1 = toCell(x.y_max, b.y_min);
    ASSERT_TRUE(0 <= i0 && i0 < i1 && i1 <= nx) << i0 << " " << i1;
    ASSERT_TRUE(0 <= j0 && j0 < j1 && j1 <= ny) << j0 << " " << j1;
    for (long j = j0; j < j1; ++j)
      for (long i = i0; i < i1; ++i) ++count[i + j * nx];
  }
  std::size_t occupied = 0;
  for (long j = 0; j < ny; ++j)
    for (long i = 0; i < nx; ++i) {
      const int expected = w.occupiedCell(i, j) ? 1 : 0;
      occupied += expected;
      ASSERT_EQ(count[i + j * nx], expected) << "cell " << i << "," << j;
    }
  EXPECT_EQ(occupied, w.occupiedCellCount());
  const std::size_t n_border = boxes.size() - w.cellBoxCount();
  EXPECT_EQ(n_border, w.borderWalls() ? 4u : 0u);
  for (std::size_t k = w.cellBoxCount(); k < boxes.size(); ++k) {
    const Box& x = boxes[k];
    // Outside the map: no overlap of positive area with bounds().
    const double ox = std::min(x.x_max, b.x_max) - std::max(x.x_min, b.x_min);
    const double oy = std::min(x.y_max, b.y_max) - std::max(x.y_min, b.y_min);
    EXPECT_TRUE(ox <= 1e-9 || oy <= 1e-9) << "border box overlaps the map";
    for (std::size_t m = w.cellBoxCount(); m < k; ++m) {
      const Box& y = boxes[m];
      const double px = std::min(x.x_max, y.x_max) - std::max(x.x_min, y.x_min);
      const double py = std::min(x.y_max, y.y_max) - std::max(x.y_min, y.y_min);
      EXPECT_TRUE(px <= 1e-9 || py <= 1e-9) << "border boxes overlap";
    }
  }
}

/// Brute force: distance from (x, y) to the nearest occupied cell square
/// (and to the map edge with border walls).
double bruteClearance(const OccupancyWorld& w, double x, double y) {
  const Box b = w.bounds();
  const double r = w.resolution();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < w.cellsY(); ++j)
    for (std::size_t i = 0; i < w.cellsX(); ++i) {
      if (!w.occupiedCell(static_cast<long>(i), static_cast<long>(j))) continue;
      const double cx0 = b.x_min + i * r, cy0 = b.y_min + j * r;
      const double dx = std::max({cx0 - x, 0.0, x - (cx0 + r)});
      const double dy = std::max({cy0 - y, 0.0, y - (cy0 + r)});
      best = std::min(best, std::hypot(dx, dy));
    }
  if (w.borderWalls())
    best = std::min({best, x - b.x_min, b.x_max - x, y - b.y_min, b.y_max - y});
  return best;
}

/// Breadth-first search over cell centres whose clearance is at least
/// `min_clearance_m`: can a disc of that radius get from a to b?
bool reachable(const OccupancyWorld& w, double ax, double ay, double bx,
               double by, double min_clearance_m) {
  const Box bd = w.bounds();
  const double r = w.resolution();
  const long nx = static_cast<long>(w.cellsX()),
             ny = static_cast<long>(w.cellsY());
  auto cellOf = [&](double x, double y) {
    return std::make_pair(static_cast<long>((x - bd.x_min) / r),
                          static_cast<long>((y - bd.y_min) / r));
  };
  auto ok = [&](long i, long j) {
    return i >= 0 && j >= 0 && i < nx && j < ny &&
           w.clearance(bd.x_min + (i + 0.5) * r, bd.y_min + (j + 0.5) * r) >=
               min_clearance_m;
  };
  const auto [ai, aj] = cellOf(ax, ay);
  const auto [bi, bj] = cellOf(bx, by);
  if (!ok(ai, aj) || !ok(bi, bj)) return false;
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(nx * ny), 0);
  std::queue<std::pair<long, long>> q;
  q.push({ai, aj});
  seen[ai + aj * nx] = 1;
  while (!q.empty()) {
    const auto [i, j] = q.front();
    q.pop();
    if (i == bi && j == bj) return true;
    const long di[] = {1, -1, 0, 0}, dj[] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const long u = i + di[k], v = j + dj[k];
      if (!ok(u, v) || seen[u + v * nx]) continue;
      seen[u + v * nx] = 1;
      q.push({u, v});
    }
  }
  return false;
}

// ------------------------------------------------------------------ empty --

TEST(WorldEmpty, RectangleWithBorderWalls) {
  TempDir dir;
  const auto w = loadIni(dir,
                         "[world]\n"
                         "type = empty\n"
                         "width_m = 10\nheight_m = 6\n"
                         "center_x_m = 1\ncenter_y_m = 2\n"
                         "resolution_m = 0.1\n");
  const Box b = w.bounds();
  EXPECT_NEAR(b.x_min, -4.0, 1e-6);
  EXPECT_NEAR(b.x_max, 6.0, 1e-5);
  EXPECT_NEAR(b.y_min, -1.0, 1e-6);
  EXPECT_NEAR(b.y_max, 5.0, 1e-5);
  EXPECT_EQ(w.cellsX(), 100u);
  EXPECT_EQ(w.cellsY(), 60u);
  EXPECT_EQ(w.occupiedCellCount(), 0u);
  EXPECT_FALSE(w.occupied(1, 2));
  EXPECT_FALSE(w.occupied(5.99, 4.99));
  EXPECT_FALSE(w.occupied(-3.99, -0.99));
  EXPECT_TRUE(w.occupied(6.01, 2));
  EXPECT_TRUE(w.occupied(1, -1.01));
  EXPECT_TRUE(w.occupied(-4.0001, 2));  // just left: floor, not truncation
  EXPECT_TRUE(w.occupied(1e9, 2));
  EXPECT_TRUE(w.occupied(std::nan(""), 2));
  EXPECT_EQ(w.cellBoxCount(), 0u);
  ASSERT_EQ(w.wallBoxes().size(), 4u);
  expectExactCover(w);
  EXPECT_NEAR(w.clearance(1, 2), 3.0, 1e-5);
  EXPECT_NEAR(w.clearance(5.5, 2), 0.5, 1e-5);
  EXPECT_EQ(w.clearance(7, 2), 0.0);
  EXPECT_DOUBLE_EQ(w.wallHeight(), 0.5);

  // The ray-casting grid sees the border: one occupied frame cell.
  const auto& g = w.grid();
  EXPECT_EQ(g.getSizeX(), 102u);
  EXPECT_EQ(g.getSizeY(), 62u);
  EXPECT_LT(g.getCell(0, 30), 0.1f);
  EXPECT_GT(g.getCell(1, 30), 0.9f);
  float range = 0;
  bool valid = false;
  g.simulateScanRay(1.0, 2.0, 0.0, range, valid, 20.0);
  EXPECT_TRUE(valid);
  EXPECT_NEAR(range, 5.0, 0.11);  // the east edge, within a ray step
}

TEST(WorldEmpty, WithoutBorderWallsNothingIsHit) {
  TempDir dir;
  const auto w = loadIni(dir,
                         "[world]\ntype = empty\nwidth_m = 4\nheight_m = 2\n"
                         "border_walls = false\nwall_height_m = 0.3\n");
  EXPECT_FALSE(w.occupied(100, 100));
  EXPECT_TRUE(w.wallBoxes().empty());
  EXPECT_TRUE(std::isinf(w.clearance(0, 0)));
  EXPECT_EQ(w.grid().getSizeX(), 80u);  // default resolution 0.05, no frame
  EXPECT_DOUBLE_EQ(w.wallHeight(), 0.3);
  float range = 0;
  bool valid = true;
  w.grid().simulateScanRay(0.0, 0.0, 0.0, range, valid, 20.0);
  EXPECT_FALSE(valid);
}

// ------------------------------------------------------------------ image --

TEST(WorldImage, OnePixelLandsWhereOriginAndResolutionSay) {
  TempDir dir;
  // 8 x 5 pixels, white except the pixel at column 6, row 1 from the TOP,
  // i.e. cell (6, 3) counted from the bottom.
  std::vector<std::vector<std::uint8_t>> rows(
      5, std::vector<std::uint8_t>(8, 255));
  rows[1][6] = 0;
  writePgm(dir.file("dot.pgm"), rows);
  const auto w = loadIni(dir,
                         "[world]\ntype = image\nfile = dot.pgm\n"
                         "resolution_m = 0.25\n"
                         "origin_x_m = -1\norigin_y_m = 2\n");
  const Box b = w.bounds();
  EXPECT_NEAR(b.x_min, -1.0, 1e-6);
  EXPECT_NEAR(b.y_min, 2.0, 1e-6);
  EXPECT_NEAR(b.x_max, -1.0 + 8 * 0.25, 1e-6);
  EXPECT_NEAR(b.y_max, 2.0 + 5 * 0.25, 1e-6);
  EXPECT_DOUBLE_EQ(w.resolution(), 0.25);
  ASSERT_EQ(w.occupiedCellCount(), 1u);
  EXPECT_TRUE(w.occupiedCell(6, 3));
  // The pixel covers x in [0.5, 0.75], y in [2.75, 3.0].
  EXPECT_TRUE(w.occupied(0.625, 2.875));
  EXPECT_TRUE(w.occupied(0.501, 2.751));
  EXPECT_TRUE(w.occupied(0.749, 2.999));
  EXPECT_FALSE(w.occupied(0.49, 2.875));
  EXPECT_FALSE(w.occupied(0.76, 2.875));
  EXPECT_FALSE(w.occupied(0.625, 2.74));
  EXPECT_FALSE(w.occupied(0.625, 3.01));
  ASSERT_EQ(w.cellBoxCount(), 1u);
  const Box& box = w.wallBoxes()[0];
  EXPECT_NEAR(box.x_min, 0.5, 1e-6);
  EXPECT_NEAR(box.x_max, 0.75, 1e-6);
  EXPECT_NEAR(box.y_min, 2.75, 1e-6);
  EXPECT_NEAR(box.y_max, 3.0, 1e-6);
  // MRPT's own lookup in the ray-casting grid agrees.
  EXPECT_LT(w.grid().getPos(0.625f, 2.875f), 0.5f);
  EXPECT_GT(w.grid().getPos(0.375f, 2.875f), 0.5f);
  // Clearance to the pixel's square, not its centre.
  EXPECT_NEAR(w.clearance(0.625, 2.875 - 0.3), 0.175, 1e-9);
}

TEST(WorldImage, SizeEqualToTheDefaultGridStillGetsOriginAndResolution) {
  // MRPT's loadFromBitmap() ignores resolution and origin when the grid
  // already has the image's size; a default grid is 800 x 800 cells.
  TempDir dir;
  mrpt::img::CImage img(800, 800, mrpt::img::CH_GRAY);
  img.filledRectangle(0, 0, 799, 799, mrpt::img::TColor(255, 255, 255));
  img.filledRectangle(0, 799, 0, 799,
                      mrpt::img::TColor(0, 0, 0));  // bottom-left
  ASSERT_TRUE(img.saveToFile(dir.file("big.png")));
  const auto w =
      loadIni(dir,
              "[world]\ntype = image\nfile = big.png\n"
              "resolution_m = 0.1\norigin_x_m = 3\norigin_y_m = -4\n");
  EXPECT_NEAR(w.bounds().x_min, 3.0, 1e-6);
  EXPECT_NEAR(w.bounds().y_min, -4.0, 1e-6);
  EXPECT_NEAR(w.bounds().x_max, 83.0, 1e-4);
  EXPECT_DOUBLE_EQ(w.resolution(), static_cast<double>(0.1f));
  EXPECT_EQ(w.occupiedCellCount(), 1u);
  EXPECT_TRUE(w.occupied(3.05, -3.95));
}

TEST(WorldImage, PngGreyLevelsAgainstTheThreshold) {
  TempDir dir;
  // A 6 x 2 PNG: grey levels left to right, bottom row all black.
  mrpt::img::CImage img(6, 2, mrpt::img::CH_GRAY);
  const std::uint8_t grey[6] = {0, 60, 100, 160, 220, 255};
  for (unsigned x = 0; x < 6; ++x) {
    *img.ptr<std::uint8_t>(x, 0) = grey[x];
    *img.ptr<std::uint8_t>(x, 1) = 0;
  }
  ASSERT_TRUE(img.saveToFile(dir.file("grey.png")));
  auto occupiedTop = [&](const std::string& threshold) {
    const auto w = loadIni(dir,
                           "[world]\ntype = image\nfile = grey.png\n"
                           "resolution_m = 1\noccupied_threshold = " +
                               threshold + "\n");
    std::string s;
    for (long i = 0; i < 6; ++i) s += w.occupiedCell(i, 1) ? '#' : '.';
    for (long i = 0; i < 6; ++i) EXPECT_TRUE(w.occupiedCell(i, 0));
    return s;
  };
  // P(occupied) = 1 - grey / 255 (then MRPT's 8-bit log-odds rounding):
  // 1, 0.76, 0.61, 0.37, 0.14, 0.
  EXPECT_EQ(occupiedTop("0.5"), "###...");
  EXPECT_EQ(occupiedTop("0.7"), "##....");
  EXPECT_EQ(occupiedTop("0.2"), "####..");
}

// ---------------------------------------------------------------- gridmap --

TEST(WorldGridmap, PlainAndGzipLoadTheSameCells) {
  TempDir dir;
  COccupancyGridMap2D g(-1.0f, 3.0f, -2.0f, 1.0f, 0.1f);
  for (unsigned j = 0; j < g.getSizeY(); ++j)
    for (unsigned i = 0; i < g.getSizeX(); ++i)
      g.setCell(static_cast<int>(i), static_cast<int>(j), 1.0f);
  g.setPos(0.55f, 0.55f, 0.0f);    // certainly occupied
  g.setPos(2.05f, -1.05f, 0.1f);   // P(occ) 0.9
  g.setPos(1.05f, 0.05f, 0.3f);    // P(occ) 0.7
  g.setPos(-0.95f, -1.95f, 0.5f);  // unknown
  writeGridmap(dir.file("m.gridmap"), g, false);
  writeGridmap(dir.file("m.gridmap.gz"), g, true);
  EXPECT_NE(readBytes(dir.file("m.gridmap")),
            readBytes(dir.file("m.gridmap.gz")));
  for (const char* file : {"m.gridmap", "m.gridmap.gz"}) {
    SCOPED_TRACE(file);
    const auto w = loadIni(
        dir, std::string("[world]\ntype = gridmap\nfile = ") + file + "\n");
    EXPECT_NEAR(w.bounds().x_min, -1.0, 1e-6);
    EXPECT_NEAR(w.bounds().y_max, 1.0, 1e-5);
    EXPECT_EQ(w.cellsX(), 40u);
    EXPECT_EQ(w.cellsY(), 30u);
    // The unknown cell (P exactly 0.5) is a wall by default.
    EXPECT_EQ(w.occupiedCellCount(), 4u);
    EXPECT_EQ(w.unknownCellCount(), 1u);
    EXPECT_TRUE(w.unknownOccupied());
    EXPECT_TRUE(w.occupied(0.55, 0.55));
    EXPECT_TRUE(w.occupied(2.05, -1.05));
    EXPECT_TRUE(w.occupied(1.05, 0.05));
    EXPECT_TRUE(w.occupied(-0.95, -1.95));
    EXPECT_FALSE(w.occupied(0.65, 0.55));
    expectExactCover(w);
  }
  // Thresholds decide the known cells: 0.8 drops the P = 0.7 cell; the
  // unknown one follows `unknown` whatever the threshold.
  const auto hi = loadIni(dir,
                          "[world]\ntype = gridmap\nfile = m.gridmap.gz\n"
                          "occupied_threshold = 0.8\n");
  EXPECT_FALSE(hi.occupied(1.05, 0.05));
  EXPECT_TRUE(hi.occupied(2.05, -1.05));
  EXPECT_TRUE(hi.occupied(-0.95, -1.95));
  const auto lo = loadIni(dir,
                          "[world]\ntype = gridmap\nfile = m.gridmap.gz\n"
                          "occupied_threshold = 0.4\nunknown = free\n");
  EXPECT_FALSE(lo.occupied(-0.95, -1.95));
  EXPECT_EQ(lo.occupiedCellCount(), 3u);
  EXPECT_EQ(lo.unknownCellCount(), 1u);
  EXPECT_FALSE(lo.unknownOccupied());
}

TEST(WorldGridmap, MrptShippedDatasetsLoad) {
  const std::vector<std::string> candidates{
      "/usr/share/mrpt/datasets/uwb_ro-localization_demo_map.gridmap.gz",
      "/usr/share/mrpt/datasets/2006-MalagaCampus.gridmap.gz"};
  int loaded = 0;
  for (const auto& f : candidates) {
    if (!fs::exists(f)) continue;
    SCOPED_TRACE(f);
    TempDir dir;
    const auto w = loadIni(dir, "[world]\ntype = gridmap\nfile = " + f + "\n");
    EXPECT_GT(w.occupiedCellCount(), 1000u);
    EXPECT_LT(w.cellBoxCount(), w.occupiedCellCount());
    if (w.cellsX() * w.cellsY() < 1000000) expectExactCover(w);
    ++loaded;
  }
  const std::string png =
      "/usr/share/mrpt/datasets/graphslam-engine-demos/basic_map.png";
  if (fs::exists(png)) {
    TempDir dir;
    const auto w = loadIni(dir, "[world]\ntype = image\nfile = " + png +
                                    "\nresolution_m = 0.05\n"
                                    "origin_x_m = -16\norigin_y_m = -10\n");
    EXPECT_EQ(w.cellsX(), 640u);
    EXPECT_EQ(w.cellsY(), 400u);
    EXPECT_GT(w.occupiedCellCount(), 0u);
    expectExactCover(w);
    ++loaded;
  }
  if (loaded == 0) GTEST_SKIP() << "no MRPT example maps in /usr/share/mrpt";
}

// --------------------------------------------------------------- ros_yaml --

TEST(WorldRosYaml, TrinaryScaleAndNegate) {
  TempDir dir;
  // 5 x 2 pixels, top row: black, free (254), unknown (205), mid grey (100),
  // white; bottom row all free.
  writePgm(dir.file("m.pgm"),
           {{0, 254, 205, 100, 255}, {254, 254, 254, 254, 254}});
  auto yaml = [&](const std::string& extra) {
    writeText(dir.file("m.yaml"),
              "image: m.pgm\nresolution: 0.1\norigin: [-0.5, -0.1, 0.0]\n"
              "occupied_thresh: 0.65\nfree_thresh: 0.196\n" +
                  extra);
  };
  auto top = [&](const std::string& threshold,
                 const std::string& unknown = "occupied") {
    const auto w = loadIni(dir,
                           "[world]\ntype = ros_yaml\nfile = m.yaml\n"
                           "occupied_threshold = " +
                               threshold + "\nunknown = " + unknown + "\n");
    EXPECT_NEAR(w.bounds().x_min, -0.5, 1e-6);
    EXPECT_NEAR(w.bounds().y_min, -0.1, 1e-6);
    EXPECT_EQ(w.cellsX(), 5u);
    EXPECT_EQ(w.cellsY(), 2u);
    std::string s;
    for (long i = 0; i < 5; ++i) s += w.occupiedCell(i, 1) ? '#' : '.';
    return s;
  };
  yaml("negate: 0\n");
  // p = (255 - grey) / 255: 1, 0.004, 0.196, 0.61, 0. Trinary: occupied,
  // free, unknown, unknown, free.
  // Unknown cells are walls by default (unknown = occupied), free with
  // unknown = free, whatever the threshold.
  EXPECT_EQ(top("0.5"), "#.##.");
  EXPECT_EQ(top("0.4"), "#.##.");
  EXPECT_EQ(top("0.5", "free"), "#....");
  EXPECT_EQ(top("0.4", "free"), "#....");
  yaml("negate: 0\nmode: scale\n");
  // Scale: 0.61 maps to 0.99 (0.61 - 0.196) / (0.65 - 0.196) = 0.90; a
  // scale map has no unknown cells, so `unknown` changes nothing.
  EXPECT_EQ(top("0.5"), "#..#.");
  EXPECT_EQ(top("0.5", "free"), "#..#.");
  yaml("negate: 1\n");
  // Negated: p = grey / 255: 0, 0.996, 0.80, 0.39 (unknown), 1.
  EXPECT_EQ(top("0.5"), ".####");
  EXPECT_EQ(top("0.5", "free"), ".##.#");
}

// ---------------------------------------------------------- unknown cells --

/// The range MRPT's laser simulator (what formsim's laser uses) reads on
/// the grid of `w` from (x, y) along heading `yaw`.
double rayRange(const OccupancyWorld& w, double x, double y, double yaw) {
  mrpt::obs::CObservation2DRangeScan scan;
  scan.aperture = 0.02f;
  scan.rightToLeft = true;
  scan.maxRange = 5.0f;
  w.grid().laserScanSimulator(scan, mrpt::poses::CPose2D(x, y, yaw), 0.5f, 3);
  EXPECT_EQ(scan.getScanSize(), 3u);
  if (!scan.getScanRangeValidity(1)) return -1.0;
  return scan.getScanRange(1);
}

/// Whether some wall box (the physics bodies) contains (x, y).
bool inSomeBox(const OccupancyWorld& w, double x, double y) {
  for (const Box& b : w.wallBoxes())
    if (x >= b.x_min && x <= b.x_max && y >= b.y_min && y <= b.y_max)
      return true;
  return false;
}

// tests/data/pillar_trinary: a pillar ROS SLAM left as an open ring of
// occupied cells around unknown ones (gap on the east side). By default
// (unknown = occupied) the pillar is solid for the physics (wall boxes),
// the laser and clearance(); with unknown = free a robot could drive in
// through the gap, and the laser sees through to the far side of the ring.
TEST(WorldUnknown, RosTrinaryPillarIsSolidByDefault) {
  const std::string data = std::string(FORMSIM_SOURCE_DIR) + "/tests/data/";
  const auto w = OccupancyWorld::load(data + "pillar_trinary.ini");
  ASSERT_EQ(w.cellsX(), 40u);
  ASSERT_EQ(w.cellsY(), 40u);
  // Ring 7 x 7 - 5 x 5 = 24 cells less the 5 of the gap; unknown: the 5 x 5
  // interior and the 4-row strip along the top.
  EXPECT_EQ(w.unknownCellCount(), 25u + 4u * 40u);
  EXPECT_EQ(w.occupiedCellCount(), 19u + 25u + 160u);
  EXPECT_TRUE(w.unknownOccupied());
  const double cx = 0.025, cy = 0.025;  // the pillar's centre cell
  EXPECT_TRUE(w.occupied(cx, cy));
  EXPECT_EQ(w.clearance(cx, cy), 0.0);
  EXPECT_TRUE(w.occupied(-0.5, 0.85));  // the unknown strip
  EXPECT_FALSE(w.occupied(0.175, cy));  // the gap itself is free
  EXPECT_TRUE(inSomeBox(w, cx, cy));
  EXPECT_TRUE(inSomeBox(w, 0.125, cy));  // the unknown cell behind the gap
  expectExactCover(w);
  // The laser, from the east through the gap: the unknown cells' east face
  // at x = 0.15 (0.65 m away); from the west: the ring at x = -0.15.
  // MRPT marches rays cell by cell: within one cell (measured: 0.68).
  EXPECT_NEAR(rayRange(w, 0.8, cy, M_PI), 0.65, 0.05);
  EXPECT_NEAR(rayRange(w, -0.8, cy, 0.0), 0.65, 0.05);

  // unknown = free: the same map, the pillar hollow.
  TempDir dir;
  const auto f = loadIni(dir, "[world]\ntype = ros_yaml\nfile = " + data +
                                  "pillar_trinary.yaml\nunknown = free\n");
  EXPECT_EQ(f.unknownCellCount(), 185u);
  EXPECT_EQ(f.occupiedCellCount(), 19u);
  EXPECT_FALSE(f.unknownOccupied());
  EXPECT_FALSE(f.occupied(cx, cy));
  EXPECT_FALSE(inSomeBox(f, cx, cy));
  EXPECT_GT(f.clearance(cx, cy), 0.09);
  // Through the gap and the hollow to the ring's inner west face, x = -0.1.
  EXPECT_NEAR(rayRange(f, 0.8, cy, M_PI), 0.9, 0.05);
  expectExactCover(f);
}

TEST(WorldUnknown, ImageGreyAndErrors) {
  TempDir dir;
  // Grey 126 is known occupied (P(free) 0.494), 127 and 130 are what MRPT
  // stores as P = 0.5 exactly (unknown), 131 is free.
  writePgm(dir.file("g.pgm"), {{126, 127, 130, 131}});
  auto row = [&](const std::string& unknown) {
    const auto w = loadIni(dir,
                           "[world]\ntype = image\nfile = g.pgm\n"
                           "resolution_m = 0.1\n" +
                               unknown);
    std::string s;
    for (long i = 0; i < 4; ++i) s += w.occupiedCell(i, 0) ? '#' : '.';
    EXPECT_EQ(w.unknownCellCount(), 2u);
    return s;
  };
  EXPECT_EQ(row(""), "###.");
  EXPECT_EQ(row("unknown = occupied\n"), "###.");
  EXPECT_EQ(row("unknown = free\n"), "#...");
  const std::string ini = dir.file("world.ini");
  expectNames(loadIniError(dir,
                           "[world]\ntype = image\nfile = g.pgm\n"
                           "unknown = maybe\n"),
              ini, "unknown", "maybe", "occupied");
  expectNames(loadIniError(dir, "[world]\ntype = empty\nunknown = free\n"), ini,
              "unknown", "free", "type = image, gridmap or ros_yaml");
}

// ------------------------------------------------------------ box merging --

TEST(WorldBoxes, SimpleShapes) {
  // Full grid: one box. Checkerboard: one box per cell. An L: two boxes.
  const int n = 8;
  std::vector<std::uint8_t> full(n * n, 1), checker(n * n), ell(n * n, 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      checker[i + j * n] = (i + j) % 2;
      ell[i + j * n] = (i == 0 || j == 0);
    }
  const auto wf = OccupancyWorld::fromGrid(makeGrid(0, 0, n, n, 0.5f, full));
  EXPECT_EQ(wf.cellBoxCount(), 1u);
  expectExactCover(wf);
  const auto wc = OccupancyWorld::fromGrid(makeGrid(0, 0, n, n, 0.5f, checker));
  EXPECT_EQ(wc.cellBoxCount(), static_cast<std::size_t>(n * n / 2));
  expectExactCover(wc);
  const auto wl = OccupancyWorld::fromGrid(makeGrid(0, 0, n, n, 0.5f, ell));
  EXPECT_EQ(wl.cellBoxCount(), 2u);
  expectExactCover(wl);
  EXPECT_EQ(wl.occupiedCellCount(), static_cast<std::size_t>(2 * n - 1));
}

TEST(WorldBoxes, RandomMapsAreCoveredExactlyAndDisjointly) {
  std::uint32_t seed = 20240611;
  for (const double density : {0.02, 0.1, 0.3, 0.6, 0.9}) {
    for (const bool border : {true, false}) {
      SCOPED_TRACE("density " + std::to_string(density));
      const int nx = 37, ny = 23;
      const auto occ = randomOccupancy(nx, ny, density, seed++);
      const auto w = OccupancyWorld::fromGrid(
          makeGrid(-2.0f, 1.5f, nx, ny, 0.1f, occ), 0.5, border);
      std::size_t n = 0;
      for (auto c : occ) n += c;
      EXPECT_EQ(w.occupiedCellCount(), n);
      expectExactCover(w);
    }
  }
}

// -------------------------------------------------------------- clearance --

TEST(WorldClearance, MatchesBruteForceOnRandomMaps) {
  std::uint32_t seed = 7;
  double worst = 0;
  for (const double density : {0.005, 0.03, 0.15, 0.4}) {
    for (const bool border : {false, true}) {
      const int nx = 40, ny = 30;
      const auto occ = randomOccupancy(nx, ny, density, seed++);
      const auto w = OccupancyWorld::fromGrid(
          makeGrid(-2.0f, 1.0f, nx, ny, 0.1f, occ), 0.5, border);
      const Box b = w.bounds();
      std::mt19937 rng(seed++);
      std::uniform_real_distribution<double> ux(b.x_min, b.x_max),
          uy(b.y_min, b.y_max);
      for (int k = 0; k < 4000; ++k) {
        const double x = ux(rng), y = uy(rng);
        const double c = w.clearance(x, y), ref = bruteClearance(w, x, y);
        ASSERT_NEAR(c, ref, 1e-9)
            << "density " << density << " at " << x << "," << y;
        worst = std::max(worst, std::fabs(c - ref));
        EXPECT_EQ(c == 0.0, w.occupied(x, y)) << x << "," << y;
      }
      // Cell corners and centres too (ties are most common there).
      for (std::size_t j = 0; j <= w.cellsY(); j += 3)
        for (std::size_t i = 0; i <= w.cellsX(); i += 3)
          for (const double f : {0.0, 0.5}) {
            const double x =
                std::min(b.x_min + (i + f) * w.resolution(), b.x_max - 1e-9);
            const double y =
                std::min(b.y_min + (j + f) * w.resolution(), b.y_max - 1e-9);
            ASSERT_NEAR(w.clearance(x, y), bruteClearance(w, x, y), 1e-9);
          }
    }
  }
  RecordProperty("worst_abs_error_m", std::to_string(worst));
}

TEST(WorldClearance, OutsideTheMapWithoutBorderIsAnUpperBound) {
  std::vector<std::uint8_t> occ(10 * 10, 0);
  occ[5 + 5 * 10] = 1;
  const auto w =
      OccupancyWorld::fromGrid(makeGrid(0, 0, 10, 10, 1.0f, occ), 0.5, false);
  EXPECT_NEAR(w.clearance(5.5, 12.0), 6.0, 1e-9);  // straight above: exact
  const double c = w.clearance(-3.0, -4.0);
  EXPECT_GE(c + 1e-9, bruteClearance(w, -3.0, -4.0));
  EXPECT_NEAR(w.clearance(5.5, 5.5), 0.0, 0.0);
  EXPECT_NEAR(w.clearance(7.0, 5.5), 1.0, 1e-9);
  EXPECT_NEAR(w.clearance(7.0, 7.0), std::hypot(1.0, 1.0), 1e-9);
}

// --------------------------------------------------------- shipped worlds --

TEST(WorldShipped, EmptyArenaCoversTheThesisScenarios) {
  const auto w = OccupancyWorld::load(kWorlds + "empty_arena.ini");
  EXPECT_EQ(w.occupiedCellCount(), 0u);
  EXPECT_EQ(w.wallBoxes().size(), 4u);
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{
           {-40, 15}, {10, -25}, {5, 5}, {95, 5}, {5, 95}})
    EXPECT_FALSE(w.occupied(x, y)) << x << "," << y;
  EXPECT_NEAR(w.clearance(5, 5), 95.0, 1e-4);
  // MRPT keeps grid limits as float: ~1e-8 relative.
  EXPECT_NEAR(w.bounds().x_min, -100.0, 1e-5);
  EXPECT_NEAR(w.bounds().y_max, 100.0, 1e-5);
}

TEST(WorldShipped, OfficeRoomsAreReachableThroughTheDoors) {
  const auto w = OccupancyWorld::load(kWorlds + "office.ini");
  EXPECT_EQ(w.cellsX(), 400u);
  EXPECT_EQ(w.cellsY(), 300u);
  EXPECT_NEAR(w.bounds().x_min, -10.0, 1e-6);
  EXPECT_NEAR(w.bounds().y_min, -7.5, 1e-6);
  // The corridor (y in [-1.4, 1.4]) is free, its south wall (y in [-1.6,
  // -1.4]) is a wall except at the doors (e.g. x in [-8, -6.8]).
  EXPECT_FALSE(w.occupied(-5, 0.9));
  EXPECT_TRUE(w.occupied(-9, -1.5));
  EXPECT_FALSE(w.occupied(-7.4, -1.5));
  EXPECT_TRUE(w.occupied(0, 0));  // the corridor pillar, |x|, |y| < 0.2
  // Few boxes for many cells.
  EXPECT_GT(w.occupiedCellCount(), 5000u);
  EXPECT_LT(w.cellBoxCount() * 50, w.occupiedCellCount())
      << w.cellBoxCount() << " boxes";
  expectExactCover(w);
  // A disc of radius 0.4 m (a Burger with margin) reaches every room from
  // the corridor: all doors are at least 0.9 m wide.
  const std::vector<std::pair<double, double>> rooms{
      {-8.0, -4.5}, {-2.5, -4.5}, {2.5, -4.5}, {6.0, -4.5},  // south
      {-6.4, 4.7},  {1.0, 4.5},   {7.0, 4.0}};               // north
  for (const auto& [x, y] : rooms)
    EXPECT_TRUE(reachable(w, -9.0, 0.0, x, y, 0.4)) << x << "," << y;
  EXPECT_FALSE(reachable(w, -9.0, 0.0, 2.5, -4.5, 0.7));  // doors too narrow
  // The binarised grid agrees with occupied() everywhere.
  const Box b = w.bounds();
  for (std::size_t j = 0; j < w.cellsY(); ++j)
    for (std::size_t i = 0; i < w.cellsX(); ++i) {
      const double x = b.x_min + (i + 0.5) * w.resolution(),
                   y = b.y_min + (j + 0.5) * w.resolution();
      ASSERT_EQ(
          w.grid().getPos(static_cast<float>(x), static_cast<float>(y)) < 0.5f,
          w.occupied(x, y));
    }
}

TEST(WorldShipped, CorridorIsPassableEndToEnd) {
  const auto w = OccupancyWorld::load(kWorlds + "corridor.ini");
  EXPECT_NEAR(w.bounds().x_min, -2.0, 1e-6);
  EXPECT_NEAR(w.bounds().x_max, 34.0, 1e-4);
  EXPECT_NEAR(w.bounds().y_min, -1.5, 1e-6);
  EXPECT_GT(w.occupiedCellCount(), 1000u);
  EXPECT_LT(w.cellBoxCount() * 20, w.occupiedCellCount());
  EXPECT_TRUE(reachable(w, -1.0, 0.0, 33.0, 0.0, 0.5));
  EXPECT_TRUE(w.occupied(6.2, 0.0));  // the middle pillar at map x = 8
  expectExactCover(w);
}

TEST(WorldShipped, RosExampleAndItsGridmapAreTheSameMap) {
  const auto ros = OccupancyWorld::load(kWorlds + "ros_example.ini");
  const auto gm = OccupancyWorld::load(kWorlds + "ros_example_gridmap.ini");
  ASSERT_EQ(ros.cellsX(), 80u);
  ASSERT_EQ(ros.cellsY(), 60u);
  ASSERT_EQ(gm.cellsX(), ros.cellsX());
  ASSERT_EQ(gm.cellsY(), ros.cellsY());
  EXPECT_NEAR(gm.bounds().x_min, ros.bounds().x_min, 1e-6);
  EXPECT_NEAR(gm.bounds().y_min, ros.bounds().y_min, 1e-6);
  for (long j = 0; j < 60; ++j)
    for (long i = 0; i < 80; ++i)
      ASSERT_EQ(ros.occupiedCell(i, j), gm.occupiedCell(i, j)) << i << "," << j;
  // Room interior free, wall ring and box occupied, grey outside free.
  EXPECT_FALSE(ros.occupied(-1.0, 0.0));
  EXPECT_TRUE(ros.occupied(-1.7, 0.0));    // west wall, x in [-1.75, -1.65]
  EXPECT_TRUE(ros.occupied(0.75, -0.25));  // the box
  EXPECT_TRUE(ros.occupied(-1.9, 0.0));    // unknown margin: a wall
  EXPECT_EQ(ros.occupiedCellCount(), gm.occupiedCellCount());
  // Both formats mark the same cells unknown (1300: the grey margin).
  EXPECT_EQ(ros.unknownCellCount(), 1300u);
  EXPECT_EQ(gm.unknownCellCount(), ros.unknownCellCount());
}

TEST(WorldShipped, CopiesShareTheLoadedData) {
  const auto a = OccupancyWorld::load(kWorlds + "corridor.ini");
  const OccupancyWorld b = a;
  EXPECT_EQ(&a.grid(), &b.grid());
  EXPECT_EQ(a.wallBoxes().size(), b.wallBoxes().size());
}

// ----------------------------------------------------------------- errors --

TEST(WorldErrors, MissingFiles) {
  TempDir dir;
  const std::string ini = dir.file("world.ini");
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = nope.png\n"),
              ini, "file", "nope.png", "not found");
  expectNames(loadIniError(dir, "[world]\ntype = gridmap\n"), ini, "file", "",
              "a data file");
  const auto e =
      inputErrorOf([&] { OccupancyWorld::load(dir.file("missing.ini")); });
  EXPECT_NE(std::string(e.what()).find("missing.ini"), std::string::npos);
}

TEST(WorldErrors, NotAnImage) {
  TempDir dir;
  std::mt19937 rng(3);
  std::string junk(4096, '\0');
  for (auto& c : junk) c = static_cast<char>(rng());
  writeText(dir.file("junk.png"), junk);
  writeText(dir.file("empty.png"), "");
  const std::string ini = dir.file("world.ini");
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = junk.png\n"),
              ini, "file", "junk.png", "PNG, PNM (PGM/PPM/PBM), BMP or JPEG");
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = empty.png\n"),
              ini, "file", "empty.png", "PNG, PNM (PGM/PPM/PBM), BMP or JPEG");
  fs::create_directories(dir.file("adir.png"));
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = adir.png\n"),
              ini, "file", "adir.png", "regular file");
}

TEST(WorldErrors, BrokenGridmaps) {
  TempDir dir;
  const std::string ini = dir.file("world.ini");
  COccupancyGridMap2D g(0.0f, 20.0f, 0.0f, 10.0f, 0.05f);
  writeGridmap(dir.file("ok.gridmap.gz"), g, true);
  writeGridmap(dir.file("ok.gridmap"), g, false);
  const std::string gz = readBytes(dir.file("ok.gridmap.gz"));
  const std::string raw = readBytes(dir.file("ok.gridmap"));
  ASSERT_GT(gz.size(), 100u);

  writeText(dir.file("cut.gridmap.gz"), gz.substr(0, gz.size() / 2));
  expectNames(loadIniError(dir,
                           "[world]\ntype = gridmap\nfile = "
                           "cut.gridmap.gz\n"),
              ini, "file", "cut.gridmap.gz", "truncated");
  writeText(dir.file("cut.gridmap"), raw.substr(0, raw.size() / 2));
  expectNames(loadIniError(dir,
                           "[world]\ntype = gridmap\nfile = "
                           "cut.gridmap\n"),
              ini, "file", "cut.gridmap", "truncated");
  writeText(dir.file("tail.gridmap"), raw.substr(0, raw.size() - 10));
  expectNames(loadIniError(dir,
                           "[world]\ntype = gridmap\nfile = "
                           "tail.gridmap\n"),
              ini, "file", "tail.gridmap", "could not be read");

  // A header claiming a huge grid (x_max patched to 1e6) must not make MRPT
  // allocate it.
  std::string huge = raw;
  // Header: length byte (0x80 | n), class name (n bytes), version, bits
  // per cell, size_x, size_y, x_min, x_max...
  const std::size_t name_len = static_cast<unsigned char>(raw[0]) & 0x7F;
  const std::size_t x_max_at = 1 + name_len + 1 + 1 + 4 + 4 + 4;
  const float big = 1e6f;
  std::memcpy(&huge[x_max_at], &big, sizeof big);
  writeText(dir.file("huge.gridmap"), huge);
  expectNames(loadIniError(dir,
                           "[world]\ntype = gridmap\nfile = "
                           "huge.gridmap\n"),
              ini, "file", "huge.gridmap", "corrupt grid header");

  std::mt19937 rng(5);
  std::string junk(3000, '\0');
  for (auto& c : junk) c = static_cast<char>(rng());
  writeText(dir.file("junk.gridmap.gz"), junk);
  expectNames(loadIniError(dir,
                           "[world]\ntype = gridmap\nfile = "
                           "junk.gridmap.gz\n"),
              ini, "file", "junk.gridmap.gz", "COccupancyGridMap2D");

  // Another serialisable MRPT class is not a grid.
  {
    mrpt::io::CFileGZOutputStream f(dir.file("image.gridmap.gz"));
    mrpt::serialization::archiveFrom(f) << mrpt::img::CImage(4, 4);
  }
  expectNames(loadIniError(dir,
                           "[world]\ntype = gridmap\nfile = "
                           "image.gridmap.gz\n"),
              ini, "file", "image.gridmap.gz", "holds a mrpt::img::CImage");
}

TEST(WorldErrors, CorruptOptionsVectorLengthIsCaughtBeforeMrptAllocates) {
  TempDir dir;
  COccupancyGridMap2D g(0.0f, 1.0f, 0.0f, 0.5f, 0.1f);
  g.likelihoodOptions.OWA_weights = {0.25f, 0.5f, 0.25f};
  writeGridmap(dir.file("owa.gridmap"), g, false);
  std::string raw = readBytes(dir.file("owa.gridmap"));
  // Where checkGridmapHeader expects the vector's uint32 count: header, 10 x
  // 5 cells of one byte, 78 bytes of fixed-size options.
  const std::size_t name_len = static_cast<unsigned char>(raw[0]) & 0x7F;
  const std::size_t at = 1 + name_len + 1 + 1 + 8 + 20 + 10 * 5 + 78;
  ASSERT_LT(at + 4, raw.size());
  std::uint32_t n = 0;
  std::memcpy(&n, &raw[at], 4);
  ASSERT_EQ(n, 3u) << "the options layout changed";
  writeText(dir.file("world.ini"),
            "[world]\ntype = gridmap\nfile = owa.gridmap\n");
  EXPECT_NO_THROW(OccupancyWorld::load(dir.file("world.ini")));
  n = 0xFFFFFFF0u;  // 16 GiB of floats
  std::memcpy(&raw[at], &n, 4);
  writeText(dir.file("owa.gridmap"), raw);
  expectNames(
      inputErrorOf([&] { OccupancyWorld::load(dir.file("world.ini")); }),
      dir.file("world.ini"), "file", "owa.gridmap", "corrupt grid header");
}

TEST(WorldErrors, MutatedFilesLoadOrThrowInputErrorNeverCrash) {
  // Random byte changes, truncations and insertions in a .gridmap, its .gz,
  // a PNG and a ROS yaml: each load either succeeds or throws InputError.
  TempDir dir;
  COccupancyGridMap2D g(-1.0f, 1.0f, -0.5f, 0.5f, 0.1f);
  g.setPos(0.05f, 0.05f, 0.0f);
  g.likelihoodOptions.OWA_weights = {0.5f, 0.5f};
  writeGridmap(dir.file("base.gridmap"), g, false);
  writeGridmap(dir.file("base.gridmap.gz"), g, true);
  writePgm(dir.file("m.pgm"), {{0, 254, 205}, {254, 254, 254}});
  struct Case {
    std::string file, world, base;
  };
  const std::vector<Case> cases{
      {"m.gridmap", "type = gridmap", readBytes(dir.file("base.gridmap"))},
      {"m.gridmap.gz", "type = gridmap",
       readBytes(dir.file("base.gridmap.gz"))},
      {"m.png", "type = image", readBytes(kWorlds + "corridor.png")},
      {"m.yaml", "type = ros_yaml",
       "image: m.pgm\nresolution: 0.1\norigin: [-0.5, -0.1, 0.0]\n"
       "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"}};
  std::mt19937 rng(20240611);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    int loaded = 0, rejected = 0;
    for (int k = 0; k < 150; ++k) {
      std::string m = c.base;
      const auto pick = [&](std::size_t n) {
        return static_cast<std::size_t>(rng() % std::max<std::size_t>(n, 1));
      };
      switch (k % 3) {
        case 0:  // overwrite 1-4 bytes
          for (int t = 0, n = 1 + static_cast<int>(rng() % 4); t < n; ++t)
            m[pick(m.size())] = static_cast<char>(rng());
          break;
        case 1:  // truncate
          m.resize(pick(m.size()));
          break;
        default:  // insert or delete a few bytes
          if (rng() % 2)
            m.insert(pick(m.size()),
                     std::string(1 + rng() % 8, static_cast<char>(rng())));
          else
            m.erase(pick(m.size()), 1 + rng() % 8);
      }
      writeText(dir.file(c.file), m);
      writeText(dir.file("world.ini"),
                "[world]\n" + c.world + "\nfile = " + c.file + "\n" +
                    (c.world == "type = image" ? "resolution_m = 0.05\n" : ""));
      try {
        OccupancyWorld::load(dir.file("world.ini"));
        ++loaded;
      } catch (const InputError& e) {
        ++rejected;
        EXPECT_EQ(e.key(), "file") << e.what();
      }
    }
    EXPECT_GT(rejected, 20);
    EXPECT_GT(loaded + rejected, 149);
  }
}

TEST(WorldErrors, BrokenRosYaml) {
  TempDir dir;
  const std::string ini = dir.file("world.ini");
  writePgm(dir.file("m.pgm"), {{0, 254}, {254, 254}});
  const std::string good =
      "image: m.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
      "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  const std::string world = "[world]\ntype = ros_yaml\nfile = m.yaml\n";
  writeText(dir.file("m.yaml"), good);
  EXPECT_EQ(loadIni(dir, world).occupiedCellCount(), 1u);

  auto without = [&](const std::string& field) {
    std::string y;
    std::istringstream is(good);
    for (std::string line; std::getline(is, line);)
      if (line.rfind(field + ":", 0) != 0) y += line + "\n";
    return y;
  };
  for (const char* field : {"resolution", "image", "origin", "negate",
                            "occupied_thresh", "free_thresh"}) {
    SCOPED_TRACE(field);
    writeText(dir.file("m.yaml"), without(field));
    expectNames(loadIniError(dir, world), ini, "file", "m.yaml",
                std::string("'") + field + "'");
  }
  const std::vector<std::pair<std::string, std::string>> bad{
      {"resolution: -0.1\n",
       "resolution: '-0.1'; expected a number in [0.001, 10]"},
      {"resolution: 0\n", "resolution"},
      {"resolution: fast\n", "resolution"},
      {"origin: 3\n", "origin"},
      {"origin: [0.0, 0.0, 0.5]\n", "yaw"},
      {"origin: [0.03, 0.0, 0.0]\n", "multiple"},
      {"negate: maybe\n", "negate"},
      {"mode: raw\n", "mode"},
      {"image: nothere.pgm\n", "does not exist"},
  };
  for (const auto& [line, needle] : bad) {
    SCOPED_TRACE(line);
    const std::string field = line.substr(0, line.find(':'));
    writeText(dir.file("m.yaml"), without(field) + line);
    expectNames(loadIniError(dir, world), ini, "file", "m.yaml", needle);
  }
  // (libfyaml reports its syntax error on stderr; MRPT may or may not throw.)
  writeText(dir.file("m.yaml"), "{{{ ]]] : : -\n\t\x01\xff");
  expectNames(loadIniError(dir, world), ini, "file", "m.yaml",
              "a ROS map_server .yaml");
  writeText(dir.file("m.yaml"), "- just\n- a list\n");
  expectNames(loadIniError(dir, world), ini, "file", "m.yaml", "mapping");
  // A key twice: MRPT would keep the last one without a word.
  writeText(dir.file("m.yaml"), good + "resolution: 0.2\n");
  expectNames(loadIniError(dir, world), ini, "file", "m.yaml",
              "sets 'resolution' at line 2 and again at line 7");
  // The image a FIFO or a directory: named as what it is, never opened.
  ASSERT_EQ(::mkfifo(dir.file("fifo.pgm").c_str(), 0600), 0);
  std::filesystem::create_directory(dir.file("dir.pgm"));
  for (const char* image : {"fifo.pgm", "dir.pgm"}) {
    SCOPED_TRACE(image);
    writeText(dir.file("m.yaml"),
              without("image") + "image: " + std::string(image) + "\n");
    expectNames(loadIniError(dir, world), ini, "file", "m.yaml",
                "is not a regular file");
  }
}

TEST(WorldErrors, BadKeysAndValues) {
  TempDir dir;
  const std::string ini = dir.file("world.ini");
  writePgm(dir.file("m.pgm"), {{0, 254}, {254, 254}});
  const std::string img = "[world]\ntype = image\nfile = m.pgm\n";
  expectNames(loadIniError(dir, img + "resolution_m = 0\n"), ini,
              "resolution_m", "0", "[0.001, 10]");
  expectNames(loadIniError(dir, img + "resolution_m = -0.05\n"), ini,
              "resolution_m", "-0.05", "[0.001, 10]");
  expectNames(loadIniError(dir, "[world]\ntype = bogus\n"), ini, "type",
              "bogus", "one of");
  expectNames(loadIniError(dir, img + "colour = red\n"), ini, "colour", "red",
              "unknown key");
  expectNames(loadIniError(dir, img + "width_m = 3\n"), ini, "width_m", "3",
              "type = image");
  expectNames(loadIniError(dir,
                           "[world]\ntype = gridmap\nfile = x\n"
                           "resolution_m = 0.1\n"),
              ini, "resolution_m", "0.1", "type = gridmap");
  expectNames(loadIniError(dir, img + "origin_x_m = 0.01\n"), ini, "origin_x_m",
              "0.01", "multiple");
  expectNames(loadIniError(dir, img + "occupied_threshold = 1\n"), ini,
              "occupied_threshold", "1", "(0, 1)");
  expectNames(loadIniError(dir, img + "wall_height_m = 0\n"), ini,
              "wall_height_m", "0", "> 0");
  expectNames(loadIniError(dir, img + "border_walls = sometimes\n"), ini,
              "border_walls", "sometimes", "boolean");
  expectNames(loadIniError(dir, "[world]\nfile = m.pgm\n"), ini, "type", "",
              "'type'");
  expectNames(loadIniError(dir,
                           "[world]\ntype = empty\nwidth_m = 3.33\n"
                           "resolution_m = 0.1\n"),
              ini, "width_m", "3.33", "multiple");
  expectNames(loadIniError(dir,
                           "[world]\ntype = empty\nwidth_m = 1e9\n"
                           "height_m = 1e9\n"),
              ini, "resolution_m", "0.05", "max_cells = 25000000 cells");

  const auto no_section = loadIniError(dir, "[scenario]\nname = x\n");
  EXPECT_EQ(no_section.where(), ini);
  EXPECT_EQ(no_section.section(), "world");
  const auto extra = loadIniError(dir, img + "[leader]\nx_m = 1\n");
  EXPECT_EQ(extra.section(), "leader");
  EXPECT_NE(std::string(extra.what()).find("unknown section"),
            std::string::npos);
}

TEST(WorldErrors, FromParamsAndFromGridValidateToo) {
  WorldParams p;
  p.type = "image";
  p.file = "m.pgm";
  p.resolution_m = -1;
  const auto e = inputErrorOf(
      [&] { OccupancyWorld::fromParams(p, "/nowhere", "my-source"); });
  EXPECT_EQ(e.where(), "my-source");
  EXPECT_EQ(e.key(), "resolution_m");
  p.resolution_m = 0.05;
  const auto f = inputErrorOf(
      [&] { OccupancyWorld::fromParams(p, "/nowhere", "my-source"); });
  EXPECT_EQ(f.key(), "file");
  EXPECT_NE(std::string(f.what()).find("/nowhere/m.pgm"), std::string::npos);
  const COccupancyGridMap2D g(0.0f, 1.0f, 0.0f, 1.0f, 0.1f);
  EXPECT_EQ(inputErrorOf([&] { OccupancyWorld::fromGrid(g, 0.0); }).key(),
            "occupied_threshold");
  EXPECT_EQ(
      inputErrorOf([&] { OccupancyWorld::fromGrid(g, 0.5, true, -1); }).key(),
      "wall_height_m");
}

TEST(WorldParamsDoc, EveryKeyIsDocumentedAndTyped) {
  // Each key of the [world] section has a unit/doc, and keyAppliesTo covers
  // what the README says.
  EXPECT_TRUE(WorldParams::keyAppliesTo("file", "image"));
  EXPECT_FALSE(WorldParams::keyAppliesTo("file", "empty"));
  EXPECT_TRUE(WorldParams::keyAppliesTo("resolution_m", "empty"));
  EXPECT_FALSE(WorldParams::keyAppliesTo("resolution_m", "ros_yaml"));
  EXPECT_TRUE(WorldParams::keyAppliesTo("border_walls", "gridmap"));
  EXPECT_TRUE(WorldParams::keyAppliesTo("wall_height_m", "empty"));
  EXPECT_FALSE(WorldParams::keyAppliesTo("occupied_threshold", "empty"));
  EXPECT_EQ(WorldParams::types().size(), 4u);
}

// ---------------------------------------------------------------- budgets --

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
      .count();
}

/// A PNG whose header claims w x h (the rest is not a valid image).
void writePngHeader(const std::string& path, std::uint32_t w, std::uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (std::uint32_t v : {w, h})
    for (int k = 3; k >= 0; --k) s += static_cast<char>((v >> (8 * k)) & 0xFF);
  s += std::string("\x08\x00\x00\x00\x00", 5) + std::string(100, '\0');
  writeText(path, s);
}

TEST(WorldBudget, ImageDimensionsAreCheckedFromTheHeaderFirst) {
  TempDir dir;
  const std::string ini = dir.file("world.ini");
  // 100 000 x 100 000 pixels would be 10 GB decoded.
  writePngHeader(dir.file("huge.png"), 100000, 100000);
  auto t0 = std::chrono::steady_clock::now();
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = huge.png\n"),
              ini, "file", "huge.png", "100000 x 100000");
  EXPECT_LT(secondsSince(t0), 1.0);
  // PNM, BMP and JPEG headers too.
  writeText(dir.file("huge.pgm"), "P5\n# a comment\n60000 60000\n255\n");
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = huge.pgm\n"),
              ini, "file", "huge.pgm", "max_cells");
  std::string bmp(54, '\0');
  bmp[0] = 'B';
  bmp[1] = 'M';
  bmp[14] = 40;
  const auto put32 = [&](std::size_t at, std::int32_t v) {
    for (int k = 0; k < 4; ++k)
      bmp[at + static_cast<std::size_t>(k)] =
          static_cast<char>((static_cast<std::uint32_t>(v) >> (8 * k)) & 0xFF);
  };
  put32(18, 30000);
  put32(22, -30000);  // top-down
  writeText(dir.file("huge.bmp"), bmp);
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = huge.bmp\n"),
              ini, "file", "huge.bmp", "30000 x 30000");
  // JPEG: SOI, an APP0 segment, then SOF0 with 40000 x 40000.
  const std::string jpg(
      "\xFF\xD8\xFF\xE0\x00\x04\x00\x00\xFF\xC0\x00\x0B\x08"
      "\x9C\x40\x9C\x40\x01\x01\x11\x00",
      21);
  writeText(dir.file("huge.jpg"), jpg);
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = huge.jpg\n"),
              ini, "file", "huge.jpg", "40000 x 40000");
  // The budget is a key: a small one rejects the shipped-size image.
  mrpt::img::CImage img(100, 50, mrpt::img::CH_GRAY);
  img.filledRectangle(0, 0, 99, 49, mrpt::img::TColor(255, 255, 255));
  ASSERT_TRUE(img.saveToFile(dir.file("small.png")));
  expectNames(loadIniError(dir,
                           "[world]\ntype = image\nfile = small.png\n"
                           "max_cells = 4999\n"),
              ini, "file", "small.png", "max_cells = 4999");
  EXPECT_EQ(loadIni(dir,
                    "[world]\ntype = image\nfile = small.png\n"
                    "max_cells = 5000\n")
                .cellsX(),
            100u);
  // The same header sizes as OpenCV decodes, for real files.
  for (const char* f : {"office.png", "corridor.png", "ros_example.pgm"}) {
    std::uint64_t w = 0, h = 0;
    ASSERT_TRUE(detail::imageHeaderSize(kWorlds + f, w, h)) << f;
    mrpt::img::CImage real;
    ASSERT_TRUE(real.loadFromFile(kWorlds + f, 0));
    EXPECT_EQ(w, real.getWidth()) << f;
    EXPECT_EQ(h, real.getHeight()) << f;
  }
  // An image format formsim does not read is an error naming the file.
  writeText(dir.file("x.tif"), std::string("II*\0", 4) + std::string(100, 0));
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = x.tif\n"), ini,
              "file", "x.tif", "PNG, PNM");
}

TEST(WorldBudget, GzipBombIsRejectedWhileDecompressing) {
  TempDir dir;
  const std::string ini = dir.file("world.ini");
  // A valid small gridmap followed by 200 MB of zeros, gzip-compressed to
  // ~200 kB: rejected when the uncompressed size passes the budget.
  {
    COccupancyGridMap2D g(0.0f, 1.0f, 0.0f, 1.0f, 0.1f);
    mrpt::io::CMemoryStream ms;
    mrpt::serialization::archiveFrom(ms) << g;
    gzFile f = gzopen(dir.file("bomb.gridmap.gz").c_str(), "wb1");
    ASSERT_NE(f, nullptr);
    gzwrite(f, ms.getRawBufferData(),
            static_cast<unsigned>(ms.getTotalBytesCount()));
    const std::vector<char> zeros(1 << 20, 0);
    for (int i = 0; i < 200; ++i)
      ASSERT_EQ(gzwrite(f, zeros.data(), static_cast<unsigned>(zeros.size())),
                static_cast<int>(zeros.size()));
    gzclose(f);
  }
  EXPECT_LT(fs::file_size(dir.file("bomb.gridmap.gz")), 2u << 20);
  const auto t0 = std::chrono::steady_clock::now();
  expectNames(
      loadIniError(dir, "[world]\ntype = gridmap\nfile = bomb.gridmap.gz\n"),
      ini, "file", "bomb.gridmap.gz", "uncompressed");
  EXPECT_LT(secondsSince(t0), 5.0);
  // A grid header larger than the budget.
  COccupancyGridMap2D big(0.0f, 60.0f, 0.0f, 60.0f, 0.05f);  // 1200 x 1200
  writeGridmap(dir.file("big.gridmap.gz"), big, true);
  expectNames(loadIniError(dir,
                           "[world]\ntype = gridmap\nfile = big.gridmap.gz\n"
                           "max_cells = 1000000\n"),
              ini, "file", "big.gridmap.gz", "max_cells = 1000000");
}

TEST(WorldBudget, DeeplyNestedRosYamlIsACleanError) {
  TempDir dir;
  const std::string ini = dir.file("world.ini");
  writePgm(dir.file("m.pgm"), {{0, 254}, {254, 254}});
  const std::string world = "[world]\ntype = ros_yaml\nfile = m.yaml\n";
  for (const std::string& deep :
       {std::string("origin: ") + std::string(100000, '['),
        std::string("origin: ") + std::string(50000, '{'),
        [] {
          std::string y = "image: m.pgm\nx:\n";
          for (int i = 1; i < 60; ++i) y += std::string(i, ' ') + "a:\n";
          return y;
        }(),
        std::string("x:\n") +
            [] {
              std::string y;
              for (int i = 0; i < 100; ++i) y += "- ";
              return y;
            }() +
            "1\n"}) {
    writeText(dir.file("m.yaml"),
              "image: m.pgm\nresolution: 0.1\nnegate: 0\n" + deep + "\n");
    expectNames(loadIniError(dir, world), ini, "file", "m.yaml", "nested");
  }
  // Quoted brackets do not count; a normal map still loads.
  writeText(dir.file("m.yaml"),
            "image: m.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
            "note: \"[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\"\n");
  EXPECT_EQ(loadIni(dir, world).occupiedCellCount(), 1u);
}

TEST(WorldBudget, ResolutionAndCoordinatesWithinSaneRanges) {
  TempDir dir;
  const std::string ini = dir.file("world.ini");
  for (const char* r : {"1e-300", "1e-4", "11", "1e300"}) {
    expectNames(loadIniError(dir, std::string("[world]\ntype = empty\n"
                                              "resolution_m = ") +
                                      r + "\nwidth_m = 1\nheight_m = 1\n"),
                ini, "resolution_m", r, "[0.001, 10]");
  }
  writePgm(dir.file("m.pgm"), {{0, 254}, {254, 254}});
  expectNames(loadIniError(dir,
                           "[world]\ntype = image\nfile = m.pgm\n"
                           "resolution_m = 1e-300\n"),
              ini, "resolution_m", "1e-300", "[0.001, 10]");
  expectNames(loadIniError(dir,
                           "[world]\ntype = image\nfile = m.pgm\n"
                           "origin_x_m = 1e6\n"),
              ini, "origin_x_m", "1e+06", "within 10000 m");
  expectNames(loadIniError(dir, "[world]\ntype = empty\ncenter_y_m = -1e12\n"),
              ini, "center_y_m", "-1e+12", "within 10000 m");
  writeText(dir.file("m.yaml"),
            "image: m.pgm\nresolution: 1e-300\norigin: [0.0, 0.0, 0.0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  expectNames(loadIniError(dir, "[world]\ntype = ros_yaml\nfile = m.yaml\n"),
              ini, "file", "m.yaml", "[0.001, 10]");
  writeText(dir.file("m.yaml"),
            "image: m.pgm\nresolution: 0.1\norigin: [1e9, 0.0, 0.0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  expectNames(loadIniError(dir, "[world]\ntype = ros_yaml\nfile = m.yaml\n"),
              ini, "file", "m.yaml", "within 1e4 m");
  COccupancyGridMap2D fine(0.0f, 0.05f, 0.0f, 0.05f, 0.0005f);
  writeGridmap(dir.file("fine.gridmap"), fine, false);
  expectNames(
      loadIniError(dir, "[world]\ntype = gridmap\nfile = fine.gridmap\n"), ini,
      "file", "fine.gridmap", "[0.001, 10]");
}

TEST(WorldBudget, CheckerboardIsRejectedQuicklyByTheWallBoxBudget) {
  TempDir dir;
  const std::string ini = dir.file("world.ini");
  mrpt::img::CImage img(2000, 2000, mrpt::img::CH_GRAY);
  for (unsigned y = 0; y < 2000; ++y) {
    auto* row = img.ptrLine<std::uint8_t>(y);
    for (unsigned x = 0; x < 2000; ++x) row[x] = ((x + y) % 2) ? 255 : 0;
  }
  ASSERT_TRUE(img.saveToFile(dir.file("checker.png")));
  const auto t0 = std::chrono::steady_clock::now();
  expectNames(loadIniError(dir, "[world]\ntype = image\nfile = checker.png\n"),
              ini, "max_wall_boxes", "100000", "max_wall_boxes = 100000");
  EXPECT_LT(secondsSince(t0), 10.0);
  // The budget is a key; the shipped worlds are far below it.
  expectNames(loadIniError(dir,
                           "[world]\ntype = image\nfile = checker.png\n"
                           "max_wall_boxes = 10\n"),
              ini, "max_wall_boxes", "10", "at most max_wall_boxes = 10");
  for (const char* w : {"office.ini", "corridor.ini", "empty_arena.ini",
                        "ros_example.ini", "ros_example_gridmap.ini"})
    EXPECT_LT(OccupancyWorld::load(kWorlds + w).wallBoxes().size(), 1000u) << w;
}
// The ray-casting grid is written cell by cell; it must hold exactly what
// MRPT's loadFromBitmap() makes of the binary picture (black = wall, white
// = free, one padding frame of wall), which is how it was built before.
TEST(WorldGrid, SameCellsAsMrptBitmapLoader) {
  const int nx = 37, ny = 23;
  const float res = 0.1f, x0 = -1.5f, y0 = 2.0f;
  const auto occ = randomOccupancy(nx, ny, 0.2, 7);
  const auto w = OccupancyWorld::fromGrid(makeGrid(x0, y0, nx, ny, res, occ));
  const auto& g = w.grid();
  const int gw = nx + 2, gh = ny + 2;
  ASSERT_EQ(g.getSizeX(), static_cast<unsigned>(gw));
  ASSERT_EQ(g.getSizeY(), static_cast<unsigned>(gh));
  mrpt::img::CImage img(gw, gh, mrpt::img::CH_GRAY);
  for (int y = 0; y < gh; ++y)
    for (int x = 0; x < gw; ++x) {
      const int i = x - 1, j = y - 1;
      const bool wall = i < 0 || j < 0 || i >= nx || j >= ny || occ[i + j * nx];
      *img(x, gh - 1 - y) = wall ? 0 : 255;
    }
  COccupancyGridMap2D ref;
  const float gx = x0 - res, gy = y0 - res;
  ref.setSize(gx, gx + gw * res, gy, gy + gh * res, res, 0.5f);
  ASSERT_TRUE(ref.loadFromBitmap(
      img, res, mrpt::math::TPoint2D(-double(gx) / res, -double(gy) / res)));
  EXPECT_EQ(g.getXMin(), ref.getXMin());
  EXPECT_EQ(g.getYMin(), ref.getYMin());
  std::size_t differ = 0, walls = 0;
  for (int y = 0; y < gh; ++y)
    for (int x = 0; x < gw; ++x) {
      differ += g.getRow(y)[x] != ref.getRow(y)[x];
      walls += g.getCell(x, y) < 0.5f;
    }
  EXPECT_EQ(differ, 0u);
  EXPECT_EQ(walls, w.occupiedCellCount() + 2 * gw + 2 * ny);
}

}  // namespace
}  // namespace formsim::world
