// Micro-benchmarks of libs/formation: the per-follower work of one control
// tick and its parts. Inputs come from a precomputed closed-loop run (leader
// broadcasts, follower poses, tracking errors) so that the compiler cannot
// fold the maths and the branches see realistic data.
//
//   bench_formation [--benchmark_filter=...]
//
// "per_follower" is the time per follower per control tick (SI prefix:
// "158n" is 158 ns).
#include <benchmark/benchmark.h>

#include <cstddef>
#include <memory>
#include <vector>

#include "formsim/core/rng.h"
#include "formsim/core/unicycle.h"
#include "formsim/formation/apf.h"
#include "formsim/formation/cbf.h"
#include "formsim/formation/controller.h"
#include "formsim/formation/estimator.h"
#include "formsim/formation/slot.h"

namespace {

using namespace formsim;
using namespace formsim::formation;

constexpr double kControlDt = 0.01;     // 100 Hz control
constexpr int kMeasurementEvery = 5;    // 20 Hz broadcasts
constexpr std::size_t kSamples = 4096;  // power of two: cheap wrap-around

/// One tick's inputs for one follower.
struct Sample {
  LeaderMeasurement z;  ///< the (noisy) broadcast of that tick
  Pose2 X_WF;           ///< the follower's own pose
  TrackingError e;      ///< its tracking error w.r.t. the true leader
};

/// A follower on a 1.5 m behind-right slot of a leader driving an arc, with
/// broadcast noise (5 cm, 0.05 rad, 0.02 m/s, 0.05 rad/s), closed with the
/// saturated Lyapunov law from a 0.5 m initial error.
const std::vector<Sample>& samples() {
  static const std::vector<Sample> s = [] {
    std::vector<Sample> out(kSamples);
    Rng rng(1);
    Pose2 X_WL{0, 0, 0}, X_WF{-1.8, -0.4, 0.2};
    const Twist2 u_L{0.15, 0.1};
    const Slot slot{1.5, 7 * kPi / 6, 0.2};
    const SaturationParams sat;
    const LyapunovParams lp;
    for (std::size_t k = 0; k < kSamples; ++k) {
      Sample& x = out[k];
      x.z.stamp_s = static_cast<double>(k) * kControlDt;
      x.z.state.pose = {rng.normal(X_WL.x, 0.05), rng.normal(X_WL.y, 0.05),
                        wrapToPi(rng.normal(X_WL.theta, 0.05))};
      x.z.state.twist = {rng.normal(u_L.v, 0.02), rng.normal(u_L.w, 0.05)};
      x.X_WF = X_WF;
      x.e = trackingError(X_WL, u_L, X_WF, slot);
      const Twist2 u = saturate(lyapunovLaw(x.e, lp), sat);
      X_WL = integrateUnicycle(X_WL, u_L, kControlDt);
      X_WF = integrateUnicycle(X_WF, u, kControlDt);
    }
    return out;
  }();
  return s;
}

/// The broadcast of sample k mod kSamples, stamped with the time of tick k
/// (time keeps increasing when the sample table wraps around).
LeaderMeasurement stamped(const Sample& s, std::size_t k) {
  LeaderMeasurement z = s.z;
  z.stamp_s = static_cast<double>(k) * kControlDt;
  return z;
}

void setPerFollower(benchmark::State& state, std::size_t followers) {
  const auto n = static_cast<double>(followers);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(followers));
  // Seconds per follower, printed with an SI prefix ("158n" = 158 ns).
  state.counters["per_follower"] =
      benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate |
                                benchmark::Counter::kInvert);
}

/// One follower's full control step: estimator step (a broadcast every 5th
/// tick), tracking error from the estimate, control law, saturation.
/// range(0) followers are stepped per iteration, each with its own
/// estimator, to show the cost once the estimators no longer sit in L1.
template <class Estimator, class Params>
void followerStep(benchmark::State& state, const Params& ep, bool lyapunov) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const std::vector<Sample>& in = samples();
  std::vector<std::unique_ptr<LeaderEstimator>> est;
  for (std::size_t i = 0; i < n; ++i)
    est.push_back(std::make_unique<Estimator>(ep));
  const Slot slot{1.5, 7 * kPi / 6, 0.2};
  const SaturationParams sat;
  const LyapunovParams lp;
  const FeedbackLinearizationParams fp;
  std::size_t k = 0;
  for (auto _ : state) {
    const Sample& s = in[k & (kSamples - 1)];
    const LeaderMeasurement z = stamped(s, k);
    const bool broadcast = k % kMeasurementEvery == 0;
    for (std::size_t i = 0; i < n; ++i) {
      LeaderEstimator& e = *est[i];
      e.step(z.stamp_s, broadcast ? &z : nullptr);
      const LeaderState& x = e.state();
      const TrackingError te = trackingError(x.pose, x.twist, s.X_WF, slot);
      const Twist2 u = saturate(
          lyapunov ? lyapunovLaw(te, lp) : feedbackLinearizationLaw(te, fp),
          sat);
      benchmark::DoNotOptimize(u);
    }
    ++k;
  }
  setPerFollower(state, n);
}

