// Broad phase for N Burger chassis boxes: ODE's spaces (simple, hash,
// quadtree, sweep-and-prune) against the sweep along x that OdeBackend uses,
// on the layout the swarm benchmarks use (a grid of formations: columns
// 0.6 m apart, rows 0.6 m apart, every robot a little off its slot), every
// box moved a little each step as robots do. What is timed is one step of
// the broad phase: the boxes' new positions and the candidate pairs, not
// the narrow phase (the same for all). Items per second: robots per second.
//
//   ./build/bench/bench_broadphase [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "formsim/core/sort.h"

namespace {

constexpr double kLength = 0.138, kWidth = 0.178, kHeight = 0.182;

struct Layout {
  std::vector<double> x, y;
  explicit Layout(std::size_t n) {
    const auto cols =
        static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(n))));
    for (std::size_t i = 0; i < n; ++i) {
      // A fixed pseudo-random offset per robot (no RNG state to time).
      const double jx = 0.05 * std::sin(1.7 * static_cast<double>(i));
      const double jy = 0.05 * std::cos(2.3 * static_cast<double>(i));
      x.push_back(0.6 * static_cast<double>(i % cols) + jx);
      y.push_back(0.6 * static_cast<double>(i / cols) + jy);
    }
  }
  /// Step k: every robot 0.2 mm further along x (0.2 m/s at 1 ms).
  double xAt(std::size_t i, int k) const { return x[i] + 2e-4 * (k % 1000); }
};

void countPair(void* data, dGeomID, dGeomID) { ++*static_cast<long*>(data); }

void odeSpace(benchmark::State& state, dSpaceID (*make)()) {
  dInitODE2(0);
  const auto n = static_cast<std::size_t>(state.range(0));
  const Layout lay(n);
  dSpaceID space = make();
  std::vector<dGeomID> g(n);
  for (std::size_t i = 0; i < n; ++i) {
    g[i] = dCreateBox(space, kLength, kWidth, kHeight);
    dGeomSetPosition(g[i], lay.x[i], lay.y[i], 0.1);
  }
  long pairs = 0;
  int k = 0;
  for (auto _ : state) {
    ++k;
    for (std::size_t i = 0; i < n; ++i)
      dGeomSetPosition(g[i], lay.xAt(i, k), lay.y[i], 0.1);
    dSpaceCollide(space, &pairs, &countPair);
  }
  benchmark::DoNotOptimize(pairs);
  state.counters["pairs_per_step"] =
      static_cast<double>(pairs) / static_cast<double>(std::max(k, 1));
  state.SetItemsProcessed(state.iterations() * state.range(0));
  dSpaceDestroy(space);  // destroys its geoms
}

void BM_Simple(benchmark::State& s) {
  odeSpace(s, [] { return dSimpleSpaceCreate(nullptr); });
}
void BM_Hash(benchmark::State& s) {
  // Cells from 2^-3 to 2^0 m: the box (0.23 m across) falls in 2^-2.
  odeSpace(s, [] {
    dSpaceID h = dHashSpaceCreate(nullptr);
    dHashSpaceSetLevels(h, -3, 0);
    return h;
  });
}
void BM_Quadtree(benchmark::State& s) {
  odeSpace(s, [] {
    const dVector3 c = {30.0, 30.0, 0.0, 0.0}, e = {80.0, 80.0, 1.0, 0.0};
    return dQuadTreeSpaceCreate(nullptr, c, e, 6);
  });
}
void BM_SweepAndPrune(benchmark::State& s) {
  odeSpace(s, [] { return dSweepAndPruneSpaceCreate(nullptr, dSAP_AXES_XYZ); });
}

/// OdeBackend's broad phase: box centres read once, indices kept sorted by
/// x between steps (insertion sort: nearly sorted), pairs within the
/// circumscribed reach in x and y.
void BM_OwnSweep(benchmark::State& state) {
  dInitODE2(0);
  const auto n = static_cast<std::size_t>(state.range(0));
  const Layout lay(n);
  std::vector<dGeomID> g(n);
  for (std::size_t i = 0; i < n; ++i) {
    g[i] = dCreateBox(nullptr, kLength, kWidth, kHeight);
    dGeomSetPosition(g[i], lay.x[i], lay.y[i], 0.1);
  }
  std::vector<std::size_t> sweep(n);
  for (std::size_t i = 0; i < n; ++i) sweep[i] = i;
  std::vector<double> xs(n), ys(n);
  const double reach = 2.0 * std::hypot(0.5 * kLength, 0.5 * kWidth);
  long pairs = 0;
  int k = 0;
  for (auto _ : state) {
    ++k;
    for (std::size_t i = 0; i < n; ++i) {
      dGeomSetPosition(g[i], lay.xAt(i, k), lay.y[i], 0.1);
      const dReal* p = dGeomGetPosition(g[i]);
      xs[i] = p[0];
      ys[i] = p[1];
    }
    formsim::insertionSortBy(sweep, [&xs](std::size_t i) { return xs[i]; });
    for (std::size_t a = 0; a < n; ++a) {
      const std::size_t i = sweep[a];
      for (std::size_t b = a + 1; b < n; ++b) {
        const std::size_t j = sweep[b];
        if (xs[j] - xs[i] > reach) break;
        if (std::abs(ys[j] - ys[i]) > reach) continue;
        countPair(&pairs, g[i], g[j]);
      }
    }
  }
  benchmark::DoNotOptimize(pairs);
  state.counters["pairs_per_step"] =
      static_cast<double>(pairs) / static_cast<double>(std::max(k, 1));
  state.SetItemsProcessed(state.iterations() * state.range(0));
  for (dGeomID x : g) dGeomDestroy(x);
}

}  // namespace

BENCHMARK(BM_OwnSweep)->Arg(10)->Arg(100)->Arg(1000)->Arg(10000);
BENCHMARK(BM_Hash)->Arg(10)->Arg(100)->Arg(1000)->Arg(10000);
BENCHMARK(BM_Quadtree)->Arg(10)->Arg(100)->Arg(1000)->Arg(10000);
BENCHMARK(BM_SweepAndPrune)->Arg(10)->Arg(100)->Arg(1000)->Arg(10000);
BENCHMARK(BM_Simple)->Arg(10)->Arg(100)->Arg(1000);
BENCHMARK_MAIN();
