// The run's rawlog: read back with MRPT's CRawlog (counts, labels, types,
// timestamps) and, when installed, MRPT's own rawlog-edit --info.
#include <gtest/gtest.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationIMU.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/obs/CRawlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "formsim/core/process.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {
fs::path runScenario(const std::string& tag, const std::string& extra) {
  const fs::path out = formsim::test::scratch("rawlog_" + tag);
  std::vector<std::string> argv{
      FORMSIM_APP,
      std::string(FORMSIM_SOURCE_DIR) + "/config/seed_rounded_lyapunov.ini",
      "--quiet",
      "--set",
      "scenario.duration_s=10",
      "--set",
      "output.plots=false",
      "--out",
      out.string()};
  if (!extra.empty()) argv.insert(argv.end(), {"--set", extra});
  const auto r = formsim::test::run(argv, "app_" + tag);
  EXPECT_EQ(r.code, 0) << r.err;
  return out;
}
}  // namespace

TEST(Rawlog, ReadsBackWithCRawlog) {
  const fs::path out = runScenario("read", "");
  mrpt::obs::CRawlog log;
  ASSERT_TRUE(log.loadFromRawLogFile((out / "run.rawlog").string()));
  std::map<std::string, int> count;
  double last = 0.0;
  std::size_t scans_with_hits = 0;
  for (std::size_t i = 0; i < log.size(); ++i) {
    ASSERT_EQ(log.getType(i), mrpt::obs::CRawlog::etObservation);
    const auto obs = log.getAsObservation(i);
    ++count[obs->sensorLabel];
    const double t = mrpt::Clock::toDouble(obs->timestamp);
    EXPECT_GE(t, last);  // time-ordered stream
    last = t;
    if (obs->sensorLabel.find("_laser") != std::string::npos) {
      auto scan =
          std::dynamic_pointer_cast<mrpt::obs::CObservation2DRangeScan>(obs);
      ASSERT_TRUE(scan);
      EXPECT_EQ(scan->getScanSize(), 360u);
      for (std::size_t k = 0; k < scan->getScanSize(); ++k)
        if (scan->getScanRangeValidity(k)) {
          ++scans_with_hits;  // the followers, seen by the leader
          break;
        }
    } else if (obs->sensorLabel.find("_odom") != std::string::npos) {
      EXPECT_TRUE(
          std::dynamic_pointer_cast<mrpt::obs::CObservationOdometry>(obs));
    } else if (obs->sensorLabel.find("_imu") != std::string::npos) {
      EXPECT_TRUE(std::dynamic_pointer_cast<mrpt::obs::CObservationIMU>(obs));
    } else {
      EXPECT_TRUE(
          std::dynamic_pointer_cast<mrpt::obs::CObservationRobotPose>(obs));
    }
  }
  // 10 s: 10 Hz odometry and ground truth (both ends: 101), 5 Hz scans.
  for (const char* r : {"leader", "fol1", "fol2", "fol3"}) {
    EXPECT_EQ(count[std::string(r) + "_odom"], 101) << r;
    EXPECT_EQ(count[std::string(r) + "_gt"], 101) << r;
  }
  EXPECT_EQ(count["leader_laser"], 51);
  for (const char* r : {"leader", "fol1", "fol2", "fol3"})
    EXPECT_EQ(count[std::string(r) + "_imu"], 101) << r;
  EXPECT_EQ(count.size(), 13u);
  EXPECT_GT(scans_with_hits, 10u);
  const auto first = log.getAsObservation(0);
  EXPECT_DOUBLE_EQ(mrpt::Clock::toDouble(first->timestamp), 946684800.0);
}

TEST(Rawlog, OpensInRawlogEdit) {
  if (!formsim::test::onPath("rawlog-edit"))
    GTEST_SKIP() << "rawlog-edit (mrpt-apps) not installed";
  const fs::path out = runScenario("edit", "");
  const auto r = formsim::test::run(
      {"rawlog-edit", "--info", "-i", (out / "run.rawlog").string()}, "info");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string info = r.out + r.err;
  EXPECT_NE(info.find("Observations format               : Yes"),
            std::string::npos)
      << info;
  EXPECT_NE(info.find("leader_laser"), std::string::npos) << info;
}