void BM_FollowerStep_SvsfLyapunov(benchmark::State& state) {
  followerStep<SvsfEstimator>(state, SvsfParams{}, true);
}
void BM_FollowerStep_SvsfFeedbackLinearization(benchmark::State& state) {
  followerStep<SvsfEstimator>(state, SvsfParams{}, false);
}
void BM_FollowerStep_EkfLyapunov(benchmark::State& state) {
  followerStep<EkfEstimator>(state, EkfParams{}, true);
}
BENCHMARK(BM_FollowerStep_SvsfLyapunov)->Arg(1)->Arg(1000)->Arg(10000);
BENCHMARK(BM_FollowerStep_SvsfFeedbackLinearization)->Arg(1);
BENCHMARK(BM_FollowerStep_EkfLyapunov)->Arg(1)->Arg(1000);

// ---------------------------------------------------------- the parts ----

void BM_TrackingError(benchmark::State& state) {
  const std::vector<Sample>& in = samples();
  const Slot slot{1.5, 7 * kPi / 6, 0.2};
  std::size_t k = 0;
  for (auto _ : state) {
    const Sample& s = in[k++ & (kSamples - 1)];
    benchmark::DoNotOptimize(
        trackingError(s.z.state.pose, s.z.state.twist, s.X_WF, slot));
  }
  setPerFollower(state, 1);
}
BENCHMARK(BM_TrackingError);

void BM_LyapunovLaw(benchmark::State& state) {
  const std::vector<Sample>& in = samples();
  const LyapunovParams p;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(lyapunovLaw(in[k++ & (kSamples - 1)].e, p));
  }
  setPerFollower(state, 1);
}
BENCHMARK(BM_LyapunovLaw);

void BM_FeedbackLinearizationLaw(benchmark::State& state) {
  const std::vector<Sample>& in = samples();
  const FeedbackLinearizationParams p;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        feedbackLinearizationLaw(in[k++ & (kSamples - 1)].e, p));
  }
  setPerFollower(state, 1);
}
BENCHMARK(BM_FeedbackLinearizationLaw);

void BM_Saturate(benchmark::State& state) {
  const std::vector<Sample>& in = samples();
  const LyapunovParams lp;
  std::vector<Twist2> cmds;
  for (const Sample& s : in) cmds.push_back(lyapunovLaw(s.e, lp));
  const SaturationParams p;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(saturate(cmds[k++ & (kSamples - 1)], p));
  }
  setPerFollower(state, 1);
}
BENCHMARK(BM_Saturate);

/// Estimator step alone; range(0) = broadcast every n-th tick (1: every
/// tick, i.e. predict + correct; 5: the default 20 Hz link at 100 Hz).
template <class Estimator, class Params>
void estimatorStep(benchmark::State& state, const Params& p) {
  const auto every = static_cast<std::size_t>(state.range(0));
  const std::vector<Sample>& in = samples();
  Estimator est(p);
  std::size_t k = 0;
  for (auto _ : state) {
    const LeaderMeasurement z = stamped(in[k & (kSamples - 1)], k);
    est.step(z.stamp_s, k % every == 0 ? &z : nullptr);
    benchmark::DoNotOptimize(est.state());
    ++k;
  }
  setPerFollower(state, 1);
}
void BM_SvsfStep(benchmark::State& state) {
  estimatorStep<SvsfEstimator>(state, SvsfParams{});
}
void BM_EkfStep(benchmark::State& state) {
  estimatorStep<EkfEstimator>(state, EkfParams{});
}
void BM_RawStep(benchmark::State& state) {
  const auto every = static_cast<std::size_t>(state.range(0));
  const std::vector<Sample>& in = samples();
  RawEstimator est;
  std::size_t k = 0;
  for (auto _ : state) {
    const LeaderMeasurement z = stamped(in[k & (kSamples - 1)], k);
    est.step(z.stamp_s, k % every == 0 ? &z : nullptr);
    benchmark::DoNotOptimize(est.state());
    ++k;
  }
  setPerFollower(state, 1);
}
BENCHMARK(BM_SvsfStep)->Arg(1)->Arg(5)->ArgName("every");
BENCHMARK(BM_EkfStep)->Arg(1)->Arg(5)->ArgName("every");
BENCHMARK(BM_RawStep)->Arg(5)->ArgName("every");

