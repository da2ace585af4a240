// Private: pure grid geometry behind OccupancyWorld (no MRPT).
//
// The occupancy bitmap is row-major, bottom row first: cell (i, j) is
// occ[i + j * nx], i = column, j = row. Lattice corners (the cells' corner
// points) are indexed (i, j) with i in [0, nx], j in [0, ny]; corner (i, j)
// is the bottom-left corner of cell (i, j).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace formsim::world::detail {

/// A rectangle of cells: columns [i0, i0 + w), rows [j0, j0 + h).
struct CellRect {
  int i0, j0, w, h;
};

/// Disjoint rectangles whose union is exactly the occupied cells. Greedy:
/// the cells are visited bottom row first, left to right; each not yet
/// covered occupied cell seeds the larger of two maximal rectangles (grow
/// right then up, or grow up then right) over not yet covered occupied
/// cells. Stops once `max_rects` rectangles are emitted (a budget: the
/// result is then incomplete, and the caller rejects the map).
std::vector<CellRect> mergeOccupied(const std::vector<std::uint8_t>& occ,
                                    int nx, int ny,
                                    std::size_t max_rects = SIZE_MAX);

/// Nearest-site feature transform of the (nx+1) x (ny+1) corner lattice,
/// where the sites are the corners of occupied cells: for each corner, the
/// linear index (i + j * (nx + 1)) of a nearest site in Euclidean distance,
/// or -1 if there is no site at all. Exact (Felzenszwalb & Huttenlocher
/// 2012, "Distance Transforms of Sampled Functions", with argmin), O(corners).
/// Because cells are unit squares with corners on the lattice, the nearest
/// point of the occupied set to a lattice corner is itself a lattice corner,
/// so this is also the exact distance from corners to the occupied set.
std::vector<std::int32_t> cornerFeatureTransform(
    const std::vector<std::uint8_t>& occ, int nx, int ny);

/// Distance, in cell units, from the point (u, v) (cell units: cell (i, j)
/// is [i, i+1) x [j, j+1)) to the occupied cells, for (u, v) inside the map;
/// 0 inside an occupied cell; +inf without any occupied cell. Uses the
/// feature transform as described at OccupancyWorld::clearance().
double clearanceCells(const std::vector<std::uint8_t>& occ,
                      const std::vector<std::int32_t>& feature, int nx, int ny,
                      double u, double v);

}  // namespace formsim::world::detail
