#include "loaders.h"

#include <mrpt/containers/yaml.h>
#include <mrpt/img/CImage.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/math/TPoint2D.h>
#include <mrpt/serialization/CArchive.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>
#include <vector>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/world/world.h"

namespace formsim::world::detail {

namespace fs = std::filesystem;

namespace {

// A .gridmap holds a few hundred bytes of header and options around at
// most 2 bytes per cell.
constexpr std::size_t kGridmapOverheadBytes = std::size_t{1} << 20;
// A ROS map_server yaml is a handful of lines.
constexpr std::size_t kMaxYamlBytes = std::size_t{1} << 20;
constexpr int kMaxYamlNesting = 32;

[[noreturn]] void failFile(const ErrorContext& ctx,
                           const std::string& expected) {
  throw InputError(ctx.where, "world", "file", ctx.file_value, expected);
}

using config::parseReal;
using config::trim;

// A suggestion for the user: 10 significant digits hide the binary noise
// of floor(k) * res (3.3 rather than 3.3000000000000003).
std::string shortReal(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

std::string budgetText(const ErrorContext& ctx) {
  return "at most max_cells = " + std::to_string(ctx.max_cells) +
         " cells ([world] max_cells sets the budget)";
}

mrpt::img::CImage decodeImage(const std::string& path, const ErrorContext& ctx,
                              const std::string& what) {
  // The size from the header first: decoding allocates width x height.
  std::uint64_t hw = 0, hh = 0;
  if (!imageHeaderSize(path, hw, hh))
    failFile(ctx, what + " in PNG, PNM (PGM/PPM/PBM), BMP or JPEG format: '" +
                      path + "' is none of these (or its header is corrupt)");
  if (hw == 0 || hh == 0 ||
      static_cast<double>(hw) * static_cast<double>(hh) >
          static_cast<double>(ctx.max_cells))
    failFile(ctx, what + " of " + budgetText(ctx) + ": '" + path + "' is " +
                      std::to_string(hw) + " x " + std::to_string(hh) +
                      " pixels");
  mrpt::img::CImage img;
  bool ok = false;
  std::string why;
  try {
    // isColor = 0: OpenCV IMREAD_GRAYSCALE, 8 bits whatever the file has.
    ok = img.loadFromFile(path, 0);
  } catch (const std::exception& e) {
    why = " (" + briefWhat(e) + ")";
  }
  if (!ok || img.getWidth() == 0 || img.getHeight() == 0)
    failFile(ctx, what + " MRPT/OpenCV can decode (PNG, PGM, BMP, JPEG...): '" +
                      path + "' is not one" + why);
  if (img.getWidth() != hw || img.getHeight() != hh)
    failFile(ctx, what + " whose header matches its data: '" + path +
                      "' says " + std::to_string(hw) + " x " +
                      std::to_string(hh) + ", decodes to " +
                      std::to_string(img.getWidth()) + " x " +
                      std::to_string(img.getHeight()));
  return img;
}

/// Up to `n` bytes of `f` from `offset` (fewer at the end of the file).
std::string readAt(std::FILE* f, long offset, std::size_t n) {
  std::string out(n, '\0');
  if (std::fseek(f, offset, SEEK_SET) != 0) return {};
  out.resize(std::fread(out.data(), 1, n, f));
  return out;
}

std::uint32_t be(const std::string& b, std::size_t at, int bytes) {
  std::uint32_t v = 0;
  for (int k = 0; k < bytes; ++k)
    v = (v << 8) |
        static_cast<unsigned char>(b[at + static_cast<std::size_t>(k)]);
  return v;
}
std::uint32_t le(const std::string& b, std::size_t at, int bytes) {
  std::uint32_t v = 0;
  for (int k = bytes - 1; k >= 0; --k)
    v = (v << 8) |
        static_cast<unsigned char>(b[at + static_cast<std::size_t>(k)]);
  return v;
}

// --------------------------------------------------------------- gridmap --

std::vector<std::uint8_t> readMaybeGzipped(const std::string& path,
                                           const ErrorContext& ctx) {
  // zlib directly: MRPT's CFileGZInputStream::Read() returns gzread()'s -1
  // error as a huge size_t, so a corrupt file would not be detected there.
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f)
    failFile(ctx, "a readable .gridmap(.gz) file: cannot open '" + path +
                      "' (" + std::strerror(errno) + ")");
  // Bounded while decompressing: a gzip bomb stops at the budget (2 bytes
  // per cell of max_cells, plus the header), never allocating more.
  const std::size_t max_bytes =
      static_cast<std::size_t>(ctx.max_cells) * 2 + kGridmapOverheadBytes;
  std::vector<std::uint8_t> buf;
  constexpr unsigned kChunk = 1u << 20;
  for (;;) {
    if (buf.size() > max_bytes) {
      gzclose(f);
      failFile(ctx, "a .gridmap of " + budgetText(ctx) + ", i.e. at most " +
                        std::to_string(max_bytes) + " bytes uncompressed: '" +
                        path + "' is larger");
    }
    const std::size_t old = buf.size();
    buf.resize(old + kChunk);
    const int n = gzread(f, buf.data() + old, kChunk);
    if (n < 0) {
      int errnum = 0;
      const std::string msg = gzerror(f, &errnum);
      gzclose(f);
      failFile(ctx, "a valid .gridmap(.gz) file: reading '" + path +
                        "' failed (zlib: " + msg + ")");
    }
    buf.resize(old + static_cast<std::size_t>(n));
    if (n == 0) break;
  }
  int errnum = Z_OK;
  const std::string msg = gzerror(f, &errnum);
  const int rc = gzclose(f);
  // Z_BUF_ERROR: the input ended in the middle of a gzip stream.
  if (errnum != Z_OK || rc != Z_OK)
    failFile(ctx, "a complete .gridmap(.gz) file: '" + path +
                      "' is truncated or corrupt (zlib: " +
                      (msg.empty() ? "unexpected end of file" : msg) + ")");
  return buf;
}

template <class T>
bool readLE(const std::vector<std::uint8_t>& b, std::size_t& pos, T& out) {
  if (pos + sizeof(T) > b.size()) return false;
  std::memcpy(&out, b.data() + pos, sizeof(T));  // MRPT streams are LE
  pos += sizeof(T);
  return true;
}

// Checks the stream header and the grid header against the data length
// before MRPT allocates anything: a corrupt size field would otherwise make
// MRPT allocate (and fill) gigabytes before failing.
void checkGridmapHeader(const std::vector<std::uint8_t>& b,
                        const std::string& path, const ErrorContext& ctx) {
  const std::string what =
      "an MRPT-serialised COccupancyGridMap2D (.gridmap, optionally "
      "gzip-compressed): '" +
      path + "' ";
  if (b.empty()) failFile(ctx, what + "is empty");
  if (!(b[0] & 0x80))
    failFile(ctx, what + "does not start with an MRPT object header");
  const std::size_t len = b[0] & 0x7F;
  if (len == 0 || len > 120 || 2 + len > b.size())
    failFile(ctx, what + "has a corrupt object header");
  const std::string name(reinterpret_cast<const char*>(b.data()) + 1, len);
  for (unsigned char c : name)
    if (!std::isalnum(c) && c != '_' && c != ':')
      failFile(ctx, what + "has a corrupt object header");
  // MRPT >= 2 writes the qualified name, older files the bare one.
  if (name != "mrpt::maps::COccupancyGridMap2D" &&
      name != "COccupancyGridMap2D")
    failFile(ctx, what + "holds a " + name + " instead");
  const auto version = static_cast<std::int8_t>(b[1 + len]);
  std::size_t pos = 2 + len;
  if (version < 0 || version > 6)
    failFile(ctx, what + "has unknown serialisation version " +
                      std::to_string(version));
  std::uint8_t bits = 8;
  std::uint32_t sx = 0, sy = 0;
  float x_min = 0, x_max = 0, y_min = 0, y_max = 0, res = 0;
  const bool ok = (version < 2 || readLE(b, pos, bits)) && readLE(b, pos, sx) &&
                  readLE(b, pos, sy) && readLE(b, pos, x_min) &&
                  readLE(b, pos, x_max) && readLE(b, pos, y_min) &&
                  readLE(b, pos, y_max) && readLE(b, pos, res);
  if (!ok) failFile(ctx, what + "is truncated (in the grid header)");
  const bool sane = (bits == 8 || bits == 16) && std::isfinite(x_min) &&
                    std::isfinite(x_max) && std::isfinite(y_min) &&
                    std::isfinite(y_max) && std::isfinite(res) && res > 0 &&
                    x_max > x_min && y_max > y_min &&
                    (double(x_max) - x_min) / res < 1e9 &&
                    (double(y_max) - y_min) / res < 1e9;
  if (!sane) failFile(ctx, what + "has a corrupt grid header");
  // The cell count MRPT's setSize() will derive from the limits.
  auto cells = [res](float lo, float hi) {
    lo = res * std::round(lo / res);
    hi = res * std::round(hi / res);
    return static_cast<std::uint64_t>(std::llround((hi - lo) / res));
  };
  const std::uint64_t nx = cells(x_min, x_max), ny = cells(y_min, y_max);
  if (nx + 1 < sx || sx + 1 < nx || ny + 1 < sy || sy + 1 < ny)
    failFile(ctx, what + "has a corrupt grid header (size " +
                      std::to_string(sx) + " x " + std::to_string(sy) +
                      " does not match its limits)");
  if (static_cast<double>(nx) * static_cast<double>(ny) >
      static_cast<double>(ctx.max_cells))
    failFile(ctx, what + "is too large (" + std::to_string(nx) + " x " +
                      std::to_string(ny) + " cells; " + budgetText(ctx) + ")");
  if (res < WorldParams::kMinResolution_m ||
      res > WorldParams::kMaxResolution_m)
    failFile(ctx, what + "has resolution " + config::formatReal(res) +
                      " m; expected one in [0.001, 10] m");
  for (const float edge : {x_min, x_max, y_min, y_max})
    if (std::fabs(edge) > WorldParams::kMaxCoordinate_m ||
        std::fabs(edge) / res > WorldParams::kMaxCoordinateCells)
      failFile(ctx, what + "has a map edge at " + config::formatReal(edge) +
                        " m; expected edges within 1e4 m and 1e6 cells of "
                        "W's origin");
  const std::uint64_t need = nx * ny * (bits / 8u);
  if (b.size() - pos < need)
    failFile(ctx, what + "is truncated (" + std::to_string(nx) + " x " +
                      std::to_string(ny) + " cells need " +
                      std::to_string(need) + " bytes, " +
                      std::to_string(b.size() - pos) + " follow)");
  pos += need;
  if (version < 1) return;
  // The options that follow (versions 1-6 alike) are fixed-size except one
  // std::vector<float> (likelihoodOptions.OWA_weights, a uint32 count then
  // the floats): 20 bytes of insertion options, then 58 of likelihood
  // options before it. A corrupt count would make MRPT allocate up to 16 GiB.
  constexpr std::size_t kBeforeOwa = 20 + 58;
  std::uint32_t owa = 0;
  pos += kBeforeOwa;
  if (!readLE(b, pos, owa))
    failFile(ctx, what + "is truncated (in the grid options)");
  if (static_cast<std::uint64_t>(owa) * 4 > b.size() - pos)
    failFile(ctx, what + "has a corrupt grid header (an options vector of " +
                      std::to_string(owa) + " floats in " +
                      std::to_string(b.size() - pos) + " bytes)");
}

// ------------------------------------------------------------------ yaml --

using mrpt::containers::yaml;

}  // namespace

std::string briefWhat(const std::exception& e) {
  // MRPT's what() is a banner, "Message: ...", "Location: ..." and a call
  // stack (nested exceptions repeat the block); keep the innermost message.
  std::istringstream is(e.what());
  std::string line, first, message;
  while (std::getline(is, line)) {
    line = trim(line);
    if (line.empty() || line.rfind("==", 0) == 0) continue;
    if (first.empty()) first = line;
    if (line.rfind("Message:", 0) == 0) message = trim(line.substr(8));
  }
  std::string out = !message.empty() ? message : first;
  if (out.empty()) out = "unknown error";
  if (out.size() > 200) out = out.substr(0, 200) + "...";
  return out;
}

std::string latticeProblem(double value_m, double res_m,
                           const std::string& what) {
  const double k = value_m / res_m;
  // 1e-6 cells, plus room for the rounding of the division itself.
  if (std::fabs(k - std::round(k)) <= 1e-6 + 1e-12 * std::fabs(k)) return {};
  return what + " a whole multiple of the resolution " +
         config::formatReal(res_m) +
         " m (MRPT grids put cell edges on multiples of the resolution), "
         "e.g. " +
         shortReal(std::floor(k) * res_m) + " or " +
         shortReal(std::ceil(k) * res_m);
}

void checkOnLattice(double value_m, double res_m, const std::string& where,
                    const std::string& key, const std::string& what) {
  const std::string problem = latticeProblem(value_m, res_m, what);
  if (!problem.empty())
    throw InputError(where, "world", key, config::formatReal(value_m), problem);
}

mrpt::maps::COccupancyGridMap2D loadImage(const std::string& path,
                                          double resolution_m,
                                          double origin_x_m, double origin_y_m,
                                          const ErrorContext& ctx) {
  const mrpt::img::CImage img = decodeImage(path, ctx, "an image");
  const auto w = img.getWidth(), h = img.getHeight();
  const auto r = static_cast<float>(resolution_m);
  mrpt::maps::COccupancyGridMap2D grid;
  // Size the grid first: loadFromBitmap() only applies resolution and origin
  // when the grid's size differs from the image's, so a 800 x 800 image
  // loaded into a default-constructed (800 x 800 cell) grid would silently
  // keep the default limits.
  grid.setSize(static_cast<float>(origin_x_m),
               static_cast<float>(origin_x_m + w * resolution_m),
               static_cast<float>(origin_y_m),
               static_cast<float>(origin_y_m + h * resolution_m), r, 0.5f);
  // MRPT's origin is the pixel (x from the left, y from the BOTTOM) that
  // lands on W (0, 0): the bottom-left corner at (ox, oy) puts W (0, 0) at
  // pixel (-ox / r, -oy / r).
  const mrpt::math::TPoint2D origin_px(-origin_x_m / resolution_m,
                                       -origin_y_m / resolution_m);
  bool ok = false;
  std::string why;
  try {
    ok = grid.loadFromBitmap(img, r, origin_px);
  } catch (const std::exception& e) {
    why = " (" + briefWhat(e) + ")";
  }
  if (!ok || grid.getSizeX() != w || grid.getSizeY() != h)
    failFile(ctx,
             "an image MRPT can load as a grid: '" + path + "' failed" + why);
  return grid;
}

mrpt::maps::COccupancyGridMap2D loadGridmap(const std::string& path,
                                            const ErrorContext& ctx) {
  const std::vector<std::uint8_t> bytes = readMaybeGzipped(path, ctx);
  checkGridmapHeader(bytes, path, ctx);
  try {
    mrpt::io::CMemoryStream ms;
    ms.assignMemoryNotOwn(bytes.data(), bytes.size());
    auto arch = mrpt::serialization::archiveFrom(ms);
    const auto obj = arch.ReadObject();
    const auto grid =
        std::dynamic_pointer_cast<mrpt::maps::COccupancyGridMap2D>(obj);
    if (!grid) failFile(ctx, "a COccupancyGridMap2D in '" + path + "'");
    if (grid->getSizeX() == 0 || grid->getSizeY() == 0 ||
        !(grid->getResolution() > 0))
      failFile(ctx, "a non-empty grid in '" + path + "'");
    // Copy only limits and cells: a corrupt file can leave invalid bool and
    // enum values in the deserialised insertion/likelihood options, and
    // copying those (the implicit copy constructor) is undefined behaviour.
    mrpt::maps::COccupancyGridMap2D out;
    out.setSize(grid->getXMin(), grid->getXMax(), grid->getYMin(),
                grid->getYMax(), grid->getResolution(), 0.5f);
    if (out.getSizeX() != grid->getSizeX() ||
        out.getSizeY() != grid->getSizeY())
      failFile(ctx, "a consistent grid in '" + path + "' (its size " +
                        std::to_string(grid->getSizeX()) + " x " +
                        std::to_string(grid->getSizeY()) +
                        " does not match its limits)");
    const mrpt::maps::COccupancyGridMap2D* src = grid.get();
    for (unsigned y = 0; y < src->getSizeY(); ++y)
      std::copy_n(src->getRow(static_cast<int>(y)), src->getSizeX(),
                  out.getRow(static_cast<int>(y)));
    return out;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    failFile(ctx, "a valid MRPT .gridmap(.gz) file: '" + path +
                      "' could not be read (" + briefWhat(e) + ")");
  }
}

mrpt::maps::COccupancyGridMap2D loadRosYaml(
    const std::string& path, const ErrorContext& ctx,
    std::vector<std::uint8_t>& unknown) {
  const std::string ros =
      "a ROS map_server .yaml (image, resolution, origin, negate, "
      "occupied_thresh, free_thresh[, mode]): '" +
      path + "' ";
  std::string yaml_text;
  try {
    yaml_text = config::readConfigText(path);
  } catch (const InputError& e) {
    failFile(ctx, ros + "cannot be read (" + e.expected() + ")");
  }
  if (yaml_text.size() > kMaxYamlBytes)
    failFile(ctx, ros + "is larger than 1 MiB");
  checkYamlNesting(yaml_text, ctx, path);
  checkYamlDuplicateKeys(yaml_text, ctx, path);
  yaml doc;
  try {
    doc = yaml::FromText(yaml_text);
  } catch (const std::exception& e) {
    failFile(ctx, ros + "does not parse (" + briefWhat(e) + ")");
  }
  if (!doc.isMap()) failFile(ctx, ros + "is not a YAML mapping");

  auto text = [&](const char* field) -> std::string {
    if (!doc.has(field)) failFile(ctx, ros + "has no '" + field + "' field");
    try {
      const auto node = doc[field];
      if (!node.isScalar()) throw std::runtime_error("not a scalar");
      return trim(node.as<std::string>());
    } catch (const std::exception&) {
      failFile(ctx, ros + "has a '" + field + "' that is not a plain value");
    }
  };
  auto number = [&](const char* field, bool (*ok)(double),
                    const char* expected) {
    const std::string s = text(field);
    double v = 0;
    if (!parseReal(s, v) || !ok(v))
      failFile(ctx,
               ros + "has " + field + ": '" + s + "'; expected " + expected);
    return v;
  };
  auto saneResolution = [](double v) {
    return v >= WorldParams::kMinResolution_m &&
           v <= WorldParams::kMaxResolution_m;
  };
  auto probability = [](double v) { return v >= 0 && v <= 1; };

  const std::string image = text("image");
  const double res =
      number("resolution", saneResolution, "a number in [0.001, 10] [m/pixel]");

  std::vector<double> origin;
  {
    if (!doc.has("origin")) failFile(ctx, ros + "has no 'origin' field");
    bool ok = false;
    try {
      const auto node = doc["origin"];
      if (node.isSequence()) {
        ok = true;
        for (const auto& item : node.asSequence()) {
          double v = 0;
          if (!item.isScalar() || !parseReal(item.as<std::string>(), v)) {
            ok = false;
            break;
          }
          origin.push_back(v);
        }
      }
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok || origin.size() < 2 || origin.size() > 3)
      failFile(ctx, ros + "has a bad 'origin'; expected [x, y, yaw] in m, rad");
    if (origin.size() == 3 && origin[2] != 0.0)
      failFile(ctx, ros + "has origin yaw " + config::formatReal(origin[2]) +
                        "; expected 0 (MRPT grids cannot be rotated)");
  }

  const std::string negate_s = text("negate");
  bool negate = false;
  if (negate_s == "1" || negate_s == "true" || negate_s == "True")
    negate = true;
  else if (!(negate_s == "0" || negate_s == "false" || negate_s == "False"))
    failFile(ctx, ros + "has negate: '" + negate_s + "'; expected 0 or 1");
  const double occ_th =
      number("occupied_thresh", probability, "a number in [0, 1]");
  const double free_th =
      number("free_thresh", probability, "a number in [0, 1]");
  if (free_th > occ_th)
    failFile(ctx, ros + "has free_thresh > occupied_thresh");
  bool scale = false;
  if (doc.has("mode")) {
    const std::string mode = text("mode");
    if (mode == "scale")
      scale = true;
    else if (mode != "trinary")
      failFile(ctx, ros + "has mode: '" + mode +
                        "'; expected trinary or scale (raw is not supported)");
  }
  for (int axis = 0; axis < 2; ++axis) {
    if (std::fabs(origin[axis]) > WorldParams::kMaxCoordinate_m ||
        std::fabs(origin[axis]) / res > WorldParams::kMaxCoordinateCells)
      failFile(ctx, ros + "has origin " + (axis ? "y " : "x ") +
                        config::formatReal(origin[axis]) +
                        "; expected it within 1e4 m and 1e6 cells of W's "
                        "origin");
    const std::string problem = latticeProblem(
        origin[axis], res,
        ros + "has origin " + (axis ? "y " : "x ") +
            config::formatReal(origin[axis]) + "; expected it to be");
    if (!problem.empty()) failFile(ctx, problem);
  }

  fs::path img_path(image);
  if (img_path.is_relative())
    img_path = fs::path(path).parent_path() / img_path;
  const std::string img_file = img_path.lexically_normal().string();
  std::error_code ec;
  const fs::file_status st = fs::status(img_file, ec);
  if (!fs::exists(st))
    failFile(ctx, ros + "names image: '" + image + "', but '" + img_file +
                      "' does not exist");
  if (!fs::is_regular_file(st))
    failFile(ctx, ros + "names image: '" + image + "', but '" + img_file +
                      "' is not a regular file (a " +
                      (fs::is_directory(st) ? "directory"
                                            : "FIFO, device or socket") +
                      ")");
  const mrpt::img::CImage img =
      decodeImage(img_file, ctx, "a ROS map image (named by '" + path + "')");

  const auto w = img.getWidth(), h = img.getHeight();
  mrpt::maps::COccupancyGridMap2D grid;
  grid.setSize(
      static_cast<float>(origin[0]), static_cast<float>(origin[0] + w * res),
      static_cast<float>(origin[1]), static_cast<float>(origin[1] + h * res),
      static_cast<float>(res), 0.5f);
  if (grid.getSizeX() != w || grid.getSizeY() != h)
    failFile(ctx, ros + "gives a grid of the wrong size");
  // ROS map_server (image_loader.cpp): p = (255 - grey) / 255 (grey
  // inverted first when negate); p > occupied_thresh: occupied, p <
  // free_thresh: free, else unknown (trinary) or scaled between them.
  unknown.assign(static_cast<std::size_t>(w) * h, 0);
  for (unsigned y = 0; y < h; ++y) {
    const auto* row = img.ptrLine<std::uint8_t>(h - 1 - y);  // image top down
    for (unsigned x = 0; x < w; ++x) {
      const int grey = negate ? 255 - row[x] : row[x];
      const double p = (255.0 - grey) / 255.0;
      double p_occ;
      if (p > occ_th)
        p_occ = 1.0;
      else if (p < free_th)
        p_occ = 0.0;
      else if (!scale || occ_th <= free_th) {
        p_occ = 0.5;
        unknown[x + static_cast<std::size_t>(y) * w] = 1;
      } else
        p_occ = 0.99 * (p - free_th) / (occ_th - free_th);
      grid.setCell(static_cast<int>(x), static_cast<int>(y),
                   static_cast<float>(1.0 - p_occ));
    }
  }
  return grid;
}

bool imageHeaderSize(const std::string& path, std::uint64_t& width,
                     std::uint64_t& height) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  struct Closer {
    std::FILE* f;
    ~Closer() { std::fclose(f); }
  } closer{f};
  const std::string h = readAt(f, 0, 64);
  // PNG: the signature, then the IHDR chunk (width, height: 4 bytes BE).
  if (h.size() >= 24 && h.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 &&
      h.compare(12, 4, "IHDR") == 0) {
    width = be(h, 16, 4);
    height = be(h, 20, 4);
    return true;
  }
  // BMP: "BM", the DIB header size at 14; 12 (OS/2): 16-bit sizes at 18,
  // 20; otherwise 32-bit at 18, 22 (height negative for top-down).
  if (h.size() >= 26 && h[0] == 'B' && h[1] == 'M') {
    const std::uint32_t dib = le(h, 14, 4);
    if (dib == 12) {
      width = le(h, 18, 2);
      height = le(h, 20, 2);
    } else {
      const auto w = static_cast<std::int32_t>(le(h, 18, 4));
      const auto hh = static_cast<std::int32_t>(le(h, 22, 4));
      width =
          static_cast<std::uint64_t>(w < 0 ? -static_cast<std::int64_t>(w) : w);
      height = static_cast<std::uint64_t>(
          hh < 0 ? -static_cast<std::int64_t>(hh) : hh);
    }
    return true;
  }
  // PNM (P1-P6): whitespace and '#' comments, then width and height.
  if (h.size() >= 2 && h[0] == 'P' && h[1] >= '1' && h[1] <= '6') {
    const std::string t = readAt(f, 0, 4096);
    std::size_t i = 2;
    std::uint64_t v[2] = {0, 0};
    for (auto& out : v) {
      for (;;) {
        while (i < t.size() && std::isspace(static_cast<unsigned char>(t[i])))
          ++i;
        if (i < t.size() && t[i] == '#') {
          while (i < t.size() && t[i] != '\n') ++i;
          continue;
        }
        break;
      }
      if (i >= t.size() || !std::isdigit(static_cast<unsigned char>(t[i])))
        return false;
      int digits = 0;
      while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) {
        if (++digits > 10) return false;
        out = out * 10 + static_cast<std::uint64_t>(t[i] - '0');
        ++i;
      }
    }
    width = v[0];
    height = v[1];
    return true;
  }
  // JPEG: walk the segments to the first SOFn (n != 4, 8, 12: those are
  // DHT, JPG, DAC); height then width, 2 bytes BE, after the precision.
  if (h.size() >= 4 && static_cast<unsigned char>(h[0]) == 0xFF &&
      static_cast<unsigned char>(h[1]) == 0xD8) {
    long pos = 2;
    for (int seg = 0; seg < 10000; ++seg) {
      const std::string m = readAt(f, pos, 9);
      if (m.size() < 4 || static_cast<unsigned char>(m[0]) != 0xFF)
        return false;
      const unsigned marker = static_cast<unsigned char>(m[1]);
      if (marker == 0xFF) {  // fill byte
        ++pos;
        continue;
      }
      if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) ||
          marker == 0x01) {
        pos += 2;
        continue;
      }
      if (marker == 0xD9 || marker == 0xDA) return false;  // no SOF before
      const std::uint32_t len = be(m, 2, 2);
      if (len < 2) return false;
      if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 &&
          marker != 0xC8 && marker != 0xCC) {
        if (m.size() < 9) return false;
        height = be(m, 5, 2);
        width = be(m, 7, 2);
        return true;
      }
      pos += 2 + static_cast<long>(len);
    }
    return false;
  }
  return false;
}

