#include "geometry.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

namespace formsim::world::detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

inline std::size_t idx(int i, int j, int stride) {
  return static_cast<std::size_t>(i) +
         static_cast<std::size_t>(j) * static_cast<std::size_t>(stride);
}

}  // namespace

std::vector<CellRect> mergeOccupied(const std::vector<std::uint8_t>& occ,
                                    int nx, int ny, std::size_t max_rects) {
  // todo = occupied and not yet covered by an emitted rectangle.
  // A free map (the empty arena: 4 million cells) needs no working copy.
  if (std::count(occ.begin(), occ.end(), 0) ==
      static_cast<std::ptrdiff_t>(occ.size()))
    return {};
  // (0 or 1, so that memchr finds the next one.)
  std::vector<std::uint8_t> todo(occ.size());
  std::transform(occ.begin(), occ.end(), todo.begin(),
                 [](std::uint8_t c) { return std::uint8_t{c != 0}; });
  auto at = [&](int i, int j) { return todo[idx(i, j, nx)] != 0; };
  auto rowAll = [&](int i0, int j, int w) {
    for (int i = i0; i < i0 + w; ++i)
      if (!at(i, j)) return false;
    return true;
  };
  auto colAll = [&](int i, int j0, int h) {
    for (int j = j0; j < j0 + h; ++j)
      if (!at(i, j)) return false;
    return true;
  };

  std::vector<CellRect> out;
  for (int j = 0; j < ny; ++j) {
    const std::uint8_t* row = todo.data() + idx(0, j, nx);
    for (int i = 0; i < nx; ++i) {
      // Skip to the row's next cell to cover (memchr: a free map's rows
      // cost next to nothing).
      const void* next =
          std::memchr(row + i, 1, static_cast<std::size_t>(nx - i));
      if (!next) break;
      i = static_cast<int>(static_cast<const std::uint8_t*>(next) - row);
      // Candidate A: the longest run to the right, then as many rows up.
      int wa = 1;
      while (i + wa < nx && at(i + wa, j)) ++wa;
      int ha = 1;
      while (j + ha < ny && rowAll(i, j + ha, wa)) ++ha;
      // Candidate B: the longest run up, then as many columns right.
      int hb = 1;
      while (j + hb < ny && at(i, j + hb)) ++hb;
      int wb = 1;
      while (i + wb < nx && colAll(i + wb, j, hb)) ++wb;

      const bool pick_a =
          static_cast<long long>(wa) * ha >= static_cast<long long>(wb) * hb;
      const CellRect r =
          pick_a ? CellRect{i, j, wa, ha} : CellRect{i, j, wb, hb};
      for (int jj = r.j0; jj < r.j0 + r.h; ++jj)
        std::fill_n(
            todo.begin() + static_cast<std::ptrdiff_t>(idx(r.i0, jj, nx)), r.w,
            std::uint8_t{0});
      out.push_back(r);
      if (out.size() >= max_rects) return out;
    }
  }
  return out;
}

