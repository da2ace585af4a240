// formsim --gui and formsim-replay (label gui): snapshots under a virtual X
// server (xvfb-run), checked pixel by pixel against the run's own
// trajectories; and the failures without a display or with bad flags.
#include <mrpt/img/CImage.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_util.h"

namespace fs = std::filesystem;
using formsim::test::run;
using formsim::test::scratch;

namespace {

const std::string kApp = FORMSIM_APP;
const std::string kReplay = FORMSIM_REPLAY_APP;
const std::string kConfig =
    std::string(FORMSIM_SOURCE_DIR) + "/config/office_wedge.ini";
constexpr double kChassisX = -0.032;  // the Burger's footprint centre [m]

/// argv under a virtual X server with a 24-bit screen. -a takes the first
/// free display from -n on: starting from one of this process's own keeps
/// tests run in parallel (ctest -j) from racing for the same number.
std::vector<std::string> underX(std::vector<std::string> argv) {
  const std::string first = std::to_string(100 + getpid() % 5000);
  argv.insert(argv.begin(),
              {"xvfb-run", "-a", "-n", first, "-s", "-screen 0 1280x1024x24"});
  return argv;
}

/// The office wedge for 6 s (navigation check off: it cannot finish).
std::vector<std::string> liveArgs(const fs::path& out) {
  return {kApp,
          kConfig,
          "--out",
          out.string(),
          "-q",
          "--set",
          "scenario.duration_s=6",
          "--set",
          "checks.navigation=false"};
}

struct Rgb {
  int r, g, b;
};
int dist2(const Rgb& a, const Rgb& b) {
  return (a.r - b.r) * (a.r - b.r) + (a.g - b.g) * (a.g - b.g) +
         (a.b - b.b) * (a.b - b.b);
}
Rgb pixel(const mrpt::img::CImage& im, int x, int y) {
  const auto* p = im.ptr<std::uint8_t>(x, y);  // BGR
  return {p[2], p[1], p[0]};
}

/// Poses at t_s from trajectories.csv, by robot name.
std::map<std::string, std::array<double, 3>> posesAt(const fs::path& csv,
                                                     double t_s) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::array<double, 3>> out;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> c;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    if (c.size() < 5 || std::abs(std::stod(c[0]) - t_s) > 1e-9) continue;
    out[c[1]] = {std::stod(c[2]), std::stod(c[3]), std::stod(c[4])};
  }
  return out;
}

