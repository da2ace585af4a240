#include "formsim/world/world.h"

#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/math/TPoint2D.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "geometry.h"
#include "loaders.h"

namespace formsim::world {

namespace fs = std::filesystem;
using mrpt::maps::COccupancyGridMap2D;

// ------------------------------------------------------------ WorldParams --

void WorldParams::visit(params::Visitor& v) {
  using params::Range;
  v.choice("type", type, types(),
           "occupancy source: empty (walled rectangle), image (PNG/PGM... "
           "dark = wall), gridmap (MRPT .gridmap[.gz]), ros_yaml (ROS "
           "map_server .yaml)");
  v.text("file", file,
         "image, .gridmap[.gz] or ROS .yaml, relative to this .ini's "
         "directory (image, gridmap, ros_yaml)");
  v.real("resolution_m", resolution_m, "m",
         "size of one pixel (image) or grid cell (empty)",
         Range::closed(kMinResolution_m, kMaxResolution_m));
  v.real("origin_x_m", origin_x_m, "m",
         "W x of the image's bottom-left corner, a multiple of resolution_m "
         "(image)");
  v.real("origin_y_m", origin_y_m, "m",
         "W y of the image's bottom-left corner, a multiple of resolution_m "
         "(image)");
  v.real("width_m", width_m, "m",
         "x extent of the free rectangle, a multiple of resolution_m (empty)",
         Range::positive());
  v.real("height_m", height_m, "m",
         "y extent of the free rectangle, a multiple of resolution_m (empty)",
         Range::positive());
  v.real("center_x_m", center_x_m, "m",
         "W x of the rectangle's centre; center_x_m - width_m/2 a multiple "
         "of resolution_m (empty)");
  v.real("center_y_m", center_y_m, "m",
         "W y of the rectangle's centre; center_y_m - height_m/2 a multiple "
         "of resolution_m (empty)");
  v.real("occupied_threshold", occupied_threshold, "-",
         "a known cell is a wall if its occupancy probability exceeds this "
         "(image, gridmap, ros_yaml)",
         Range::open(0.0, 1.0));
  v.choice("unknown", unknown, {"occupied", "free"},
           "unknown cells (ROS trinary grey between the thresholds, a "
           "gridmap's P = 0.5, image grey 127-130) are walls or free space "
           "(image, gridmap, ros_yaml)");
  v.real("wall_height_m", wall_height_m, "m",
         "height of the walls extruded from occupied cells", Range::positive());
  v.flag("border_walls", border_walls,
         "outside the map is a wall (four border boxes; occupied frame in "
         "the ray-casting grid)");
  v.integer("max_cells", max_cells, "cells",
            "budget: the largest map accepted (checked from the image or "
            "grid header before loading; ~10 bytes per cell)",
            Range::closed(1, 1e9));
  v.integer("max_wall_boxes", max_wall_boxes, "boxes",
            "budget: the most wall boxes after merging occupied cells into "
            "rectangles (each is a physics body)",
            Range::closed(0, 1e8));
}

const std::vector<std::string>& WorldParams::types() {
  static const std::vector<std::string> t{"empty", "image", "gridmap",
                                          "ros_yaml"};
  return t;
}

namespace {

// Which types use each key; keys absent here apply to every type.
const std::map<std::string, std::vector<std::string>>& keyTypes() {
  static const std::map<std::string, std::vector<std::string>> m{
      {"file", {"image", "gridmap", "ros_yaml"}},
      {"resolution_m", {"image", "empty"}},
      {"origin_x_m", {"image"}},
      {"origin_y_m", {"image"}},
      {"width_m", {"empty"}},
      {"height_m", {"empty"}},
      {"center_x_m", {"empty"}},
      {"center_y_m", {"empty"}},
      {"occupied_threshold", {"image", "gridmap", "ros_yaml"}},
      {"unknown", {"image", "gridmap", "ros_yaml"}},
  };
  return m;
}

std::string joinTypes(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i)
    s += (i ? (i + 1 == v.size() ? " or " : ", ") : "") + v[i];
  return s;
}

}  // namespace

bool WorldParams::keyAppliesTo(const std::string& key, const std::string& t) {
  const auto it = keyTypes().find(key);
  if (it == keyTypes().end()) return true;
  return std::find(it->second.begin(), it->second.end(), t) != it->second.end();
}

// ------------------------------------------------------------------ Data --

