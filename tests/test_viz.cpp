// formsim viz without a window (label gui: it links MRPT's GUI): flags,
// keys, pacing state, trails, and formsim-replay's reading of a run's
// files (slot points rebuilt from the errors, bad files named).
#include <mrpt/gui/keycodes.h>

#include <cmath>
#include <fstream>

#include "formsim/core/error.h"
#include "formsim/run/run.h"
#include "formsim/viz/replay.h"
#include "formsim/viz/viewer.h"
#include "test_util.h"

namespace fs = std::filesystem;
using namespace formsim;
using formsim::test::scratch;

TEST(Viz, ParsesSnapshotRequests) {
  const auto r = viz::parseSnapshot("out/a@b.png@12.5", "--gui-snapshot");
  EXPECT_EQ(r.path, "out/a@b.png");
  EXPECT_DOUBLE_EQ(r.t_s, 12.5);
  for (const char* bad : {"a.png", "@3", "a.png@", "a.png@x", "a.png@-1",
                          "a.png@inf", "a.png@3s"}) {
    try {
      viz::parseSnapshot(bad, "--gui-snapshot");
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("FILE@T"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("--gui-snapshot"),
                std::string::npos);
    }
  }
}

TEST(Viz, KeysMapToActions) {
  using viz::Action;
  EXPECT_EQ(viz::actionOfKey(' '), Action::pause);
  EXPECT_EQ(viz::actionOfKey('q'), Action::quit);
  EXPECT_EQ(viz::actionOfKey(mrpt::gui::MRPTK_ESCAPE), Action::quit);
  EXPECT_EQ(viz::actionOfKey('s'), Action::step);
  EXPECT_EQ(viz::actionOfKey(mrpt::gui::MRPTK_RIGHT), Action::step);
  EXPECT_EQ(viz::actionOfKey(mrpt::gui::MRPTK_LEFT), Action::step_back);
  EXPECT_EQ(viz::actionOfKey('+'), Action::faster);
  EXPECT_EQ(viz::actionOfKey('-'), Action::slower);
  EXPECT_EQ(viz::actionOfKey(mrpt::gui::MRPTK_PAGEDOWN), Action::jump_forward);
  EXPECT_EQ(viz::actionOfKey(mrpt::gui::MRPTK_PAGEUP), Action::jump_back);
  EXPECT_EQ(viz::actionOfKey(mrpt::gui::MRPTK_HOME), Action::to_start);
  EXPECT_EQ(viz::actionOfKey(mrpt::gui::MRPTK_END), Action::to_end);
  EXPECT_EQ(viz::actionOfKey('c'), Action::follow);
  EXPECT_EQ(viz::actionOfKey('t'), Action::top_view);
  EXPECT_EQ(viz::actionOfKey('z'), Action::none);
}

TEST(Viz, SpeedDoublesAndHalvesWithinBounds) {
  viz::Playback p(1.0);
  p.faster();
  EXPECT_DOUBLE_EQ(p.speed(), 2.0);
  for (int i = 0; i < 20; ++i) p.faster();
  EXPECT_DOUBLE_EQ(p.speed(), 1024.0);
  for (int i = 0; i < 40; ++i) p.slower();
  EXPECT_DOUBLE_EQ(p.speed(), 1.0 / 64.0);
  viz::Playback max(0.0);  // as fast as possible
  max.faster();
  EXPECT_DOUBLE_EQ(max.speed(), 0.0);
  max.slower();
  EXPECT_DOUBLE_EQ(max.speed(), 64.0);
  max.setPaused(true);
  EXPECT_TRUE(max.paused());
}

TEST(Viz, TrailsKeepTheRecentPathOnly) {
  viz::Trails tr(10.0, 0.05);
  for (int k = 0; k <= 400; ++k) tr.add(0.1 * k, {Pose2{0.01 * k, 0.0, 0.0}});
  const auto& p = tr.paths()[0];
  ASSERT_FALSE(p.empty());
  EXPECT_GT(p.back().x, 4.0 - 0.05 - 1e-9);  // within one step of the robot
  // Points 0.05 m apart; none older than 10 s (+ a quarter of slack).
  for (std::size_t i = 1; i < p.size(); ++i)
    EXPECT_GE(p[i].x - p[i - 1].x, 0.05 - 1e-6);
  EXPECT_GE(p.front().x, 4.0 - 1.25 * 1.0 - 1e-9);
}