/// The snapshot is not blank, and each robot's footprint centre, projected
/// with the camera in FILE.json from its pose in trajectories.csv, shows
/// that robot's colour (the nearest of every robot's, the floor's and the
/// walls' colours).
void checkSnapshot(const fs::path& png, const fs::path& trajectories,
                   double t_s) {
  mrpt::img::CImage im;
  ASSERT_TRUE(im.loadFromFile(png.string())) << png;
  std::ifstream js(png.string() + ".json");
  ASSERT_TRUE(js) << png << ".json";
  const auto cam = nlohmann::json::parse(js);
  const int W = cam["width_px"], H = cam["height_px"];
  ASSERT_EQ(static_cast<int>(im.getWidth()), W);
  ASSERT_EQ(static_cast<int>(im.getHeight()), H);
  EXPECT_NEAR(cam["t_s"].get<double>(), t_s, 1e-9);
  // Not blank: many pixels differ from the floor colour, several colours.
  const Rgb floor{247, 247, 245};
  std::size_t off_floor = 0;
  std::map<int, int> colours;
  for (int y = 0; y < H; y += 2)
    for (int x = 0; x < W; x += 2) {
      const Rgb p = pixel(im, x, y);
      off_floor += dist2(p, floor) > 300;
      ++colours[(p.r / 32) * 64 + (p.g / 32) * 8 + p.b / 32];
    }
  EXPECT_GT(off_floor, static_cast<std::size_t>(W * H / 4 / 50));
  EXPECT_GE(colours.size(), 6u);

  const std::map<std::string, Rgb> robot{{"leader", {0, 0, 0}},
                                         {"f1", {0xd6, 0x27, 0x28}},
                                         {"f2", {0x2c, 0xa0, 0x2c}},
                                         {"f3", {0x1f, 0x77, 0xb4}}};
  std::vector<std::pair<std::string, Rgb>> refs(robot.begin(), robot.end());
  refs.push_back({"floor", floor});
  refs.push_back({"wall", {72, 80, 96}});
  refs.push_back({"white", {255, 255, 255}});
  const double cx = cam["centre_x_m"], cy = cam["centre_y_m"],
               s = cam["px_per_m"];
  const auto poses = posesAt(trajectories, t_s);
  ASSERT_EQ(poses.size(), robot.size());
  for (const auto& [name, X] : poses) {
    const double x = X[0] + kChassisX * std::cos(X[2]);
    const double y = X[1] + kChassisX * std::sin(X[2]);
    const double px = 0.5 * W + (x - cx) * s, py = 0.5 * H - (y - cy) * s;
    ASSERT_TRUE(px >= 0 && px < W && py >= 0 && py < H) << name;
    // A point of the top face clear of the white heading arrow: 0.045 m
    // behind the footprint centre and 0.06 m to the robot's right (the
    // footprint is 0.138 x 0.178 m); image rows grow downwards.
    const double bx = -0.045, by = -0.06;
    const double qx = px + s * (bx * std::cos(X[2]) - by * std::sin(X[2])),
                 qy = py - s * (bx * std::sin(X[2]) + by * std::cos(X[2]));
    const Rgb p = pixel(im, static_cast<int>(qx), static_cast<int>(qy));
    std::string nearest;
    int best = 1 << 30;
    for (const auto& [ref, c] : refs)
      if (dist2(p, c) < best) {
        best = dist2(p, c);
        nearest = ref;
      }
    EXPECT_EQ(nearest, name) << "at pixel (" << qx << ", " << qy << "): ("
                             << p.r << ", " << p.g << ", " << p.b << ")";
  }
}

}  // namespace

TEST(Gui, LiveSnapshotShowsTheRobotsWhereTheyAre) {
  ASSERT_TRUE(formsim::test::onPath("xvfb-run"))
      << "xvfb-run missing: scripts/install-deps.sh installs it";
  const fs::path out = scratch("live");
  auto argv = liveArgs(out);
  argv.insert(argv.end(),
              {"--gui-snapshot", (out / "snap.png").string() + "@5"});
  const auto r = run(underX(argv), "live");
  ASSERT_EQ(r.code, 0) << r.err;
  checkSnapshot(out / "snap.png", out / "trajectories.csv", 5.0);
  // The window only observes: the run's files are a headless run's bytes.
  const fs::path headless = scratch("live_headless");
  ASSERT_EQ(run(liveArgs(headless), "live_headless").code, 0);
  for (const char* f : {"metrics.csv", "trajectories.csv", "run.rawlog"})
    EXPECT_EQ(formsim::test::slurp(out / f), formsim::test::slurp(headless / f))
        << f;
}

TEST(Gui, ReplayDrawsWhatTheLiveViewDrew) {
  const fs::path out = scratch("replay");
  auto argv = liveArgs(out);
  const fs::path live_png = scratch("replay_live.png");
  argv.insert(argv.end(), {"--gui-snapshot", live_png.string() + "@4"});
  ASSERT_EQ(run(underX(argv), "replay_run").code, 0);
  const fs::path png = scratch("replay.png");
  const auto r = run(underX({kReplay, out.string(), "--config", kConfig,
                             "--gui-snapshot", png.string() + "@4"}),
                     "replay");
  ASSERT_EQ(r.code, 0) << r.err;
  checkSnapshot(png, out / "trajectories.csv", 4.0);
  // Above the text panel the two pictures agree but for rounding (the
  // files keep 9 significant digits).
  mrpt::img::CImage a, b;
  ASSERT_TRUE(a.loadFromFile(live_png.string()));
  ASSERT_TRUE(b.loadFromFile(png.string()));
  std::size_t differ = 0, n = 0;
  for (unsigned y = 0; y < a.getHeight() / 2; ++y)
    for (unsigned x = 0; x < a.getWidth(); ++x, ++n)
      differ += dist2(pixel(a, x, y), pixel(b, x, y)) > 300;
  EXPECT_LT(differ, n / 100) << differ << " of " << n << " pixels differ";
}