struct OccupancyWorld::Data {
  COccupancyGridMap2D grid;       // binarised, padded by `pad` cells
  double gx0 = 0, gy0 = 0;        // the grid's x_min, y_min as MRPT stores them
  double r = 0;                   // the grid's resolution
  int pad = 0;                    // 1 with border walls
  int nx = 0, ny = 0;             // map cells, without the padding
  std::vector<std::uint8_t> occ;  // nx * ny, row-major, bottom row first
  std::vector<std::int32_t> feature;  // corner lattice; empty: no occupied
  std::vector<Box> boxes;
  std::size_t cell_boxes = 0;
  std::size_t occupied_count = 0;
  std::size_t unknown_count = 0;
  bool unknown_occupied = false;
  bool border = true;
  double wall_height = 0.5;

  double x0() const { return gx0 + pad * r; }
  double y0() const { return gy0 + pad * r; }
};

namespace {

// fromGrid() (tests, tools) has no [world] section: the default budgets.
constexpr double kGridMaxCells = 1e8;

[[noreturn]] void fail(const std::string& where, const std::string& key,
                       const std::string& value, const std::string& expected) {
  throw InputError(where, "world", key, value, expected);
}

std::string num(double v) { return config::formatReal(v); }

// Builds everything a world holds from a binary occupancy bitmap whose
// bottom-left corner is at (x_min, y_min), cell size res (MRPT floats).
/// What a world may cost, and whom an error names.
struct Budget {
  std::string where;
  std::int64_t max_wall_boxes = WorldParams{}.max_wall_boxes;
};

std::shared_ptr<OccupancyWorld::Data> build(std::vector<std::uint8_t> occ,
                                            int nx, int ny, float x_min,
                                            float y_min, float res, bool border,
                                            double wall_height,
                                            const Budget& budget) {
  // The boxes first: cheap, and a map too fragmented for the budget is
  // rejected before the grid and the distance transform are built.
  const auto max_boxes = static_cast<std::size_t>(budget.max_wall_boxes);
  const auto rects = detail::mergeOccupied(occ, nx, ny, max_boxes + 1);
  if (rects.size() > max_boxes)
    fail(budget.where, "max_wall_boxes", std::to_string(budget.max_wall_boxes),
         "a map whose occupied cells merge into at most max_wall_boxes = " +
             std::to_string(budget.max_wall_boxes) +
             " wall boxes (this one has more: a fragmented map, e.g. noise "
             "or a checkerboard; clean it up or raise [world] "
             "max_wall_boxes)");
  auto d = std::make_shared<OccupancyWorld::Data>();
  const int pad = border ? 1 : 0;
  const int gw = nx + 2 * pad, gh = ny + 2 * pad;

  // The ray-casting grid: the cells MRPT's loadFromBitmap() would store for
  // a black (occupied) or white (free) pixel, its P(free) clamped to
  // [0.01, 0.99], written row by row (going through an image cost ~0.1 s
  // for the 200 m arena's 4 million cells).
  const float gx_min = x_min - pad * res, gy_min = y_min - pad * res;
  d->grid.setSize(gx_min, gx_min + gw * res, gy_min, gy_min + gh * res, res,
                  0.5f);
  FORMSIM_CHECK(d->grid.getSizeX() == static_cast<unsigned>(gw) &&
                    d->grid.getSizeY() == static_cast<unsigned>(gh),
                "grid size after setSize");
  const auto wall_cell = COccupancyGridMap2D::p2l(0.01f);
  const auto free_cell = COccupancyGridMap2D::p2l(0.99f);
  for (int y = 0; y < gh; ++y) {
    auto* row = d->grid.getRow(y);
    const int j = y - pad;
    if (j < 0 || j >= ny) {
      std::fill(row, row + gw, wall_cell);
      continue;
    }
    const std::uint8_t* occ_row = occ.data() + static_cast<std::size_t>(j) * nx;
    // (An OR over the row, which vectorises, unlike an early-exit search.)
    std::uint8_t any = 0;
    for (int i = 0; i < nx; ++i) any |= occ_row[i];
    if (any == 0) {
      std::fill(row, row + gw, free_cell);
      std::fill(row, row + pad, wall_cell);
      std::fill(row + gw - pad, row + gw, wall_cell);
      continue;
    }
    for (int x = 0; x < gw; ++x) {
      const int i = x - pad;
      row[x] = i < 0 || i >= nx || occ_row[i] != 0 ? wall_cell : free_cell;
    }
  }

  d->gx0 = d->grid.getXMin();
  d->gy0 = d->grid.getYMin();
  d->r = d->grid.getResolution();
  d->pad = pad;
  d->nx = nx;
  d->ny = ny;
  d->border = border;
  d->wall_height = wall_height;
  d->occupied_count = occ.size() - static_cast<std::size_t>(
                                       std::count(occ.begin(), occ.end(), 0));

  // Boxes: cell rectangles, then the border. Edges come from one formula per
  // lattice index, so neighbouring boxes share edges exactly.
  auto ex = [&](int i) { return d->gx0 + (i + pad) * d->r; };
  auto ey = [&](int j) { return d->gy0 + (j + pad) * d->r; };
  d->boxes.reserve(rects.size() + 4);
  for (const auto& c : rects)
    d->boxes.push_back({ex(c.i0), ey(c.j0), ex(c.i0 + c.w), ey(c.j0 + c.h)});
  d->cell_boxes = d->boxes.size();
  if (border) {
    const double t = OccupancyWorld::kBorderThickness_m;
    const double x0 = ex(0), x1 = ex(nx), y0 = ey(0), y1 = ey(ny);
    d->boxes.push_back({x0 - t, y0 - t, x1 + t, y0});  // bottom
    d->boxes.push_back({x0 - t, y1, x1 + t, y1 + t});  // top
    d->boxes.push_back({x0 - t, y0, x0, y1});          // left
    d->boxes.push_back({x1, y0, x1 + t, y1});          // right
  }

  if (d->occupied_count > 0)
    d->feature = detail::cornerFeatureTransform(occ, nx, ny);
  d->occ = std::move(occ);
  return d;
}

/// Unknown cells of an MRPT grid: P(free) exactly 0.5 (log-odds 0).
std::vector<std::uint8_t> unknownCells(const COccupancyGridMap2D& g) {
  const unsigned w = g.getSizeX(), h = g.getSizeY();
  std::vector<std::uint8_t> u(static_cast<std::size_t>(w) * h);
  for (unsigned j = 0; j < h; ++j) {
    const auto* row = g.getRow(static_cast<int>(j));
    for (unsigned i = 0; i < w; ++i)
      u[i + static_cast<std::size_t>(j) * w] = row[i] == 0;
  }
  return u;
}

/// Known cells: P(occupied) > occupied_threshold; unknown ones (`unknown`,
/// one byte per cell): unknown_occupied.
std::vector<std::uint8_t> threshold(const COccupancyGridMap2D& g,
                                    double occupied_threshold,
                                    const std::vector<std::uint8_t>& unknown,
                                    bool unknown_occupied) {
  const unsigned w = g.getSizeX(), h = g.getSizeY();
  std::vector<std::uint8_t> occ(static_cast<std::size_t>(w) * h);
  for (unsigned j = 0; j < h; ++j)
    for (unsigned i = 0; i < w; ++i) {
      const std::size_t k = i + static_cast<std::size_t>(j) * w;
      // getCell() is P(free).
      occ[k] =
          unknown[k]
              ? unknown_occupied
              : (1.0 - g.getCell(static_cast<int>(i), static_cast<int>(j))) >
                    occupied_threshold;
    }
  return occ;
}

std::shared_ptr<const OccupancyWorld::Data> fromMrptGrid(
    const COccupancyGridMap2D& g, double occupied_threshold,
    const std::vector<std::uint8_t>& unknown, bool unknown_occupied,
    bool border, double wall_height, const Budget& budget) {
  auto d = build(threshold(g, occupied_threshold, unknown, unknown_occupied),
                 static_cast<int>(g.getSizeX()), static_cast<int>(g.getSizeY()),
                 g.getXMin(), g.getYMin(), g.getResolution(), border,
                 wall_height, budget);
  d->unknown_count = static_cast<std::size_t>(
      std::count(unknown.begin(), unknown.end(), std::uint8_t{1}));
  d->unknown_occupied = unknown_occupied;
  return d;
}

/// Throws unless the map edge `edge_m` (named by `key`) is within the
/// coordinates MRPT's float grid limits represent well.
void checkCoordinate(const std::string& where, const char* key, double value,
                     double edge_m, double res_m) {
  if (std::fabs(edge_m) <= WorldParams::kMaxCoordinate_m &&
      std::fabs(edge_m) / res_m <= WorldParams::kMaxCoordinateCells)
    return;
  fail(where, key, num(value),
       "a map whose edges lie within " + num(WorldParams::kMaxCoordinate_m) +
           " m and 1e6 cells of W's origin (MRPT keeps grid limits as float; "
           "an edge is at " +
           num(edge_m) + " m)");
}

// An existing regular file that we can open, resolved against base_dir.
std::string resolveDataFile(const WorldParams& p, const std::string& base_dir,
                            const std::string& where) {
  if (p.file.empty())
    fail(where, "file", "",
         "a data file for type = " + p.type + " (relative to " +
             (base_dir.empty() ? std::string(".") : base_dir) + ")");
  fs::path f(p.file);
  if (f.is_relative()) f = fs::path(base_dir.empty() ? "." : base_dir) / f;
  const std::string path = f.lexically_normal().string();
  std::error_code ec;
  if (!fs::exists(f, ec))
    fail(where, "file", p.file,
         "an existing file (looked for '" + path + "': not found)");
  if (!fs::is_regular_file(f, ec))
    fail(where, "file", p.file, "a regular file ('" + path + "' is not one)");
  std::ifstream probe(path, std::ios::binary);
  if (!probe)
    fail(where, "file", p.file,
         "a readable file ('" + path + "': cannot open)");
  return path;
}

void checkRange(const std::string& where, const char* key, double v, bool ok,
                const std::string& expected) {
  if (!ok || !std::isfinite(v)) fail(where, key, num(v), expected);
}

void checkResolution(const std::string& where, double r) {
  checkRange(
      where, "resolution_m", r,
      r >= WorldParams::kMinResolution_m && r <= WorldParams::kMaxResolution_m,
      "a number in [0.001, 10] [m]");
}

}  // namespace

