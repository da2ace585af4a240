// Physics-step convergence of whole scenarios: each config is run at every
// physics step given and compared, tick by tick, with its run at the finest
// step (the first of --steps: 0.25 ms by default). Same seed, same
// everything but [scenario] physics_dt_s. Per step it prints one markdown
// table row: the largest position and heading deviation of any robot at any
// control tick, the largest change of a follower's settle time, the
// collision count (and the reference's), the deepest chassis contact and the
// run's real-time factor.
//
//   convergence [--steps S1,S2,...] [--check S [--outcomes-only]]
//               [--set SECTION.KEY=VALUE]... CONFIG.ini...
//
// A step is in seconds, `default` (sim::ScenarioParams' physics_dt_s) or
// `config` (each config's own [scenario] physics_dt_s).
// --check S: exit 1 (after the table) if at step S any config leaves the
// bounds the default step is chosen by: position <= 2 mm, heading <= 5 mrad,
// the same collision count, the same followers settled and each settle time
// within kSettleTolS, the same followers stuck (FollowerResult::stuck_time_s
// > 0). --outcomes-only: only the collision count and which followers
// settle and get stuck (for the scenarios whose trajectories do not converge in
// the step at all: docs/benchmarks.md, "Physics step"). scripts/convergence.sh
// runs the whole study; the ctest label `convergence` runs --check at the
// default step.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/run/run.h"
#include "formsim/sim/simulation.h"

using namespace formsim;