void checkYamlDuplicateKeys(const std::string& text, const ErrorContext& ctx,
                            const std::string& path) {
  // The top level of a map_server yaml: "key: value" lines at column 0.
  // MRPT's parser keeps the last of two equal keys without a word.
  std::map<std::string, int> seen;
  std::istringstream is(text);
  std::string l;
  for (int n = 1; std::getline(is, l); ++n) {
    if (l.empty() || l[0] == ' ' || l[0] == '\t' || l[0] == '#' ||
        l[0] == '-' || l[0] == '{' || l[0] == '\'' || l[0] == '"')
      continue;
    const auto colon = l.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = trim(l.substr(0, colon));
    const auto [it, fresh] = seen.emplace(key, n);
    if (!fresh)
      failFile(ctx, "a ROS map_server .yaml with each key once: '" + path +
                        "' sets '" + key.substr(0, 80) + "' at line " +
                        std::to_string(it->second) + " and again at line " +
                        std::to_string(n));
  }
}

void checkYamlNesting(const std::string& text, const ErrorContext& ctx,
                      const std::string& path) {
  int flow = 0, line = 1;
  std::vector<std::size_t> indents;  // block indentation levels open
  bool at_line_start = true;
  std::size_t indent = 0;
  char quote = 0;
  const auto tooDeep = [&] {
    failFile(ctx, "a ROS map_server .yaml nested at most " +
                      std::to_string(kMaxYamlNesting) + " levels deep: '" +
                      path + "' nests deeper at line " + std::to_string(line));
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      at_line_start = true;
      indent = 0;
      if (quote == '\'') quote = 0;  // plain single-line scalars only
      continue;
    }
    if (quote) {
      if (c == quote) quote = 0;
      continue;
    }
    if (at_line_start) {
      if (c == ' ') {
        ++indent;
        continue;
      }
      if (c == '#' || c == '\r') {
        while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
        continue;
      }
      at_line_start = false;
      if (flow == 0) {
        while (!indents.empty() && indents.back() >= indent) indents.pop_back();
        indents.push_back(indent);
        // "- - - x": each dash opens one more level.
        std::size_t j = i;
        while (j + 1 < text.size() && (text[j] == '-' || text[j] == '?') &&
               (text[j + 1] == ' ' || text[j + 1] == '\t')) {
          indents.push_back(indent + (j - i) + 1);
          j += 2;
          while (j < text.size() && text[j] == ' ') ++j;
        }
        if (indents.size() > static_cast<std::size_t>(kMaxYamlNesting))
          tooDeep();
      }
    }
    if (c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t')) {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      if (++flow + static_cast<int>(indents.size()) > kMaxYamlNesting)
        tooDeep();
    } else if (c == ']' || c == '}') {
      if (flow > 0) --flow;
    }
  }
}

}  // namespace formsim::world::detail
