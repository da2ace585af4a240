// Honest exits and files (issue #14): write errors on a full, read-only or
// size-limited file system are one line and exit 1 with nothing cut short
// under a final name; SIGINT/SIGTERM/SIGHUP stop a run cleanly (exit
// 130/143/129, a valid rawlog up to the stop, summary.json interrupted);
// a non-finite robot state is caught by the per-tick check; an output
// directory is cleaned of formsim's own earlier files and nothing else.
#include <mrpt/obs/CRawlog.h>
#include <sys/mount.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <thread>

#include "formsim/physics/kinematic.h"
#include "formsim/sim/state_check.h"
#include "test_util.h"

namespace fs = std::filesystem;
using formsim::test::Child;
using formsim::test::run;
using formsim::test::scratch;
using formsim::test::slurp;

namespace {

const std::string kApp = FORMSIM_APP;
const std::string kSrc = FORMSIM_SOURCE_DIR;
const std::string kSeed = kSrc + "/config/seed_rounded_lyapunov.ini";

std::vector<std::string> appArgs(const std::string& config, const fs::path& out,
                                 std::vector<std::string> extra = {}) {
  std::vector<std::string> a{kApp, config, "--out", out.string(), "-q"};
  for (auto& e : extra) a.push_back(std::move(e));
  return a;
}

/// The outputs that are not plots, off.
std::vector<std::string> onlyPlots() {
  std::vector<std::string> a;
  for (const char* k : {"metrics_csv", "trajectories_csv", "rawlog",
                        "simplemap", "gridmap", "octomap", "scene3d"}) {
    a.push_back("--set");
    a.push_back(std::string("output.") + k + "=false");
  }
  return a;
}

/// A small tmpfs mounted at a fresh scratch directory, unmounted at the end
/// (root only: ok() false otherwise).
class SmallFs {
 public:
  SmallFs(const std::string& name, const std::string& size)
      : dir_(scratch(name)) {
    fs::create_directories(dir_);
    const std::string opts = "size=" + size;
    mounted_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, opts.c_str()) == 0;
    if (!mounted_) why_ = std::strerror(errno);
  }
  ~SmallFs() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  bool ok() const { return mounted_; }
  const std::string& why() const { return why_; }
  const fs::path& dir() const { return dir_; }
  bool remountReadOnly() {
    return ::mount("tmpfs", dir_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY,
                   nullptr) == 0;
  }

 private:
  fs::path dir_;
  bool mounted_ = false;
  std::string why_;
};

/// One line "formsim: error: cannot write <dir>/...: <reason>", no stack.
void expectOneLine(const std::string& err, const fs::path& dir,
                   const std::string& reason) {
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_EQ(err.rfind("formsim: error: cannot write " + dir.string() + "/", 0),
            0u)
      << err;
  EXPECT_NE(err.find(": " + reason + "\n"), std::string::npos) << err;
}

/// Nothing half-written: no summary.json, no temporaries; every PNG and
/// GIF under a final name complete.
void expectNothingHalfWritten(const fs::path& dir) {
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    EXPECT_EQ(n.find(".part"), std::string::npos) << n;
    if (e.path().extension() == ".png" || e.path().extension() == ".gif") {
      const std::string b = slurp(e.path());
      ASSERT_GE(b.size(), 12u) << n;
      if (e.path().extension() == ".png")
        EXPECT_EQ(b.substr(b.size() - 8, 4), "IEND") << n;
      else
        EXPECT_EQ(b.back(), '\x3b') << n;
    }
  }
}

nlohmann::json summaryOf(const fs::path& dir) {
  return nlohmann::json::parse(slurp(dir / "summary.json"));
}

}  // namespace

TEST(Outputs, FullDiskIsOneLineExit1AndNothingHalfWritten) {
  SmallFs disk("full", "200k");
  if (!disk.ok()) GTEST_SKIP() << "cannot mount a tmpfs: " << disk.why();
  const auto r = run(
      appArgs(kSeed, disk.dir(), {"--set", "scenario.duration_s=30"}), "full");
  EXPECT_EQ(r.code, 1) << r.err;
  expectOneLine(r.err, disk.dir(), "No space left on device");
  expectNothingHalfWritten(disk.dir());
}