// -------------------------------------------------------------- loading --

OccupancyWorld::OccupancyWorld(std::shared_ptr<const Data> d)
    : d_(std::move(d)) {}

OccupancyWorld OccupancyWorld::load(const std::string& world_ini_path) {
  config::IniDocument doc = config::IniDocument::fromFile(world_ini_path);
  if (!doc.hasSection("world"))
    throw InputError(world_ini_path, "world", "", "",
                     "a [world] section (a world file has exactly one)");

  // Which keys the file sets (take() only marks them consumed, which the
  // loader below does anyway), to reject keys the chosen type ignores.
  struct Presence final : params::Visitor {
    config::IniDocument& doc;
    std::map<std::string, std::string> seen;
    explicit Presence(config::IniDocument& d) : doc(d) {}
    void note(const char* key) {
      if (auto s = doc.take("world", key)) seen[key] = *s;
    }
    void real(const char* k, double&, const char*, const char*,
              params::Range) override {
      note(k);
    }
    void integer(const char* k, std::int64_t&, const char*, const char*,
                 params::Range) override {
      note(k);
    }
    void flag(const char* k, bool&, const char*) override { note(k); }
    void text(const char* k, std::string&, const char*) override { note(k); }
    void choice(const char* k, std::string&, const std::vector<std::string>&,
                const char*) override {
      note(k);
    }
    void realList(const char* k, std::vector<double>&, const char*,
                  const char*) override {
      note(k);
    }
    void textList(const char* k, std::vector<std::string>&,
                  const char*) override {
      note(k);
    }
  };

  WorldParams p;
  Presence presence(doc);
  p.visit(presence);
  config::load(doc, "world", p);
  doc.checkAllConsumed({"world"});

  if (!presence.seen.count("type"))
    throw InputError(world_ini_path, "world", "type", "",
                     "a 'type' key: one of " + joinTypes(WorldParams::types()));
  for (const auto& [key, value] : presence.seen) {
    if (WorldParams::keyAppliesTo(key, p.type)) continue;
    throw InputError(doc.originOf("world", key), "world", key, value,
                     "no '" + key + "' with type = " + p.type +
                         " (it is used only with type = " +
                         joinTypes(keyTypes().at(key)) + ")");
  }
  const std::string base = fs::path(world_ini_path).parent_path().string();
  return fromParams(p, base, world_ini_path);
}