TEST(Rawlog, CanBeSwitchedOff) {
  const fs::path out = runScenario("off", "output.rawlog=false");
  EXPECT_FALSE(fs::exists(out / "run.rawlog"));
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}

// ------------------------------------------------- per-robot rawlogs --

namespace {
/// Sum of the odometry increments of `label` in a rawlog read with CRawlog,
/// and the labels it holds.
double odometryDistance(const fs::path& rawlog, const std::string& label,
                        std::map<std::string, int>& labels) {
  mrpt::obs::CRawlog log;
  EXPECT_TRUE(log.loadFromRawLogFile(rawlog.string())) << rawlog;
  double dist = 0.0;
  bool have = false;
  mrpt::poses::CPose2D prev;
  for (std::size_t i = 0; i < log.size(); ++i) {
    const auto obs = log.getAsObservation(i);
    ++labels[obs->sensorLabel];
    if (obs->sensorLabel != label) continue;
    const auto o =
        std::dynamic_pointer_cast<mrpt::obs::CObservationOdometry>(obs);
    if (!o) continue;
    if (have) dist += (o->odometry - prev).norm();
    prev = o->odometry;
    have = true;
  }
  return dist;
}
}  // namespace

TEST(Rawlog, EachRobotHasItsOwnRawlogWhoseOdometryAddsUpToItsPath) {
  const fs::path out = runScenario("per_robot", "");
  const auto summary = formsim::test::slurp(out / "summary.json");
  // The leader's ground-truth path length, from summary.json.
  const auto at = summary.find("\"path_length_m\":");
  ASSERT_NE(at, std::string::npos);
  const double path = std::stod(summary.substr(at + 16));
  ASSERT_GT(path, 1.0);
  for (const char* r : {"leader", "fol1", "fol2", "fol3"}) {
    const fs::path f = out / (std::string(r) + ".rawlog");
    ASSERT_TRUE(fs::exists(f)) << f;
    std::map<std::string, int> labels;
    const double d = odometryDistance(f, std::string(r) + "_odom", labels);
    // Only this robot's entries: 10 s at 10 Hz (both ends), scans if it
    // carries the laser (the leader).
    EXPECT_EQ(labels[std::string(r) + "_odom"], 101) << r;
    EXPECT_EQ(labels[std::string(r) + "_gt"], 101) << r;
    EXPECT_EQ(labels[std::string(r) + "_imu"], 101) << r;
    const bool laser = std::string(r) == "leader";
    EXPECT_EQ(labels.size(), laser ? 4u : 3u) << r;
    if (laser) {
      EXPECT_EQ(labels["leader_laser"], 51);
      // The distance its odometry implies is the distance it drove (the
      // odometry's noise and the 10 Hz chords of a 2.5 m radius are well
      // inside 1 %).
      EXPECT_NEAR(d, path, 0.01 * path)
          << "odometry " << d << " m, path " << path << " m";
    }
    EXPECT_GT(d, 0.5) << r;
  }
}

namespace {
/// icp-slam with dir/icp.ini on `rawlog`, in `dir` (its icp-slam_out/),
/// its streams into dir/icp.stdout and icp.stderr.
formsim::ProcessResult runIcpSlam(const fs::path& dir, const fs::path& rawlog) {
  formsim::ProcessOptions opt;
  opt.cwd = dir.string();
  opt.stdout_file = (dir / "icp.stdout").string();
  opt.stderr_file = (dir / "icp.stderr").string();
  return formsim::runProcess(
      {"icp-slam", (dir / "icp.ini").string(), rawlog.string()}, opt);
}
}  // namespace