TEST(Outputs, FullDiskWhileThePlotsAreDrawnNamesTheFigure) {
  // summary-sized outputs fit, the figures do not: the first figure that
  // cannot be written is named as the file in the output directory.
  SmallFs disk("fullnative", "600k");
  if (!disk.ok()) GTEST_SKIP() << "cannot mount a tmpfs: " << disk.why();
  const auto r = run(appArgs(kSeed, disk.dir(), onlyPlots()), "fullnative");
  EXPECT_EQ(r.code, 1) << r.err;
  expectOneLine(r.err, disk.dir(), "No space left on device");
  const std::regex named(
      "cannot write [^\n]*/(trajectories|tracking_errors|"
      "linear_velocity|angular_velocity|overview|"
      "formation)\\.(png|pdf|svg|gif): ");
  EXPECT_TRUE(std::regex_search(r.err, named)) << r.err;
  EXPECT_EQ(r.err.find("plots.part"), std::string::npos) << r.err;
  expectNothingHalfWritten(disk.dir());
  EXPECT_FALSE(fs::exists(disk.dir() / "plots.part"));
}

TEST(Outputs, FileSizeLimitIsOneLineExit1) {
  // Needs no mount: RLIMIT_FSIZE makes a write fail as a full disk does.
  const fs::path out = scratch("fsize");
  Child c(appArgs(kSeed, out, {"--set", "scenario.duration_s=30"}), "fsize",
          100 * 1024);
  const auto r = c.wait();
  EXPECT_EQ(r.code, 1) << r.err;
  expectOneLine(r.err, out, "File too large");
  expectNothingHalfWritten(out);
}

TEST(Outputs, ReadOnlyDirectoryIsOneLineExit1) {
  SmallFs disk("ro", "1m");
  if (!disk.ok()) GTEST_SKIP() << "cannot mount a tmpfs: " << disk.why();
  ASSERT_TRUE(disk.remountReadOnly()) << std::strerror(errno);
  const auto r =
      run(appArgs(kSeed, disk.dir(), {"--set", "scenario.duration_s=2"}), "ro");
  EXPECT_EQ(r.code, 1) << r.err;
  expectOneLine(r.err, disk.dir(), "Read-only file system");
  EXPECT_TRUE(fs::is_empty(disk.dir()));
}

class Interrupt : public ::testing::TestWithParam<int> {};

TEST_P(Interrupt, StopsCleanlyWithAValidRawlogAndAMarkedSummary) {
  const int sig = GetParam();
  const fs::path out = scratch("sig" + std::to_string(sig));
  const double duration = 100000.0;
  Child c(appArgs(kSeed, out, {"--set", "scenario.duration_s=100000"}),
          "sig" + std::to_string(sig));
  // The writers exist once run.rawlog.part does; let it simulate a while.
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out / "run.rawlog.part") &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  c.kill(sig);
  const auto r = c.wait();
  EXPECT_EQ(r.code, 128 + sig) << r.err;

  const auto j = summaryOf(out);
  EXPECT_EQ(j.at("interrupted"), true);
  const double t = j.at("sim_time_s").get<double>();
  EXPECT_GT(t, 0.0);
  EXPECT_LT(t, duration);
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".part"), std::string::npos)
        << e.path();

  // The rawlog reads back, up to the stop.
  mrpt::obs::CRawlog log;
  ASSERT_TRUE(log.loadFromRawLogFile((out / "run.rawlog").string()));
  ASSERT_GT(log.size(), 0u);
  const auto last = log.getAsObservation(log.size() - 1);
  const double t_last = mrpt::Clock::toDouble(last->timestamp) - 946684800.0;
  EXPECT_NEAR(t_last, t, 0.1 + 1e-6);  // entries at 10 Hz, scans at 5 Hz
  EXPECT_LE(t_last, t + 1e-6);

  // The CSVs end at the same tick.
  const std::string m = slurp(out / "metrics.csv");
  const auto pos = m.rfind('\n', m.size() - 2);
  EXPECT_NEAR(std::stod(m.substr(pos + 1)), t, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Signals, Interrupt,
                         ::testing::Values(SIGINT, SIGTERM, SIGHUP));

