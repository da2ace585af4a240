// The run's rawlog: read back with MRPT's CRawlog (counts, labels, types,
// timestamps) and, when installed, MRPT's own rawlog-edit --info.
#include <gtest/gtest.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/obs/CRawlog.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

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