namespace {
const std::string kConfig =
    std::string(FORMSIM_SOURCE_DIR) + "/config/seed_rounded_lyapunov.ini";
void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}
const char* kTraj = "t_s,robot,x_m,y_m,theta_rad,v_mps,w_radps\n";
const char* kMetrics =
    "t_s,robot,leader,x_e_m,y_e_m,error_m,theta_e_rad,separation_m,"
    "bearing_rad,v_mps,w_radps,x_m,y_m,theta_rad,est_valid,est_x_m,"
    "est_y_m,est_theta_rad,est_v_mps,est_w_radps\n";
}  // namespace

TEST(Viz, ReplayRebuildsSlotsFromTheErrors) {
  const auto cfg = run::loadRunConfig(kConfig, {}, nullptr);
  const std::vector<std::string> names{"leader", "fol1", "fol2", "fol3"};
  const fs::path d = scratch("rec");
  fs::create_directories(d);
  std::string traj = kTraj;
  for (const char* t : {"0", "0.1"}) {
    traj += std::string(t) + ",leader,1,2,0,0,0\n";
    traj += std::string(t) + ",fol1,0,0,1.5707963267948966,0,0\n";
    traj += std::string(t) + ",fol2,0,-1,0,0,0\n";
    traj += std::string(t) + ",fol3,0,1,0,0,0\n";
  }
  write(d / "trajectories.csv", traj);
  // fol1 faces +y: its control point is (0, d); e = (1, 0.5) in its frame
  // is (-0.5, 1) in W.
  write(d / "metrics.csv",
        std::string(kMetrics) +
            "0.1,fol1,leader,1,0.5,1.118,0,0,0,0,0,0,0,1.5707963267948966,"
            "1,1.1,2.1,0.1,0,0\n");
  const auto rec = viz::loadRecording(d.string(), cfg.scenario, names);
  ASSERT_EQ(rec.frames.size(), 2u);
  EXPECT_DOUBLE_EQ(rec.frames[1].t_s, 0.1);
  EXPECT_DOUBLE_EQ(rec.frames[1].poses[2].y, -1.0);
  ASSERT_EQ(rec.frames[1].followers.size(), 1u);
  const auto& f = rec.frames[1].followers[0];
  const double off = cfg.scenario.followers[0].slot.offset_m;
  EXPECT_EQ(f.robot, 1u);
  EXPECT_EQ(f.leader, 0u);
  EXPECT_NEAR(f.control_W.x, 0.0, 1e-12);
  EXPECT_NEAR(f.control_W.y, off, 1e-12);
  EXPECT_NEAR(f.slot_W.x, -0.5, 1e-12);
  EXPECT_NEAR(f.slot_W.y, off + 1.0, 1e-12);
  EXPECT_TRUE(f.estimate_valid);
  EXPECT_DOUBLE_EQ(f.estimate_W.x, 1.1);
  EXPECT_FALSE(f.link_known);
  EXPECT_TRUE(rec.scans.empty());  // no run.rawlog
  EXPECT_EQ(viz::frameAt(rec, 0.05), 0u);
  EXPECT_EQ(viz::frameAt(rec, 7.0), 1u);
}

TEST(Viz, ReplayNamesABadFile) {
  const auto cfg = run::loadRunConfig(kConfig, {}, nullptr);
  const std::vector<std::string> names{"leader", "fol1", "fol2", "fol3"};
  const fs::path d = scratch("bad");
  fs::create_directories(d);
  const auto fails = [&](const std::string& needle) {
    try {
      viz::loadRecording(d.string(), cfg.scenario, names);
      ADD_FAILURE() << "no error; expected " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
          << e.what();
    }
  };
  fails("trajectories.csv");  // missing
  write(d / "trajectories.csv", "t_s,robot,x_m\n");
  fails("the column y_m");
  write(d / "trajectories.csv", std::string(kTraj) + "0,leader,1,zz,0,0,0\n");
  fails("trajectories.csv:2");
  write(d / "trajectories.csv", std::string(kTraj) + "0,nobody,1,2,0,0,0\n");
  fails("a robot of the run's config");
  write(d / "trajectories.csv", std::string(kTraj) + "0,leader,1,2,0,0,0\n");
  fails("metrics.csv");  // missing
}