OccupancyWorld OccupancyWorld::fromParams(const WorldParams& p,
                                          const std::string& base_dir,
                                          const std::string& where) {
  const auto& types = WorldParams::types();
  if (std::find(types.begin(), types.end(), p.type) == types.end())
    fail(where, "type", p.type, "one of " + joinTypes(types));
  checkRange(where, "occupied_threshold", p.occupied_threshold,
             p.occupied_threshold > 0 && p.occupied_threshold < 1,
             "a number in (0, 1) [-]");
  checkRange(where, "wall_height_m", p.wall_height_m, p.wall_height_m > 0,
             "a number > 0 [m]");
  if (!(p.max_cells >= 1 && p.max_cells <= 1000000000))
    fail(where, "max_cells", std::to_string(p.max_cells),
         "an integer in [1, 1e9] [cells]");
  if (!(p.max_wall_boxes >= 0 && p.max_wall_boxes <= 100000000))
    fail(where, "max_wall_boxes", std::to_string(p.max_wall_boxes),
         "an integer in [0, 1e8] [boxes]");
  const detail::ErrorContext ctx{where, p.file, p.max_cells};
  const Budget budget{where, p.max_wall_boxes};

  if (p.type == "empty") {
    checkResolution(where, p.resolution_m);
    checkRange(where, "width_m", p.width_m, p.width_m > 0, "a number > 0 [m]");
    checkRange(where, "height_m", p.height_m, p.height_m > 0,
               "a number > 0 [m]");
    const double r = p.resolution_m;
    detail::checkOnLattice(p.width_m, r, where, "width_m", "width_m to be");
    detail::checkOnLattice(p.height_m, r, where, "height_m", "height_m to be");
    const double x0 = p.center_x_m - p.width_m / 2;
    const double y0 = p.center_y_m - p.height_m / 2;
    detail::checkOnLattice(x0, r, where, "center_x_m",
                           "center_x_m - width_m / 2 (" + num(x0) + ") to be");
    detail::checkOnLattice(y0, r, where, "center_y_m",
                           "center_y_m - height_m / 2 (" + num(y0) + ") to be");
    const double nx = std::round(p.width_m / r),
                 ny = std::round(p.height_m / r);
    if (nx * ny > static_cast<double>(p.max_cells))
      fail(where, "resolution_m", num(r),
           "a resolution giving at most max_cells = " +
               std::to_string(p.max_cells) +
               " cells (width_m x height_m = " + num(nx) + " x " + num(ny) +
               " cells; [world] max_cells sets the budget)");
    // The centre if it is itself out of range, else the extent.
    const auto centreOrExtent = [&](const char* centre_key, double centre,
                                    const char* extent_key, double extent) {
      const bool centre_bad =
          std::fabs(centre) / r > WorldParams::kMaxCoordinateCells ||
          std::fabs(centre) > WorldParams::kMaxCoordinate_m;
      for (double edge : {centre - extent / 2, centre + extent / 2})
        checkCoordinate(where, centre_bad ? centre_key : extent_key,
                        centre_bad ? centre : extent, edge, r);
    };
    centreOrExtent("center_x_m", p.center_x_m, "width_m", p.width_m);
    centreOrExtent("center_y_m", p.center_y_m, "height_m", p.height_m);
    return OccupancyWorld(
        build(std::vector<std::uint8_t>(static_cast<std::size_t>(nx * ny), 0),
              static_cast<int>(nx), static_cast<int>(ny),
              static_cast<float>(x0), static_cast<float>(y0),
              static_cast<float>(r), p.border_walls, p.wall_height_m, budget));
  }

  if (p.unknown != "occupied" && p.unknown != "free")
    fail(where, "unknown", p.unknown, "occupied or free");
  COccupancyGridMap2D grid;
  std::vector<std::uint8_t> unknown;
  if (p.type == "image") {
    checkResolution(where, p.resolution_m);
    checkCoordinate(where, "origin_x_m", p.origin_x_m, p.origin_x_m,
                    p.resolution_m);
    checkCoordinate(where, "origin_y_m", p.origin_y_m, p.origin_y_m,
                    p.resolution_m);
    detail::checkOnLattice(p.origin_x_m, p.resolution_m, where, "origin_x_m",
                           "origin_x_m to be");
    detail::checkOnLattice(p.origin_y_m, p.resolution_m, where, "origin_y_m",
                           "origin_y_m to be");
    const std::string path = resolveDataFile(p, base_dir, where);
    grid = detail::loadImage(path, p.resolution_m, p.origin_x_m, p.origin_y_m,
                             ctx);
    unknown = unknownCells(grid);
  } else if (p.type == "gridmap") {
    grid = detail::loadGridmap(resolveDataFile(p, base_dir, where), ctx);
    unknown = unknownCells(grid);
  } else {
    grid =
        detail::loadRosYaml(resolveDataFile(p, base_dir, where), ctx, unknown);
  }
  return OccupancyWorld(fromMrptGrid(grid, p.occupied_threshold, unknown,
                                     p.unknown == "occupied", p.border_walls,
                                     p.wall_height_m, budget));
}