TEST(Gui, ReplayFindsTheConfigFromSummary) {
  // summary.json names the config as given to formsim (here absolute).
  const fs::path out = scratch("replay_cfg");
  ASSERT_EQ(run(liveArgs(out), "replay_cfg_run").code, 0);
  const fs::path png = scratch("replay_cfg.png");
  const auto r = run(
      underX({kReplay, out.string(), "--gui-snapshot", png.string() + "@6"}),
      "replay_cfg");
  ASSERT_EQ(r.code, 0) << r.err;
  checkSnapshot(png, out / "trajectories.csv", 6.0);
}

TEST(Gui, NoDisplayFailsClearly) {
  unsetenv("DISPLAY");
  const fs::path out = scratch("nodisplay");
  auto argv = liveArgs(out);
  argv.push_back("--gui");
  const auto r = run(argv, "nodisplay");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--gui: no X display: DISPLAY is not set"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(out));  // nothing written
  const auto rr = run({kReplay, out.string()}, "nodisplay_replay");
  EXPECT_EQ(rr.code, 2) << rr.err;
  // A DISPLAY that names no server.
  setenv("DISPLAY", ":987", 1);
  const auto r2 = run(argv, "baddisplay");
  EXPECT_EQ(r2.code, 2);
  EXPECT_NE(r2.err.find("cannot open the X display DISPLAY=:987"),
            std::string::npos)
      << r2.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Gui, BadFlagsAreInputErrors) {
  const fs::path out = scratch("badflags");
  const auto with = [&](std::vector<std::string> extra) {
    auto argv = liveArgs(out);
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run(underX(argv), "badflags");
  };
  struct Case {
    std::vector<std::string> extra;
    std::string message;
  };
  for (const Case& c : std::vector<Case>{
           {{"--gui-snapshot", "snap.png"}, "FILE@T"},
           {{"--gui-snapshot", "snap.png@-1"}, "FILE@T"},
           {{"--gui-snapshot", "snap.png@abc"}, "FILE@T"},
           {{"--gui", "--speed", "-2"}, "a finite speed >= 0"},
           {{"--speed", "2"}, "--speed only with --gui"},
           {{"--gui-snapshot", "snap.png@60"}, "at most [scenario] duration_s"},
       }) {
    const auto r = with(c.extra);
    EXPECT_EQ(r.code, 2) << c.extra.back() << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.extra.back();
  }
}

TEST(Gui, SigintClosesTheWindowAsAHeadlessRunEnds) {
  // The run finishes at once (--speed 0); the window then waits for q. A
  // SIGINT (coreutils timeout sends it at 8 s, and kills 15 s later) must
  // end formsim, not leave the window up: 0 if the run had finished (the
  // summary then says not interrupted), 130 if the signal came during it
  // (a loaded machine: the summary then says interrupted).
  ASSERT_TRUE(formsim::test::onPath("xvfb-run"));
  const fs::path out = scratch("gui_sigint");
  auto argv = liveArgs(out);
  argv.insert(argv.begin(),
              {"timeout", "--preserve-status", "-s", "INT", "-k", "15", "8"});
  argv.insert(argv.end(),
              {"--gui", "--speed", "0", "--set", "scenario.duration_s=1"});
  const auto r = run(underX(argv), "gui_sigint");
  ASSERT_TRUE(r.code == 0 || r.code == 130) << r.code << " " << r.err;
  const auto j =
      nlohmann::json::parse(formsim::test::slurp(out / "summary.json"));
  EXPECT_EQ(j.at("interrupted"), r.code == 130);
}