std::vector<std::int32_t> cornerFeatureTransform(
    const std::vector<std::uint8_t>& occ, int nx, int ny) {
  const int cw = nx + 1, ch = ny + 1;
  auto cellOcc = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < nx && j < ny && occ[idx(i, j, nx)] != 0;
  };
  auto isSite = [&](int i, int j) {
    return cellOcc(i - 1, j - 1) || cellOcc(i, j - 1) || cellOcc(i - 1, j) ||
           cellOcc(i, j);
  };

  // Phase 1, along each lattice column: the row of the nearest site in that
  // column (-1: none). Two linear sweeps.
  std::vector<std::int32_t> near_row(static_cast<std::size_t>(cw) * ch, -1);
  for (int i = 0; i < cw; ++i) {
    int last = -1;
    for (int j = 0; j < ch; ++j) {
      if (isSite(i, j)) last = j;
      near_row[idx(i, j, cw)] = last;
    }
    last = -1;
    for (int j = ch - 1; j >= 0; --j) {
      const std::size_t k = idx(i, j, cw);
      if (near_row[k] == j) last = j;
      if (last >= 0 && (near_row[k] < 0 || last - j < j - near_row[k]))
        near_row[k] = last;
    }
  }

  // Phase 2, along each lattice row: lower envelope of the parabolas
  // (i - q)^2 + dy(q)^2 over the columns q that have a site (FH 2012).
  std::vector<std::int32_t> feature(static_cast<std::size_t>(cw) * ch, -1);
  std::vector<double> f(static_cast<std::size_t>(cw));
  std::vector<int> v(static_cast<std::size_t>(cw));
  std::vector<double> z(static_cast<std::size_t>(cw) + 1);
  for (int j = 0; j < ch; ++j) {
    int k = -1;
    for (int q = 0; q < cw; ++q) {
      const int r = near_row[idx(q, j, cw)];
      if (r < 0) continue;
      const double dy = r - j;
      f[q] = dy * dy;
      const double fq = f[q] + static_cast<double>(q) * q;
      if (k < 0) {
        k = 0;
        v[0] = q;
        z[0] = -kInf;
        z[1] = kInf;
        continue;
      }
      double s;
      for (;;) {
        const int p = v[k];
        s = (fq - (f[p] + static_cast<double>(p) * p)) / (2.0 * (q - p));
        if (s > z[k]) break;
        --k;  // z[0] = -inf, so k never drops below 0
      }
      ++k;
      v[k] = q;
      z[k] = s;
      z[k + 1] = kInf;
    }
    if (k < 0) continue;  // no site in any column: whole row stays -1
    k = 0;
    for (int q = 0; q < cw; ++q) {
      while (z[k + 1] < q) ++k;
      const int p = v[k];
      feature[idx(q, j, cw)] =
          static_cast<std::int32_t>(idx(p, near_row[idx(p, j, cw)], cw));
    }
  }
  return feature;
}

double clearanceCells(const std::vector<std::uint8_t>& occ,
                      const std::vector<std::int32_t>& feature, int nx, int ny,
                      double u, double v) {
  const int cx = std::clamp(static_cast<int>(std::floor(u)), 0, nx - 1);
  const int cy = std::clamp(static_cast<int>(std::floor(v)), 0, ny - 1);
  if (occ[idx(cx, cy, nx)]) return 0.0;
  if (feature.empty()) return kInf;
  const int cw = nx + 1;
  double best = kInf;
  std::int32_t last = -2;
  // The 6 x 6 lattice corners of the 5 x 5 cells around the query's cell.
  // (The 4 corners of its own cell give the proven bound; the 4 x 4 of the
  // 3 x 3 block still missed ~1 query in 3 million by up to 0.024 cells on
  // random maps, when lattice ties hide the nearest cell; 6 x 6 missed none
  // of 8e7.)
  for (int vj = std::max(0, cy - 2); vj <= std::min(ny, cy + 3); ++vj) {
    for (int vi = std::max(0, cx - 2); vi <= std::min(nx, cx + 3); ++vi) {
      const std::int32_t s = feature[idx(vi, vj, cw)];
      if (s < 0 || s == last) continue;
      last = s;
      const int si = s % cw, sj = s / cw;
      // The occupied cells having site (si, sj) as a corner.
      for (int cj = std::max(0, sj - 1); cj <= std::min(ny - 1, sj); ++cj) {
        for (int ci = std::max(0, si - 1); ci <= std::min(nx - 1, si); ++ci) {
          if (!occ[idx(ci, cj, nx)]) continue;
          const double dx = std::max(0.0, std::fabs(u - (ci + 0.5)) - 0.5);
          const double dy = std::max(0.0, std::fabs(v - (cj + 0.5)) - 0.5);
          best = std::min(best, dx * dx + dy * dy);
        }
      }
    }
  }
  return std::sqrt(best);
}

}  // namespace formsim::world::detail
