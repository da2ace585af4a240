// Private: reading occupancy sources into MRPT grids, with every failure
// turned into an InputError naming the world .ini, [world] and the key.
#pragma once

#include <mrpt/maps/COccupancyGridMap2D.h>

#include <cstdint>
#include <string>
#include <vector>

namespace formsim::world::detail {

/// What the errors name: the world .ini (`where`) and the key's value as
/// the user wrote it (`file_value`, for key "file").
struct ErrorContext {
  std::string where;
  std::string file_value;
  /// [world] max_cells: the budget checked from headers before loading.
  std::int64_t max_cells = 25000000;
};

/// The pixel size of an image from its header alone (PNG, PNM, BMP, JPEG),
/// without decoding it. False if the format is none of these or the header
/// is unreadable.
bool imageHeaderSize(const std::string& path, std::uint64_t& width,
                     std::uint64_t& height);

/// Throws an InputError naming `field` unless the ROS yaml text nests
/// (flow brackets, block indentation, '- ' entries) at most 32 levels deep:
/// MRPT's yaml parser is recursive and would overflow the stack.
void checkYamlNesting(const std::string& text, const ErrorContext& ctx,
                      const std::string& path);
/// Throws an InputError naming `field` if a top-level key of the ROS yaml
/// text appears twice (MRPT's parser would keep the last one silently).
void checkYamlDuplicateKeys(const std::string& text, const ErrorContext& ctx,
                            const std::string& path);

/// Loads an image as a grid whose bottom-left corner is at
/// (origin_x_m, origin_y_m), one pixel per cell, P(free) = grey level / 255
/// (MRPT's loadFromBitmap: dark = occupied; colour is converted to grey).
mrpt::maps::COccupancyGridMap2D loadImage(const std::string& path,
                                          double resolution_m,
                                          double origin_x_m, double origin_y_m,
                                          const ErrorContext& ctx);

/// Reads an MRPT-serialised COccupancyGridMap2D, gzip-compressed or not.
mrpt::maps::COccupancyGridMap2D loadGridmap(const std::string& path,
                                            const ErrorContext& ctx);

/// Reads a ROS map_server map (.yaml + image), following ROS map_server's
/// conversion (trinary or scale mode, negate, thresholds). `unknown` gets
/// one byte per cell (row-major, bottom row first): 1 where ROS would say
/// unknown (-1: trinary mode, between free_thresh and occupied_thresh).
mrpt::maps::COccupancyGridMap2D loadRosYaml(const std::string& path,
                                            const ErrorContext& ctx,
                                            std::vector<std::uint8_t>& unknown);

/// A short, one-line description of an exception (MRPT's what() carries a
/// call stack).
std::string briefWhat(const std::exception& e);

/// Empty if `value_m` is a whole multiple of `res_m`; otherwise what was
/// expected instead, starting with `what` (e.g. "origin_x_m to be").
std::string latticeProblem(double value_m, double res_m,
                           const std::string& what);

/// Throws InputError(where, "world", key, value_m) unless `value_m` is a
/// whole multiple of `res_m`.
void checkOnLattice(double value_m, double res_m, const std::string& where,
                    const std::string& key, const std::string& what);

}  // namespace formsim::world::detail