TEST(Outputs, MoreSignalsAfterTheFirstChangeNothing) {
  // Three Ctrl-C in a row (and a SIGTERM): the run still ends by the
  // first, writes its files whole and exits with its code.
  const fs::path out = scratch("sig_many");
  Child c(appArgs(kSeed, out, {"--set", "scenario.duration_s=100000"}),
          "sig_many");
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out / "run.rawlog.part") &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  for (int sig : {SIGINT, SIGINT, SIGTERM, SIGINT}) {
    c.kill(sig);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const auto r = c.wait();
  EXPECT_EQ(r.code, 128 + SIGINT) << r.err;
  EXPECT_EQ(summaryOf(out).at("interrupted"), true);
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".part"), std::string::npos)
        << e.path();
  mrpt::obs::CRawlog log;
  EXPECT_TRUE(log.loadFromRawLogFile((out / "run.rawlog").string()));
}

namespace {
/// A kinematic plant (wrapped) whose robot `bad` reports a NaN pose from
/// `after` s on: what a blown-up physics step looks like to the simulation.
class BlowingUp final : public formsim::physics::Backend {
 public:
  BlowingUp(std::size_t bad, double after) : bad_(bad), after_(after) {}
  const char* name() const override { return "blowing-up"; }
  std::size_t addRobot(const formsim::Pose2& p) override {
    return k_.addRobot(p);
  }
  std::size_t robotCount() const override { return k_.robotCount(); }
  void addStaticBox(double a, double b, double c, double d, double h) override {
    k_.addStaticBox(a, b, c, d, h);
  }
  void setCommand(std::size_t i, const formsim::Twist2& u) override {
    k_.setCommand(i, u);
  }
  void advance(double dt) override {
    k_.advance(dt);
    t_ += dt;
  }
  formsim::Pose2 pose(std::size_t i) const override {
    formsim::Pose2 p = k_.pose(i);
    if (i == bad_ && t_ >= after_)
      p.y = std::numeric_limits<double>::quiet_NaN();
    return p;
  }
  formsim::Twist2 twist(std::size_t i) const override { return k_.twist(i); }
  formsim::physics::WheelAngles wheelAngles(std::size_t i) const override {
    return k_.wheelAngles(i);
  }
  bool modelsContacts() const override { return k_.modelsContacts(); }
  std::size_t collisions() const override { return k_.collisions(); }
  bool inContact(std::size_t i) const override { return k_.inContact(i); }

 private:
  formsim::physics::KinematicBackend k_;
  std::size_t bad_;
  double after_, t_ = 0.0;
};
}  // namespace

TEST(NonFinite, TheTickCheckNamesTheFirstRobotWithANonFiniteState) {
  BlowingUp b(2, 0.5);
  for (int i = 0; i < 3; ++i) b.addRobot({double(i), 0.0, 0.0});
  for (int i = 0; i < 3; ++i) b.setCommand(i, {0.1, 0.0});
  formsim::physics::GroundTruth gt;
  gt.capture(b);
  EXPECT_FALSE(formsim::sim::firstNonFinite(gt));
  for (int k = 0; k < 10; ++k) b.advance(0.1);
  gt.capture(b);
  ASSERT_TRUE(formsim::sim::firstNonFinite(gt));
  EXPECT_EQ(*formsim::sim::firstNonFinite(gt), 2u);
  gt.capture(b);
  gt.twist[1].w = std::numeric_limits<double>::infinity();
  EXPECT_EQ(*formsim::sim::firstNonFinite(gt), 1u);
}

