// The run's rawlog: read back with MRPT's CRawlog (counts, labels, types,
// timestamps) and, when installed, MRPT's own rawlog-edit --info.
#include <gtest/gtest.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/obs/CRawlog.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace fs = std::filesystem;

namespace {
fs::path runScenario(const std::string& tag, const std::string& extra) {
  const fs::path out = fs::temp_directory_path() / ("formsim_rawlog_" + tag);
  fs::remove_all(out);
  const std::string cmd = std::string(FORMSIM_APP) + " " + FORMSIM_SOURCE_DIR +
                          "/config/seed_rounded_lyapunov.ini --quiet --set "
                          "scenario.duration_s=10 --set output.plots=false " +
                          extra + " --out " + out.string();
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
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
  EXPECT_EQ(count.size(), 9u);
  EXPECT_GT(scans_with_hits, 10u);
  const auto first = log.getAsObservation(0);
  EXPECT_DOUBLE_EQ(mrpt::Clock::toDouble(first->timestamp), 946684800.0);
}

TEST(Rawlog, OpensInRawlogEdit) {
  if (std::system("command -v rawlog-edit > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "rawlog-edit (mrpt-apps) not installed";
  const fs::path out = runScenario("edit", "");
  const fs::path info = out / "info.txt";
  const std::string cmd = "rawlog-edit --info -i " +
                          (out / "run.rawlog").string() + " > " +
                          info.string() + " 2>&1";
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << cmd;
  std::ifstream f(info);
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_NE(ss.str().find("Observations format               : Yes"),
            std::string::npos)
      << ss.str();
  EXPECT_NE(ss.str().find("leader_laser"), std::string::npos) << ss.str();
}

TEST(Rawlog, CanBeSwitchedOff) {
  const fs::path out = runScenario("off", "--set output.rawlog=false");
  EXPECT_FALSE(fs::exists(out / "run.rawlog"));
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}