TEST(Rawlog, IcpSlamRunsOnTheLeadersRawlog) {
  if (!formsim::test::onPath("icp-slam"))
    GTEST_SKIP() << "icp-slam (mrpt-apps) not installed";
  // 40 s of the office: the leader drives the corridor into a room.
  const fs::path out = formsim::test::scratch("rawlog_icp");
  const auto sim = formsim::test::run(
      {FORMSIM_APP, std::string(FORMSIM_SOURCE_DIR) + "/config/office_nav.ini",
       "--quiet", "--set", "scenario.duration_s=40", "--set",
       "output.plots=false", "--set", "checks.navigation=false", "--out",
       out.string()},
      "icp_sim");
  ASSERT_EQ(sim.code, 0) << sim.err;
  // The shipped ini, its outputs into the scratch dir.
  const fs::path dir = formsim::test::scratch("icp_slam_run");
  fs::create_directories(dir);
  std::string ini = formsim::test::slurp(std::string(FORMSIM_SOURCE_DIR) +
                                         "/share/formsim/icp_slam_burger.ini");
  ASSERT_FALSE(ini.empty());
  std::ofstream(dir / "icp.ini") << ini;
  const auto r = runIcpSlam(dir, out / "leader.rawlog");
  ASSERT_TRUE(r.started);
  EXPECT_EQ(r.signal, 0);
  ASSERT_EQ(r.exit_code, 0) << formsim::test::slurp(dir / "icp.stderr");
  // It built a map and a path, every pose finite.
  const std::string path =
      formsim::test::slurp(dir / "icp-slam_out" / "log_estimated_path.txt");
  EXPECT_GT(std::count(path.begin(), path.end(), '\n'), 500);
  EXPECT_EQ(path.find("nan"), std::string::npos);
  EXPECT_GT(
      fs::file_size(dir / "icp-slam_out" /
                    "_finalmaps_.txt_mrpt__maps__CSimplePointsMap_00.txt"),
      1000u);
}

namespace {
/// The campus route (`config`: relative to the source tree:
/// tests/data/campus_leader.ini, config/campus_column.ini) for
/// `duration_s`, its outputs into a scratch dir, with `sets` on top.
fs::path runCampus(const std::string& config, const std::string& tag,
                   double duration_s, const std::vector<std::string>& sets) {
  const fs::path out = formsim::test::scratch("rawlog_" + tag);
  std::vector<std::string> argv{
      FORMSIM_APP,
      std::string(FORMSIM_SOURCE_DIR) + "/" + config,
      "--quiet",
      "--out",
      out.string(),
      "--set",
      "scenario.duration_s=" + std::to_string(duration_s),
      "--set",
      "output.plots=false",
      "--set",
      "checks.navigation=false"};
  for (const auto& s : sets) argv.insert(argv.end(), {"--set", s});
  const auto r = formsim::test::run(argv, "campus_" + tag);
  EXPECT_EQ(r.code, 0) << r.err;
  return out;
}

/// The last row of a rawlog-edit --export-odometry-txt file: x, y, phi.
std::vector<double> lastOdometryRow(const fs::path& txt) {
  std::istringstream in(formsim::test::slurp(txt));
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '%') last = line;
  std::istringstream row(last);
  double t = 0, x = 0, y = 0, phi = 0;
  row >> t >> x >> y >> phi;
  return {x, y, phi};
}

/// rawlog-edit writes its TXT exports beside the rawlog, named
/// <dir><rawlog stem>_<label>.txt (MRPT 2.5 joins them without a '/'), or
/// with one in other versions: whichever exists.
fs::path exported(const fs::path& rawlog, const std::string& label) {
  const std::string stem = rawlog.stem().string() + "_" + label + ".txt";
  const fs::path with = rawlog.parent_path() / stem;
  if (fs::exists(with)) return with;
  return fs::path(rawlog.parent_path().string() + stem);
}

/// The leader's ground truth at the end of trajectories.csv.
std::vector<double> lastTruth(const fs::path& out, const std::string& robot) {
  std::istringstream in(formsim::test::slurp(out / "trajectories.csv"));
  std::string line, last;
  while (std::getline(in, line))
    if (line.find("," + robot + ",") != std::string::npos) last = line;
  std::vector<double> v;
  std::istringstream row(last);
  std::string cell;
  while (std::getline(row, cell, ',')) v.push_back(std::atof(cell.c_str()));
  return {v.at(2), v.at(3), v.at(4)};
}
}  // namespace