TEST(Outputs, StaleFilesOfAnEarlierRunGoUserFilesStay) {
  const fs::path out = scratch("stale");
  auto r =
      run(appArgs(kSeed, out, {"--set", "scenario.duration_s=2"}), "stale1");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out / "run.rawlog"));
  {
    std::ofstream(out / "notes.txt") << "mine";
    std::ofstream(out / "my_plot.png") << "mine";
    std::ofstream(out / "metrics.csv.bak") << "mine";
    std::ofstream(out / "run.rawlog.part") << "stale";
  }
  std::vector<std::string> reduced;
  for (const char* k :
       {"trajectories_csv", "collisions_csv", "localization_csv", "plots",
        "rawlog", "simplemap", "gridmap", "octomap", "scene3d"}) {
    reduced.push_back("--set");
    reduced.push_back(std::string("output.") + k + "=false");
  }
  reduced.push_back("--set");
  reduced.push_back("scenario.duration_s=2");
  r = run(appArgs(kSeed, out, reduced), "stale2");
  ASSERT_EQ(r.code, 0) << r.err;
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(out))
    names.insert(e.path().filename().string());
  EXPECT_EQ(names,
            (std::set<std::string>{".formsim.lock", ".formsim.files",
                                   "metrics.csv", "summary.json", "notes.txt",
                                   "my_plot.png", "metrics.csv.bak"}));
  EXPECT_EQ(slurp(out / "notes.txt"), "mine");
  const auto j = summaryOf(out);
  EXPECT_EQ(j.at("interrupted"), false);
  EXPECT_TRUE(j.at("stopped").is_null());
}

TEST(Outputs, HelpDocumentsTheExitCodes) {
  const auto r = run({kApp, "--help"}, "help");
  EXPECT_EQ(r.code, 0);
  for (const char* s : {"Exit codes", "130", "143", "129", "non-finite"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

TEST(Outputs, WhatIsNotFormsimsIsNeverOverwrittenOrDeleted) {
  // A user's directory or file with an output's name, in a directory
  // formsim has no record of: exit 2 naming it, nothing touched, nothing
  // written.
  const std::vector<std::string> brief{"--set", "scenario.duration_s=1"};
  for (const char* name :
       {"map.bt", "metrics.csv", "plots.part/x", "leader.rawlog"}) {
    const fs::path out = scratch("notmine");
    const fs::path p = out / name;
    fs::create_directories(p.parent_path());
    if (std::string(name) == "map.bt")
      fs::create_directories(p / "mine");
    else
      std::ofstream(p) << "mine";
    const auto r = run(appArgs(kSeed, out, brief), "notmine");
    EXPECT_EQ(r.code, 2) << name << r.err;
    EXPECT_NE(r.err.find("is not formsim's"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::exists(std::string(name) == "map.bt" ? p / "mine" : p))
        << name;
    EXPECT_FALSE(fs::exists(out / "summary.json")) << name;
    EXPECT_FALSE(fs::exists(out / ".formsim.files")) << name;
  }
  // A rawlog of the user's that no run of this directory wrote stays.
  const fs::path out = scratch("notmine_rawlog");
  fs::create_directories(out);
  std::ofstream(out / "dataset.rawlog") << "mine";
  ASSERT_EQ(run(appArgs(kSeed, out, brief), "notmine_rawlog").code, 0);
  ASSERT_EQ(run(appArgs(kSeed, out, brief), "notmine_rawlog2").code, 0);
  EXPECT_EQ(slurp(out / "dataset.rawlog"), "mine");
}

TEST(Outputs, AnInputInsideTheOutputDirectoryUnderAnOutputsNameIsRefused) {
  const fs::path out = scratch("input_inside");
  fs::create_directories(out);
  fs::copy_file(kSeed, out / "summary.json");
  const std::string before = slurp(out / "summary.json");
  const auto r = run({kApp, (out / "summary.json").string(), "--out",
                      out.string(), "-q", "--set", "scenario.duration_s=1"},
                     "input_inside");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("no input inside the output directory"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(out / "summary.json"), before);
}

TEST(Outputs, AClosedPipeOnStdoutAndStderrDoesNotEndTheRun) {
  // formsim ... 2>&1 | head -c 10: both ends closed before formsim writes
  // its notes and summary lines. It must finish its files and exit 0, not
  // die by SIGPIPE (141).
  const fs::path out = scratch("closed_pipe");
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  ::close(p[0]);  // nobody reads
  // Not quiet: the run's lines go to both.
  const std::vector<std::string> args{
      kApp, kSeed, "--out", out.string(), "--set", "scenario.duration_s=2"};
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::dup2(p[1], 1);
    ::dup2(p[1], 2);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(p[1]);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_FALSE(WIFSIGNALED(status)) << "killed by " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(summaryOf(out).at("interrupted"), false);
  EXPECT_TRUE(fs::exists(out / "tracking_errors.png"));
}