OccupancyWorld OccupancyWorld::fromGrid(const COccupancyGridMap2D& grid,
                                        double occupied_threshold,
                                        bool border_walls, double wall_height_m,
                                        bool unknown_occupied) {
  checkRange("grid", "occupied_threshold", occupied_threshold,
             occupied_threshold > 0 && occupied_threshold < 1,
             "a number in (0, 1) [-]");
  checkRange("grid", "wall_height_m", wall_height_m, wall_height_m > 0,
             "a number > 0 [m]");
  if (grid.getSizeX() == 0 || grid.getSizeY() == 0 ||
      !(grid.getResolution() > 0))
    throw InputError("grid", "", "", "", "a non-empty grid");
  if (static_cast<double>(grid.getSizeX()) * grid.getSizeY() > kGridMaxCells)
    throw InputError("grid", "", "", "", "a grid of at most 1e8 cells");
  return OccupancyWorld(fromMrptGrid(
      grid, occupied_threshold, unknownCells(grid), unknown_occupied,
      border_walls, wall_height_m, Budget{"grid"}));
}

// -------------------------------------------------------------- queries --

const COccupancyGridMap2D& OccupancyWorld::grid() const { return d_->grid; }

bool OccupancyWorld::occupiedCell(long i, long j) const {
  if (i < 0 || j < 0 || i >= d_->nx || j >= d_->ny) return d_->border;
  return d_->occ[static_cast<std::size_t>(i) +
                 static_cast<std::size_t>(j) * d_->nx] != 0;
}