// The drift comes from the plant's wheels: the rawlog's ticks are what
// the true wheels turned, so MRPT's rawlog-edit recomputing the odometry
// from them with the nominal wheels (KL = KR = 2 pi 0.033 / 4096, D =
// 0.16) lands where formsim's own odometry (heading = wheels) did, metres
// from the truth.
TEST(Rawlog, OdometryRecomputedFromTheTicksDriftsAsFormsimsOwn) {
  if (!formsim::test::onPath("rawlog-edit"))
    GTEST_SKIP() << "rawlog-edit (mrpt-apps) not installed";
  const fs::path out =
      runCampus("tests/data/campus_leader.ini", "recalc", 200.0,
                {"odometry.heading=wheels", "leader.localization=odometry"});
  const fs::path raw = out / "leader.rawlog", re = out / "recalc.rawlog";
  char k[32];
  std::snprintf(k, sizeof k, "%.17g", 2.0 * M_PI * 0.033 / 4096.0);
  auto r = formsim::test::run(
      {"rawlog-edit", "--recalc-odometry", "-i", raw.string(), "-o",
       re.string(), "--odo-KL", k, "--odo-KR", k, "--odo-D", "0.16"},
      "recalc");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const fs::path& f : {raw, re}) {
    r = formsim::test::run(
        {"rawlog-edit", "--export-odometry-txt", "-i", f.string()}, "export");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const auto stored = lastOdometryRow(exported(raw, "leader_odom"));
  const auto again = lastOdometryRow(exported(re, "leader_odom"));
  const auto truth = lastTruth(out, "leader");
  const double same = std::hypot(stored[0] - again[0], stored[1] - again[1]);
  const double drift = std::hypot(stored[0] - truth[0], stored[1] - truth[1]);
  std::printf(
      "recomputed vs formsim's odometry %.4f m; odometry vs truth "
      "%.3f m\n",
      same, drift);
  // 40 m of 10 Hz records: the chords of the arcs, not the drift.
  EXPECT_LT(same, 0.005);
  EXPECT_GT(drift, 0.3);
}

// icp-slam maps from the leader's scans and odometry. With the followers
// in view it locks onto them and ends metres off; with the scans written
// without robot hits ([output] scans_walls_only) it maps the walls.
TEST(Rawlog, IcpSlamMapsTheWallsFromScansWithoutRobotHits) {
  if (!formsim::test::onPath("icp-slam"))
    GTEST_SKIP() << "icp-slam (mrpt-apps) not installed";
  std::map<std::string, double> error;
  for (const std::string mode : {"walls", "robots"}) {
    const fs::path out =
        runCampus("config/campus_column.ini", "icp_" + mode, 150.0,
                  {"output.scans_walls_only=" +
                       std::string(mode == "walls" ? "true" : "false"),
                   "localization.method=odometry"});
    const fs::path dir = formsim::test::scratch("icp_campus_" + mode);
    fs::create_directories(dir);
    std::ofstream(dir / "icp.ini") << formsim::test::slurp(
        std::string(FORMSIM_SOURCE_DIR) + "/share/formsim/icp_slam_burger.ini");
    const auto r = runIcpSlam(dir, out / "leader.rawlog");
    ASSERT_TRUE(r.started);
    ASSERT_EQ(r.exit_code, 0) << formsim::test::slurp(dir / "icp.stderr");
    // log_estimated_path.txt: "index x y phi" per pose.
    std::istringstream in(
        formsim::test::slurp(dir / "icp-slam_out" / "log_estimated_path.txt"));
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty()) last = line;
    std::istringstream row(last);
    double i = 0, x = 0, y = 0;
    row >> i >> x >> y;
    const auto truth = lastTruth(out, "leader");
    error[mode] = std::hypot(x - truth[0], y - truth[1]);
  }
  std::printf("icp-slam end error: walls only %.3f m, with robot hits %.3f m\n",
              error["walls"], error["robots"]);
  EXPECT_LT(error["walls"], 0.5);
  EXPECT_LT(error["walls"], error["robots"]);
}
