// The run's rawlog: read back with MRPT's CRawlog (counts, labels, types,
// timestamps) and, when installed, MRPT's own rawlog-edit --info.
#include <gtest/gtest.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationIMU.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/obs/CRawlog.h>

#include <algorithm>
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
  formsim::ProcessOptions opt;
  opt.cwd = dir.string();
  opt.stdout_file = (dir / "icp.stdout").string();
  opt.stderr_file = (dir / "icp.stderr").string();
  const auto r = formsim::runProcess({"icp-slam", (dir / "icp.ini").string(),
                                      (out / "leader.rawlog").string()},
                                     opt);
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
