// Swarm benchmark: how fast the whole simulation runs with N followers.
//
//   bench_swarm                  runs N = 1000 and N = 10000, each in its
//                                own child process (clean peak RSS)
//   bench_swarm N [SIM_SECONDS [ESTIMATOR]]
//                                runs one swarm in this process (ESTIMATOR:
//                                svsf (default), ekf or raw)
//   bench_swarm --ode            the same swarm as ODE Burgers (lean model,
//                                the default physics step, no walls): 10,
//                                100 and 1000 followers, each in its own
//                                child process
//   bench_swarm --ode N [SIM_SECONDS [MODEL]]
//                                one ODE swarm in this process (MODEL: lean
//                                (default) or hinged)
//
// The scenario is built in code: kinematic backend, 100 Hz control, 10 ms
// physics step, a noise-free ground-truth link at 20 Hz (the default
// broadcast rate; followers on ground truth too) or
// the rate given, the leader on the "rounded"
// stadium loop (scaled to the formation's width), every follower with the
// SVSF estimator and the saturated Lyapunov law. The followers stand in a grid
// of columns behind the leader: row 0 follows the leader (behind, spread
// sideways), row r of a column follows row r - 1 of the same column, 0.6 m
// behind it (a tree of chains). Every follower starts exactly on its slot, at
// rest.
//
// Targets: 10000 robots at >= 10x real time on one core, peak RSS <= 200 MB
// (kinematic); 100 lean ODE Burgers at >= 20x, 1000 at >= 1x (--ode).
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "formsim/formation/slot.h"
#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"

namespace {

using namespace formsim;

constexpr double kControlRateHz = 100.0;
/// Default work per run: about 1e7 follower-ticks (a few seconds).
constexpr double kFollowerTicksPerRun = 1e7;

/// Peak resident set size of this process [MB], from VmHWM (kB).
double peakRssMb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmHWM:", 0) == 0)
      return std::strtod(line.c_str() + 6, nullptr) / 1024.0;
  }
  return -1.0;
}

sim::Scenario makeSwarm(std::size_t n_followers, double duration_s,
                        const std::string& estimator, double link_hz,
                        const std::string& ode_model = "") {
  sim::Scenario sc;
  sc.source = "bench_swarm";
  sc.scenario.name = "swarm" + std::to_string(n_followers);
  sc.scenario.duration_s = duration_s;
  sc.scenario.seed = 1;
  sc.scenario.backend = "kinematic";
  sc.scenario.control_rate_hz = kControlRateHz;
  sc.scenario.physics_dt_s = 0.01;
  if (!ode_model.empty()) {
    // The default physics step (the kinematic backend takes any).
    sc.scenario.backend = "ode";
    sc.scenario.physics_dt_s = sim::ScenarioParams{}.physics_dt_s;
    sc.ode.step_s = sc.scenario.physics_dt_s;
    sc.burger.model = ode_model;
  }
  sc.link.rate_hz = link_hz;
  // Ground truth on both sides of the link, as when these figures were
  // first taken: the benchmark measures the formation pipeline, not the
  // wheel odometry (the default since issue 5, which adds its update for
  // every robot).
  sc.link.state_source = "ground_truth";
  sc.leader.start = {0.0, 0.0, 0.0};

  const auto columns = static_cast<std::size_t>(
      std::ceil(std::sqrt(static_cast<double>(n_followers))));
  const double spacing_m = 0.6;
  // The stadium loop, sized so that the formation can follow it within the
  // Burger's 0.22 m/s: half-circles of radius twice the formation's
  // half-width (the outer column then needs 1.5 x 0.12 = 0.18 m/s), short
  // straights (5 s) so that even a short run spends most of its time
  // turning (a straight-only run would flatter the timings: no trigonometry
  // in the arc integration while w = 0).
  sc.leader.trajectory.driver = "rounded";
  sc.leader.trajectory.v_mps = 0.12;
  sc.leader.trajectory.turn_radius_m =
      std::max(2.5, static_cast<double>(columns) * spacing_m);
  sc.leader.trajectory.straight_m = 0.6;
  std::vector<Pose2> start(n_followers);
  sc.scenario.followers.clear();
  sc.followers.reserve(n_followers);
  for (std::size_t i = 0; i < n_followers; ++i) {
    const std::size_t row = i / columns, col = i % columns;
    sim::FollowerParams f;
    f.name = "f" + std::to_string(i);
    f.controller = "lyapunov";
    f.estimator = estimator;
    f.pose_source = "ground_truth";
    f.slot.offset_m = 0.2;
    Pose2 X_WL;
    if (row == 0) {
      // Row 0: 0.6 m behind the leader, columns centred on its track.
      const double lateral =
          (static_cast<double>(col) - 0.5 * static_cast<double>(columns - 1)) *
          spacing_m;
      f.leader = sim::kLeaderName;
      f.slot.separation_m = std::hypot(spacing_m, lateral);
      f.slot.bearing_rad = std::atan2(lateral, -spacing_m);
      X_WL = sc.leader.start;
    } else {
      const std::size_t ahead = i - columns;
      f.leader = sc.followers[ahead].name;
      f.slot.separation_m = spacing_m;
      f.slot.bearing_rad = kPi;
      X_WL = start[ahead];
    }
    // On the slot: the offset point on the desired point, same heading.
    const Point2 c = formation::desiredPoint_W(X_WL, f.slot);
    start[i] = {c.x - f.slot.offset_m * std::cos(X_WL.theta),
                c.y - f.slot.offset_m * std::sin(X_WL.theta), X_WL.theta};
    f.start = start[i];
    sc.scenario.followers.push_back(f.name);
    sc.followers.push_back(std::move(f));
  }
  return sc;
}

