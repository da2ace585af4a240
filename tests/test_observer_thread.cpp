// The outputs' observer thread: every tick replayed, in order, with its
// data; a writer's exception comes back to the simulation thread; and the
// app's --profile line (the start-up phases) with outputs that stay the
// same bytes run to run.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "../libs/run/src/observer_thread.h"
#include "test_util.h"

namespace fs = std::filesystem;
using formsim::run::detail::ObserverThread;
namespace sim = formsim::sim;

namespace {

/// Records what it sees of each tick.
struct Recorder final : sim::Observer {
  std::vector<double> t, x, scan_range;
  std::vector<bool> had_scans;
  std::size_t throw_at = std::size_t(-1);
  void onTick(const sim::TickView& v) override {
    if (t.size() == throw_at) throw std::runtime_error("disk full");
    t.push_back(v.t_s);
    x.push_back(v.poses ? (*v.poses)[0].x : -1.0);
    had_scans.push_back(v.scans != nullptr);
    scan_range.push_back(
        v.scans && !v.scans->empty() ? (*v.scans)[0].ranges.at(0) : -1.0f);
  }
};

/// Feeds `n` ticks (a scan on every 7th) to `o`, each view pointing at
/// buffers that change right after the call, as the simulation's do.
void feed(sim::Observer& o, std::size_t n) {
  std::vector<formsim::Pose2> poses(1);
  std::vector<formsim::sensors::LaserScan> scans;
  for (std::size_t k = 0; k < n; ++k) {
    poses[0].x = double(k);
    scans.clear();
    if (k % 7 == 0) {
      scans.emplace_back();
      scans.back().ranges = {float(k) + 0.5f};
    }
    sim::TickView v;
    v.t_s = 0.01 * double(k);
    v.poses = &poses;
    v.scans = k % 3 == 0 ? nullptr : &scans;
    o.onTick(v);
    poses[0].x = -7.0;  // the next tick overwrites the buffers
  }
}

TEST(ObserverThread, EveryTickInOrderWithItsOwnData) {
  Recorder a, b;
  const std::size_t n =
      5 * ObserverThread::kBatchTicks * ObserverThread::kMaxBatches +
      13;  // back-pressure, and a partial last batch
  {
    ObserverThread th({&a, &b});
    feed(th, n);
    th.drain();
  }
  ASSERT_EQ(a.t.size(), n);
  EXPECT_EQ(a.t, b.t);
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_DOUBLE_EQ(a.t[k], 0.01 * double(k)) << k;
    ASSERT_DOUBLE_EQ(a.x[k], double(k)) << k;
    ASSERT_EQ(a.had_scans[k], k % 3 != 0) << k;
    const float want = k % 3 != 0 && k % 7 == 0 ? float(k) + 0.5f : -1.0f;
    ASSERT_EQ(a.scan_range[k], want) << k;
  }
}

TEST(ObserverThread, AWritersErrorReachesTheSimulationThread) {
  Recorder a;
  a.throw_at = 100;
  ObserverThread th({&a});
  // Thrown by a later onTick (it leaves the simulation loop) or by drain().
  EXPECT_THROW(
      {
        feed(th, 100000);
        th.drain();
      },
      std::runtime_error);
  EXPECT_EQ(a.t.size(), 100u);
}

TEST(ObserverThread, DestroyedWithoutDrainStops) {
  Recorder a;
  {
    ObserverThread th({&a});
    feed(th, 1000);
  }
  EXPECT_LE(a.t.size(), 1000u);
}

TEST(Profile, GivesThePlotsCpuFigureByFigure) {
  const std::string app = FORMSIM_APP;
  const std::string cfg =
      std::string(FORMSIM_SOURCE_DIR) + "/config/seed_rounded_lyapunov.ini";
  const fs::path dir = formsim::test::scratch("profile_plots");
  const auto r = formsim::test::run({app, cfg, "--quiet", "--out", dir.string(),
                                     "--set", "scenario.duration_s=4", "--set",
                                     "plots.formats=png pdf svg", "--profile"},
                                    "profile_plots");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto at = r.err.find("formsim: profile [ms]: plots' CPU ");
  ASSERT_NE(at, std::string::npos) << r.err;
  const std::string line = r.err.substr(at, r.err.find('\n', at) - at);
  for (const char* name :
       {"trajectories.pdf", "trajectories.svg", "trajectories.png",
        "tracking_errors.pdf", "linear_velocity.png", "angular_velocity.svg",
        "overview.png", "formation.gif frames"})
    EXPECT_NE(line.find(std::string(name) + " "), std::string::npos)
        << name << " in " << line;
}

TEST(Profile, PrintsTheStartUpPhasesAndTheOutputsStayTheSame) {
  const std::string app = FORMSIM_APP;
  const std::string cfg =
      std::string(FORMSIM_SOURCE_DIR) + "/config/seed_rounded_lyapunov.ini";
  std::vector<fs::path> dirs;
  for (int i = 0; i < 2; ++i) {
    dirs.push_back(formsim::test::scratch("profile_" + std::to_string(i)));
    std::vector<std::string> argv{app,
                                  cfg,
                                  "--quiet",
                                  "--out",
                                  dirs.back().string(),
                                  "--set",
                                  "scenario.duration_s=4",
                                  "--set",
                                  "output.plots=false"};
    if (i == 0) argv.push_back("--profile");
    const auto r = formsim::test::run(argv, "profile_" + std::to_string(i));
    ASSERT_EQ(r.code, 0) << r.err;
    if (i == 0) {
      EXPECT_NE(r.err.find("formsim: profile [ms]: start-up "),
                std::string::npos)
          << r.err;
      EXPECT_NE(r.err.find("before main"), std::string::npos);
      EXPECT_NE(r.err.find("first tick"), std::string::npos);
      EXPECT_NE(r.err.find("rawlog"), std::string::npos);
    } else {
      EXPECT_EQ(r.err.find("profile"), std::string::npos) << r.err;
    }
  }
  for (const char* f :
       {"metrics.csv", "trajectories.csv", "run.rawlog", "leader.rawlog",
        "run.simplemap", "map.gridmap.gz", "map.bt", "run.3Dscene"})
    EXPECT_EQ(formsim::test::slurp(dirs[0] / f),
              formsim::test::slurp(dirs[1] / f))
        << f;
}

}  // namespace