void BM_IntegrateUnicycle(benchmark::State& state) {
  const std::vector<Sample>& in = samples();
  const Twist2 u{0.15, 0.1};
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        integrateUnicycle(in[k++ & (kSamples - 1)].X_WF, u, kControlDt));
  }
  setPerFollower(state, 1);
}
BENCHMARK(BM_IntegrateUnicycle);

// -------------------------------------------------------- avoidance ----

/// One follower tick's avoidance input: a 360-beam scan (1 deg, 0.12-3.5 m,
/// as the LDS-01) of a 3 x 2.2 m room from a pose inside it, three
/// neighbours around it, and the law's command.
struct AvoidanceSample {
  Pose2 X_WF;
  std::vector<Point2> scan_B;
  std::vector<Neighbour> neighbours;
  Twist2 u;
};

const std::vector<AvoidanceSample>& avoidanceSamples() {
  static const std::vector<AvoidanceSample> s = [] {
    constexpr std::size_t n = 64;
    std::vector<AvoidanceSample> out(n);
    Rng rng(2);
    const double x0 = -1.2, x1 = 1.8, y0 = -0.9, y1 = 1.3;  // the room
    for (std::size_t k = 0; k < n; ++k) {
      AvoidanceSample& a = out[k];
      a.X_WF = {rng.uniform(x0 + 0.3, x1 - 0.3),
                rng.uniform(y0 + 0.3, y1 - 0.3), rng.uniform(-kPi, kPi)};
      for (int b = 0; b < 360; ++b) {
        const double phi = b * kPi / 180.0;
        const double dx = std::cos(a.X_WF.theta + phi),
                     dy = std::sin(a.X_WF.theta + phi);
        double t = 1e9;
        if (dx > 0) t = std::min(t, (x1 - a.X_WF.x) / dx);
        if (dx < 0) t = std::min(t, (x0 - a.X_WF.x) / dx);
        if (dy > 0) t = std::min(t, (y1 - a.X_WF.y) / dy);
        if (dy < 0) t = std::min(t, (y0 - a.X_WF.y) / dy);
        if (t < 0.12 || t > 3.5) continue;
        a.scan_B.push_back({t * std::cos(phi), t * std::sin(phi)});
      }
      for (int j = 0; j < 3; ++j) {
        const double ang = rng.uniform(-kPi, kPi), r = rng.uniform(0.4, 1.0);
        a.neighbours.push_back(
            {{a.X_WF.x + r * std::cos(ang), a.X_WF.y + r * std::sin(ang)},
             {rng.normal(0.0, 0.1), rng.normal(0.0, 0.1)},
             0.113});
      }
      a.u = {rng.uniform(0.0, 0.22), rng.uniform(-1.5, 1.5)};
    }
    return out;
  }();
  return s;
}

template <class Filter>
void avoidanceFilter(benchmark::State& state) {
  const std::vector<AvoidanceSample>& in = avoidanceSamples();
  std::vector<ControlInput> inputs(in.size());
  for (std::size_t k = 0; k < in.size(); ++k) {
    ControlInput& c = inputs[k];
    c.dt_s = kControlDt;
    c.pose = in[k].X_WF;
    c.cos_th = std::cos(c.pose.theta);
    c.sin_th = std::sin(c.pose.theta);
    c.slot = {1.5, 7 * kPi / 6, 0.2};
    c.perception.obstacles_B = &in[k].scan_B;
    c.perception.neighbours = &in[k].neighbours;
    c.perception.own_radius_m = 0.113;
    c.perception.centre_x_m = -0.032;
  }
  Filter f;
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ & (in.size() - 1);
    benchmark::DoNotOptimize(f.filter(inputs[i], in[i].u));
  }
  setPerFollower(state, 1);
}
void BM_CbfFilter(benchmark::State& state) {
  avoidanceFilter<CbfFilter>(state);
}
void BM_ApfFilter(benchmark::State& state) {
  avoidanceFilter<ApfFilter>(state);
}
BENCHMARK(BM_CbfFilter);
BENCHMARK(BM_ApfFilter);

}  // namespace

BENCHMARK_MAIN();