int runOne(std::size_t n, double duration_s,
           const std::string& estimator = "svsf",
           double link_hz = sim::LinkParams{}.rate_hz,
           const std::string& ode_model = "") {
  const auto t0 = std::chrono::steady_clock::now();
  const sim::Scenario sc =
      makeSwarm(n, duration_s, estimator, link_hz, ode_model);
  sim::Simulation simulation(sc);
  const double build_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  const sim::Result r = simulation.run();

  double mean_final = 0.0, max_final = 0.0, mean_rms = 0.0;
  for (const auto& f : r.followers) {
    mean_final += f.final_error_m;
    mean_rms += f.rms_error_m;
    max_final = std::max(max_final, f.final_error_m);
  }
  mean_final /= static_cast<double>(r.followers.size());
  mean_rms /= static_cast<double>(r.followers.size());
  const double ns_per_follower_tick =
      r.wall_time_s * 1e9 /
      (static_cast<double>(n) * static_cast<double>(r.ticks));

  if (!ode_model.empty()) {
    const double steps = r.sim_time_s / sc.scenario.physics_dt_s;
    std::printf(
        "ode %-6s step %.2f ms  robots %5zu  sim %6.1f s  wall %7.3f s  "
        "real-time x%7.2f  %8.2f us/physics step  %6.3f us/robot-step  "
        "peak RSS %6.1f MB  collisions %zu  in ODE %5.1f %%  (build %.3f s; "
        "final error mean %.4f m, max %.4f m)\n",
        ode_model.c_str(), sc.scenario.physics_dt_s * 1e3, n + 1, r.sim_time_s,
        r.wall_time_s, r.real_time_factor, r.wall_time_s * 1e6 / steps,
        r.wall_time_s * 1e6 / steps / static_cast<double>(n + 1), peakRssMb(),
        r.collisions, 100.0 * r.solver_share, build_s, mean_final, max_final);
    std::fflush(stdout);
    return 0;
  }
  std::printf(
      "%s link %3.0f Hz  robots %6zu  sim %7.2f s  wall %6.3f s  "
      "real-time x%7.2f  "
      "%6.1f ns/follower-tick  peak RSS %6.1f MB  (build %.3f s; "
      "final error mean %.4f m, max %.4f m; RMS mean %.4f m)\n",
      estimator.c_str(), link_hz, n + 1, r.sim_time_s, r.wall_time_s,
      r.real_time_factor, ns_per_follower_tick, peakRssMb(), build_s,
      mean_final, max_final, mean_rms);
  std::fflush(stdout);
  return 0;
}

double defaultDuration(std::size_t n) {
  const double d =
      kFollowerTicksPerRun / (static_cast<double>(n) * kControlRateHz);
  return std::clamp(std::round(d), 1.0, 600.0);
}

/// Runs f in a child process (its own peak RSS); false if it failed.
template <class F>
bool inChild(F f) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    return false;
  }
  if (pid == 0) _exit(f());
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

/// ODE swarms: about 2e6 robot-steps of physics per run, at least 2 s.
double odeDuration(std::size_t n) {
  const double step = sim::ScenarioParams{}.physics_dt_s;
  return std::clamp(std::round(2e6 * step / static_cast<double>(n + 1)), 2.0,
                    60.0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--ode") {
    if (argc > 2) {
      const long n = std::strtol(argv[2], nullptr, 10);
      const double d = argc > 3 ? std::strtod(argv[3], nullptr)
                                : odeDuration(static_cast<std::size_t>(n));
      const std::string model = argc > 4 ? argv[4] : "lean";
      if (n < 1 || !(d > 0.0) || (model != "lean" && model != "hinged")) {
        std::fprintf(stderr,
                     "usage: %s --ode [N_FOLLOWERS [SIM_SECONDS [lean|"
                     "hinged]]]\n",
                     argv[0]);
        return 2;
      }
      return runOne(static_cast<std::size_t>(n), d, "svsf",
                    sim::LinkParams{}.rate_hz, model);
    }
    bool ok = true;
    for (std::size_t n : {9, 99, 999})
      ok = inChild([n] {
             return runOne(n, odeDuration(n), "svsf", sim::LinkParams{}.rate_hz,
                           "lean");
           }) &&
           ok;
    return ok ? 0 : 1;
  }
  if (argc > 1) {
    const long n = std::strtol(argv[1], nullptr, 10);
    if (n < 1) {
      std::fprintf(stderr,
                   "usage: %s [N_FOLLOWERS [SIM_SECONDS [ESTIMATOR "
                   "[LINK_HZ]]]]\n",
                   argv[0]);
      return 2;
    }
    const auto nf = static_cast<std::size_t>(n);
    const double d =
        argc > 2 ? std::strtod(argv[2], nullptr) : defaultDuration(nf);
    if (!(d > 0.0)) {
      std::fprintf(stderr, "SIM_SECONDS must be > 0\n");
      return 2;
    }
    return runOne(
        nf, d, argc > 3 ? argv[3] : "svsf",
        argc > 4 ? std::strtod(argv[4], nullptr) : sim::LinkParams{}.rate_hz);
  }
  // Default: each case in its own process so that VmHWM is its own peak;
  // the shipped default broadcast rate (20 Hz), then a message every tick.
  int status_all = 0;
  const std::pair<std::size_t, double> cases[] = {
      {1000, 20.0}, {10000, 20.0}, {10000, 100.0}};
  for (const auto& [n, link_hz] : cases)
    if (!inChild([n = n, link_hz = link_hz] {
          return runOne(n, defaultDuration(n), "svsf", link_hz);
        }))
      status_all = 1;
  return status_all;
}