namespace {

constexpr double kPosTolM = 0.002;
/// Stands for "the config's own physics_dt_s" in a step list.
constexpr double kOwnStep = -1.0;
constexpr double kHeadTolRad = 0.005;
/// Settle times may move by this much [s]: the first tick after which the
/// error stays under its threshold moves by whole ticks when the error
/// crosses it at a shallow slope.
constexpr double kSettleTolS = 0.5;

/// Every robot's ground-truth pose at every control tick.
class Recorder final : public sim::Observer {
 public:
  void onTick(const sim::TickView& t) override { poses.push_back(*t.poses); }
  std::vector<std::vector<Pose2>> poses;
};

struct Run {
  std::vector<std::vector<Pose2>> poses;
  sim::Result result;
};

Run runAt(const sim::Scenario& base, double step_s) {
  sim::Scenario sc = base;
  sc.scenario.physics_dt_s = step_s;
  sc.ode.step_s = step_s;
  Recorder rec;
  sim::Simulation s(sc);
  s.addObserver(&rec);
  Run r;
  r.result = s.run();
  r.poses = std::move(rec.poses);
  return r;
}

bool divides(double step_s, double control_rate_hz) {
  const double ratio = 1.0 / control_rate_hz / step_s;
  return ratio >= 1.0 - 1e-9 && std::abs(ratio - std::round(ratio)) < 1e-6;
}

std::string fmtSettle(const std::optional<double>& t) {
  if (!t) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", *t);
  return b;
}

std::vector<double> parseSteps(const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "default") {  // the shipped default step
      out.push_back(sim::ScenarioParams{}.physics_dt_s);
      continue;
    }
    if (item == "config") {  // each config's own step (kOwnStep)
      out.push_back(kOwnStep);
      continue;
    }
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || *end != '\0' || !(v > 0.0))
      throw std::runtime_error("--steps: '" + item +
                               "' is not a step in seconds > 0");
    out.push_back(v);
  }
  if (out.empty()) throw std::runtime_error("--steps: none given");
  return out;
}

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s [--steps S1,S2,...] [--check S] "
               "[--set SECTION.KEY=VALUE]... CONFIG.ini...\n",
               argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> steps{0.00025, 0.0005, 0.001, 0.002, 0.0025, 0.005, 0.01};
  std::optional<double> check;
  bool outcomes_only = false;
  std::vector<std::string> overrides, configs;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if ((a == "--steps" || a == "--check" || a == "--set") && i + 1 < argc) {
        const std::string v = argv[++i];
        if (a == "--steps") steps = parseSteps(v);
        if (a == "--check") check = parseSteps(v).at(0);
        if (a == "--set") overrides.push_back(v);
      } else if (a == "--outcomes-only") {
        outcomes_only = true;
      } else if (!a.empty() && a[0] == '-') {
        return usage(argv[0]);
      } else {
        configs.push_back(a);
      }
    }
    if (configs.empty()) return usage(argv[0]);
    if (check && std::find(steps.begin(), steps.end(), *check) == steps.end())
      throw std::runtime_error("--check: the step is not one of --steps");

    std::printf(
        "| scenario | step [ms] | max position dev [mm] | max heading dev "
        "[mrad] | out of bounds from | settle times [s] | longest stuck [s] "
        "| collisions (ref) | max penetration [mm] | RTF |\n"
        "|---|---:|---:|---:|---|---|---:|---|---:|---:|\n");
    std::vector<std::string> failures;
    for (const std::string& path : configs) {
      const run::RunConfig cfg = run::loadRunConfig(path, overrides, nullptr);
      const sim::Scenario& sc = cfg.scenario;
      const std::string name = sc.scenario.name;
      std::optional<Run> ref;
      // This config's steps: "config" resolved, finest first.
      std::vector<double> own = steps;
      double own_check = check.value_or(0.0);
      for (double& st : own)
        if (st == kOwnStep) st = sc.scenario.physics_dt_s;
      if (own_check == kOwnStep) own_check = sc.scenario.physics_dt_s;
      std::sort(own.begin(), own.end());
      own.erase(std::unique(own.begin(), own.end()), own.end());
      for (double step : own) {
        if (!divides(step, sc.scenario.control_rate_hz)) continue;
        Run r = runAt(sc, step);
        if (!ref) ref = r;
        double dp = 0.0, dh = 0.0;
        // First tick at which some robot left the bounds, and which robot.
        std::optional<std::pair<std::size_t, std::size_t>> left;
        const std::size_t ticks = std::min(r.poses.size(), ref->poses.size());
        for (std::size_t k = 0; k < ticks; ++k)
          for (std::size_t i = 0; i < r.poses[k].size(); ++i) {
            const Pose2& a = r.poses[k][i];
            const Pose2& b = ref->poses[k][i];
            const double e = std::hypot(a.x - b.x, a.y - b.y);
            const double h = std::abs(wrapToPi(a.theta - b.theta));
            dp = std::max(dp, e);
            dh = std::max(dh, h);
            if (!left && (e > kPosTolM || h > kHeadTolRad)) left = {{k, i}};
          }
        std::string apart = "-";
        if (left) {
          char b[64];
          std::snprintf(
              b, sizeof b, "%.2f s, %s",
              static_cast<double>(left->first) / sc.scenario.control_rate_hz,
              left->second == 0 ? "leader"
                                : sc.followers[left->second - 1].name.c_str());
          apart = b;
        }
        std::string settle;
        // Longest stuck time of a follower (error > [metrics] stuck_error_m
        // for > stuck_after_s), and whether the same followers got stuck.
        double stuck = 0.0;
        bool stuck_same = true;
        bool settle_ok = r.poses.size() == ref->poses.size();
        bool settled_same = settle_ok;
        for (std::size_t f = 0; f < r.result.followers.size(); ++f) {
          const auto& t = r.result.followers[f].settle_time_s;
          const auto& t0 = ref->result.followers[f].settle_time_s;
          settle += (f ? " / " : "") + fmtSettle(t);
          const double st = r.result.followers[f].stuck_time_s;
          stuck = std::max(stuck, st);
          if ((st > 0.0) != (ref->result.followers[f].stuck_time_s > 0.0))
            stuck_same = false;
          if (t.has_value() != t0.has_value()) settled_same = false;
          if (t.has_value() != t0.has_value() ||
              (t && std::abs(*t - *t0) > kSettleTolS))
            settle_ok = false;
        }
        const std::size_t n = r.result.collisions, n0 = ref->result.collisions;
        std::printf(
            "| %s | %g | %.3f | %.3f | %s | %s | %.1f | %zu (%zu) | %.2f | "
            "%.0f |\n",
            name.c_str(), step * 1e3, dp * 1e3, dh * 1e3, apart.c_str(),
            settle.empty() ? "-" : settle.c_str(), stuck, n, n0,
            r.result.max_penetration_m * 1e3, r.result.real_time_factor);
        std::fflush(stdout);
        const bool ok = outcomes_only ? n == n0 && settled_same && stuck_same
                                      : dp <= kPosTolM && dh <= kHeadTolRad &&
                                            n == n0 && settle_ok && stuck_same;
        if (check && step == own_check && !ok) {
          char b[256];
          std::snprintf(b, sizeof b,
                        "%s at %g ms: position %.3f mm, heading %.3f mrad, "
                        "collisions %zu vs %zu, settle times %s, %s",
                        name.c_str(), step * 1e3, dp * 1e3, dh * 1e3, n, n0,
                        settled_same ? (settle_ok ? "within bounds" : "moved")
                                     : "a different set settled",
                        stuck_same ? "the same followers stuck"
                                   : "other followers stuck");
          failures.emplace_back(b);
        }
      }
    }
    for (const auto& f : failures)
      std::fprintf(stderr,
                   "out of bounds (2 mm, 5 mrad, same collisions and "
                   "settling): %s\n",
                   f.c_str());
    return failures.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "convergence: %s\n", e.what());
    return 2;
  }
}