bool OccupancyWorld::occupied(double x_m, double y_m) const {
  // Same arithmetic as MRPT's x2idx(double), but floor() instead of a
  // truncating cast (which maps (-1, 0) to cell 0).
  const double u = (x_m - d_->gx0) / d_->r - d_->pad;
  const double v = (y_m - d_->gy0) / d_->r - d_->pad;
  if (!(u >= 0 && v >= 0 && u < d_->nx && v < d_->ny)) return d_->border;
  return occupiedCell(static_cast<long>(u), static_cast<long>(v));
}

double OccupancyWorld::clearance(double x_m, double y_m) const {
  const Data& d = *d_;
  double u = (x_m - d.gx0) / d.r - d.pad;
  double v = (y_m - d.gy0) / d.r - d.pad;
  const bool inside = u >= 0 && v >= 0 && u < d.nx && v < d.ny;
  if (!inside && d.border) return 0.0;
  double outside_m = 0.0;
  if (!inside) {
    if (std::isnan(u) || std::isnan(v)) return 0.0;
    const double cu = std::clamp(u, 0.0, double(d.nx)),
                 cv = std::clamp(v, 0.0, double(d.ny));
    outside_m = std::hypot(u - cu, v - cv) * d.r;
    u = std::min(cu, std::nextafter(double(d.nx), 0.0));
    v = std::min(cv, std::nextafter(double(d.ny), 0.0));
  }
  double c = detail::clearanceCells(d.occ, d.feature, d.nx, d.ny, u, v) * d.r;
  if (d.border)
    c = std::min({c, u * d.r, (d.nx - u) * d.r, v * d.r, (d.ny - v) * d.r});
  return c + outside_m;
}

const std::vector<Box>& OccupancyWorld::wallBoxes() const { return d_->boxes; }
std::size_t OccupancyWorld::cellBoxCount() const { return d_->cell_boxes; }

Box OccupancyWorld::bounds() const {
  return {d_->x0(), d_->y0(), d_->x0() + d_->nx * d_->r,
          d_->y0() + d_->ny * d_->r};
}
double OccupancyWorld::resolution() const { return d_->r; }
std::size_t OccupancyWorld::cellsX() const {
  return static_cast<std::size_t>(d_->nx);
}
std::size_t OccupancyWorld::cellsY() const {
  return static_cast<std::size_t>(d_->ny);
}
std::size_t OccupancyWorld::occupiedCellCount() const {
  return d_->occupied_count;
}
std::size_t OccupancyWorld::unknownCellCount() const {
  return d_->unknown_count;
}
bool OccupancyWorld::unknownOccupied() const { return d_->unknown_occupied; }
bool OccupancyWorld::borderWalls() const { return d_->border; }
double OccupancyWorld::wallHeight() const { return d_->wall_height; }

}  // namespace formsim::world
