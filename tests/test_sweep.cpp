// formsim-sweep's library: study parsing and its errors, grid expansion
// order, run ids, the statistics, results.csv, the run records and the
// report's plots (categorical x as points with error bars, numeric x as a
// line with its band); the study's limits, run files read as untrusted
// input on resume, and the --jobs cap.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/core/process.h"
#include "formsim/sweep/report.h"
#include "formsim/sweep/runner.h"
#include "formsim/sweep/stats.h"
#include "formsim/sweep/study.h"
#include "test_util.h"

namespace fs = std::filesystem;
using formsim::InputError;
using namespace formsim::sweep;

namespace {

/// A scratch directory with a base scenario (two followers) in it.
class StudyFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    // A unique directory per test (and per process): mkdtemp.
    std::string t =
        (fs::temp_directory_path() / "formsim_test_sweep.XXXXXX").string();
    ASSERT_NE(::mkdtemp(t.data()), nullptr);
    dir_ = t;
    fs::create_directories(dir_ / "scen");
    write("scen/base.ini", R"([scenario]
duration_s = 5
followers = fa fb
[fa]
x_m = -1
[fb]
x_m = -2
)");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return (dir_ / name).string();
  }
  /// A study on ../scen/base.ini from dir/studies/.
  std::string study(const std::string& body) {
    fs::create_directories(dir_ / "studies");
    return write("studies/s.ini", "[study]\nbase = ../scen/base.ini\n" + body);
  }
  /// loadStudy's InputError; fails the test if it loads.
  InputError errorOf(const std::string& path) {
    try {
      loadStudy(path);
    } catch (const InputError& e) {
      return e;
    }
    ADD_FAILURE() << "expected an InputError for " << path;
    return InputError("none");
  }
  fs::path dir_;
};

}  // namespace

TEST(SweepIni, KeysInFileOrder) {
  auto doc = formsim::config::IniDocument::fromString(
      "[grid]\nz.b = 1\na.c = 2\nm.a = 3\n[other]\nk = 1\n", "t.ini");
  EXPECT_EQ(doc.keys("grid"), (std::vector<std::string>{"z.b", "a.c", "m.a"}));
  EXPECT_EQ(doc.keys("other"), (std::vector<std::string>{"k"}));
  EXPECT_TRUE(doc.keys("absent").empty());
}

TEST(SweepSeeds, RangesAndLists) {
  EXPECT_EQ(parseSeeds("1..4", "s"), (std::vector<std::int64_t>{1, 2, 3, 4}));
  EXPECT_EQ(parseSeeds(" 7, 0..1 ,20", "s"),
            (std::vector<std::int64_t>{7, 0, 1, 20}));
  EXPECT_EQ(parseSeeds("5..5", "s"), (std::vector<std::int64_t>{5}));
}

TEST(SweepSeeds, BadSpecsNameTheKey) {
  for (const char* bad : {"", "3..1", "-1", "a", "1,,2", "1, 1", "1..3, 2",
                          "1..", "1.5", "0..2000000"}) {
    try {
      parseSeeds(bad, "study.ini");
      ADD_FAILURE() << "accepted seeds '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where(), "study.ini");
      EXPECT_EQ(e.section(), "study");
      EXPECT_EQ(e.key(), "seeds");
      EXPECT_EQ(e.value(), bad);
    }
  }
}

TEST(SweepValues, CommasOrPipes) {
  EXPECT_EQ(splitValues("0, 0.02 ,0.05"),
            (std::vector<std::string>{"0", "0.02", "0.05"}));
  EXPECT_EQ(splitValues("10:2, 30:1 | 5:5 |"),
            (std::vector<std::string>{"10:2, 30:1", "5:5", ""}));
  EXPECT_EQ(splitValues("svsf"), (std::vector<std::string>{"svsf"}));
}

TEST(SweepHash, Fnv1a64) {
  // Published FNV-1a 64 test vectors.
  EXPECT_EQ(hashHex(""), "cbf29ce484222325");
  EXPECT_EQ(hashHex("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(hashHex("foobar"), "85944171f73967e8");
}

TEST_F(StudyFiles, GridExpandsInOdometerOrderWithSeedsInnermost) {
  const auto st = loadStudy(study(R"(seeds = 3, 1
[fixed]
scenario.backend = kinematic
[grid]
link.position_noise_m = 0, 0.05
fa.estimator = svsf, ekf, raw
)"));
  ASSERT_EQ(st.grid.size(), 2u);
  EXPECT_EQ(st.grid[0].key, "link.position_noise_m");
  EXPECT_EQ(st.grid[1].key, "fa.estimator");
  ASSERT_EQ(st.cells.size(), 6u);
  ASSERT_EQ(st.runs.size(), 12u);
  const std::vector<std::vector<std::size_t>> levels{{0, 0}, {0, 1}, {0, 2},
                                                     {1, 0}, {1, 1}, {1, 2}};
  for (std::size_t c = 0; c < 6; ++c) EXPECT_EQ(st.cells[c].level, levels[c]);
  for (std::size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(st.runs[i].index, i);
    EXPECT_EQ(st.runs[i].cell, i / 2);
    EXPECT_EQ(st.runs[i].seed, i % 2 ? 1 : 3);
  }
  // Output defaults, then [fixed], then the grid in order.
  const auto& ov = st.cells[4].overrides;
  const std::size_t nd = outputDefaults().size();
  ASSERT_EQ(ov.size(), nd + 3);
  EXPECT_EQ(ov[0], "output.metrics_csv=false");
  EXPECT_EQ(ov[nd], "scenario.backend=kinematic");
  EXPECT_EQ(ov[nd + 1], "link.position_noise_m=0.05");
  EXPECT_EQ(ov[nd + 2], "fa.estimator=ekf");
  EXPECT_EQ(st.x_axis, 0u);
  EXPECT_EQ(st.line_axis, 1u);
  EXPECT_EQ(st.study.name, "s");
}

TEST_F(StudyFiles, FollowersKeyReachesEveryFollower) {
  const auto st = loadStudy(study(R"(seed_count = 2
first_seed = 10
[grid]
followers.estimator = ekf, raw
[report]
line = none
)"));
  ASSERT_EQ(st.cells.size(), 2u);
  const auto& ov = st.cells[1].overrides;
  const std::size_t nd = outputDefaults().size();
  ASSERT_EQ(ov.size(), nd + 2);
  EXPECT_EQ(ov[nd], "fa.estimator=raw");
  EXPECT_EQ(ov[nd + 1], "fb.estimator=raw");
  EXPECT_EQ(st.seeds, (std::vector<std::int64_t>{10, 11}));
  EXPECT_EQ(st.line_axis, Study::npos);
}

TEST_F(StudyFiles, RunIdsAreStableDistinctAndFollowTheBase) {
  const std::string body =
      "seeds = 1..3\n[grid]\nlink.position_noise_m = 0, 0.1\n";
  const auto a = loadStudy(study(body));
  const auto b = loadStudy(study(body));
  ASSERT_EQ(a.runs.size(), 6u);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < a.runs.size(); ++i) {
    EXPECT_EQ(a.runs[i].id, b.runs[i].id);
    EXPECT_EQ(a.runs[i].id.size(), 16u);
    EXPECT_EQ(a.runs[i].id, hashHex(a.runs[i].key));
    ids.insert(a.runs[i].id);
  }
  EXPECT_EQ(ids.size(), 6u);
  // Reordering the grid values keeps each run's id (it is not an index).
  const auto r = loadStudy(
      study("seeds = 1..3\n[grid]\nlink.position_noise_m = 0.1, 0\n"));
  EXPECT_EQ(r.runs[0].id, a.runs[3].id);
  // Editing the base scenario changes every id.
  write("scen/base.ini",
        "// edited\n[scenario]\nduration_s = 5\nfollowers "
        "= fa fb\n[fa]\nx_m = -1\n[fb]\nx_m = -2\n");
  const auto c = loadStudy(study(body));
  for (std::size_t i = 0; i < a.runs.size(); ++i)
    EXPECT_NE(a.runs[i].id, c.runs[i].id);
}

TEST_F(StudyFiles, TypoInGridKeyFailsNamingTheStudy) {
  const auto path =
      study("seeds = 1\n[grid]\nlink.position_noise_mm = 0, 0.1\n");
  const auto e = errorOf(path);
  EXPECT_EQ(e.where(), path);
  EXPECT_EQ(e.section(), "grid");
  EXPECT_EQ(e.key(), "link.position_noise_mm");
  EXPECT_NE(std::string(e.what()).find("position_noise_mm"), std::string::npos);
}

TEST_F(StudyFiles, BadGridValueFailsNamingTheStudyKeyAndValue) {
  const auto path =
      study("seeds = 1\n[grid]\nlink.position_noise_m = 0, -0.1\n");
  const auto e = errorOf(path);
  EXPECT_EQ(e.where(), path);
  EXPECT_EQ(e.section(), "grid");
  EXPECT_EQ(e.key(), "link.position_noise_m");
  EXPECT_EQ(e.value(), "-0.1");
  // Through followers.KEY too.
  const auto p2 =
      study("seeds = 1\n[grid]\nfollowers.estimator = svsf, kalman\n");
  const auto e2 = errorOf(p2);
  EXPECT_EQ(e2.section(), "grid");
  EXPECT_EQ(e2.key(), "followers.estimator");
  EXPECT_EQ(e2.value(), "kalman");
  // An unknown section in [fixed].
  const auto p3 = study("seeds = 1\n[fixed]\nlnk.rate_hz = 10\n");
  const auto e3 = errorOf(p3);
  EXPECT_EQ(e3.section(), "fixed");
  EXPECT_EQ(e3.key(), "lnk.rate_hz");
}

TEST_F(StudyFiles, StudyFileErrors) {
  struct Case {
    std::string body, section, key;
  };
  const std::vector<Case> cases{
      {"seeds = 1\nsed = 2\n", "study", "sed"},      // unknown key
      {"seeds = 1\n[grdi]\na.b = 1\n", "grdi", ""},  // unknown section
      {"", "study", "seeds"},                        // no seeds
      {"seeds = 1..\n", "study", "seeds"},           // bad seeds
      {"seeds = 1\nseed_count = 3\n", "study", "seed_count"},  // both
      {"seeds = 1\n[grid]\nnodot = 1, 2\n", "grid", "nodot"},  // not S.K
      {"seeds = 1\n[grid]\nlink.rate_hz = 10, 10\n", "grid", "link.rate_hz"},
      {"seeds = 1\n[grid]\nlink.rate_hz = 10,\n", "grid", "link.rate_hz"},
      {"seeds = 1\n[grid]\nlink.rate_hz = 10, 20\n[report]\nx = fa.x_m\n",
       "report", "x"},
      {"seeds = 1\n[grid]\nlink.rate_hz = 10, 20\n[report]\nline = "
       "link.rate_hz\n",
       "report", "line"},
      {"seeds = 1\n[report]\nmetrics = rms, settle_time_s\n", "report",
       "metrics"},
      {"seeds = 1\n[grid]\nfollowers.estimator = raw, ekf\nfa.estimator = "
       "svsf, raw\n",
       "grid", "fa.estimator"},  // two axes on one key
  };
  for (const auto& c : cases) {
    const auto path = study(c.body);
    const auto e = errorOf(path);
    EXPECT_EQ(e.where(), path) << c.body;
    EXPECT_EQ(e.section(), c.section) << c.body << "\n" << e.what();
    EXPECT_EQ(e.key(), c.key) << c.body << "\n" << e.what();
  }
}

TEST_F(StudyFiles, MissingOrBrokenBase) {
  fs::create_directories(dir_ / "studies");
  const auto p1 = write("studies/nobase.ini", "[study]\nseeds = 1\n");
  EXPECT_EQ(errorOf(p1).key(), "base");
  const auto p2 = write("studies/gone.ini",
                        "[study]\nbase = ../scen/absent.ini\nseeds = 1\n");
  const auto e2 = errorOf(p2);
  EXPECT_EQ(e2.where(), p2);
  EXPECT_EQ(e2.key(), "base");
  EXPECT_EQ(e2.value(), "../scen/absent.ini");
  write("scen/bad.ini", "[scenario]\nduration_s = -1\n");
  const auto p3 =
      write("studies/bad.ini", "[study]\nbase = ../scen/bad.ini\nseeds = 1\n");
  const auto e3 = errorOf(p3);
  EXPECT_EQ(e3.where(), p3);
  EXPECT_EQ(e3.key(), "base");
  EXPECT_NE(std::string(e3.what()).find("duration_s"), std::string::npos);
  // A study file that is not there.
  EXPECT_THROW(loadStudy((dir_ / "none.ini").string()), InputError);
}

TEST(SweepStats, StudentTQuantilesMatchTables) {
  // Two-sided 95 % critical values (e.g. NIST/SEMATECH handbook table).
  const std::vector<std::pair<double, double>> t975{
      {1, 12.7062047},  {2, 4.30265273},   {3, 3.18244631},
      {4, 2.77644511},  {9, 2.26215716},   {19, 2.09302405},
      {29, 2.04522964}, {100, 1.98397152}, {1e6, 1.95996635}};
  for (const auto& [df, t] : t975)
    EXPECT_NEAR(studentTQuantile(0.975, df), t, 1e-7 * t) << "df " << df;
  EXPECT_NEAR(studentTQuantile(0.995, 10), 3.16927267, 1e-7);
  EXPECT_NEAR(studentTQuantile(0.025, 5), -2.57058184, 1e-7);
  EXPECT_DOUBLE_EQ(studentTQuantile(0.5, 3), 0.0);
  // The CDF: Cauchy at df = 1, and symmetry.
  EXPECT_NEAR(studentTCdf(1.0, 1), 0.75, 1e-14);
  EXPECT_NEAR(studentTCdf(-2.0, 7) + studentTCdf(2.0, 7), 1.0, 1e-14);
  EXPECT_NEAR(incompleteBeta(2, 3, 0.4), 0.5248, 1e-12);  // closed form
}

// Wilson score intervals against published values (Newcombe 1998, and
// the closed forms at k = 0 and k = n: [0, z^2 / (n + z^2)]).
TEST(SweepStats, WilsonIntervalOfAProportion) {
  const auto all = wilsonInterval(100, 100);
  EXPECT_DOUBLE_EQ(all.p, 1.0);
  EXPECT_NEAR(all.lo, 0.96301, 1e-5);
  EXPECT_EQ(all.hi, 1.0);
  const auto none = wilsonInterval(0, 100);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_NEAR(none.hi, 3.8415 / 103.8415, 1e-5);
  const auto half = wilsonInterval(50, 100);
  EXPECT_NEAR(half.lo, 0.40383, 1e-5);
  EXPECT_NEAR(half.hi, 0.59617, 1e-5);
  const auto small = wilsonInterval(15, 148);  // Newcombe's example 1
  EXPECT_NEAR(small.lo, 0.0624, 5e-5);
  EXPECT_NEAR(small.hi, 0.1605, 5e-5);
  EXPECT_EQ(wilsonInterval(0, 0).n, 0u);
  EXPECT_TRUE(std::isnan(wilsonInterval(0, 0).p));
}

TEST(SweepStats, MeanAndConfidenceInterval) {
  const auto ci = meanCI({1, 2, 3, 4, 5});
  EXPECT_EQ(ci.n, 5u);
  EXPECT_DOUBLE_EQ(ci.mean, 3.0);
  EXPECT_NEAR(ci.sd, std::sqrt(2.5), 1e-15);
  EXPECT_NEAR(ci.half, 2.77644511 * std::sqrt(2.5) / std::sqrt(5.0), 1e-7);
  const auto one = meanCI({4.5});
  EXPECT_EQ(one.n, 1u);
  EXPECT_DOUBLE_EQ(one.mean, 4.5);
  EXPECT_TRUE(std::isnan(one.half));
  EXPECT_EQ(meanCI({}).n, 0u);
  EXPECT_DOUBLE_EQ(meanCI({2, 2, 2}).half, 0.0);
}

namespace {
RunRecord record(std::optional<double> s1, std::optional<double> s2) {
  RunRecord r;
  r.id = "0123456789abcdef";
  r.key = "k";
  r.seed = 4;
  r.collisions = 1;
  r.sim_time_s = 10;
  r.wall_time_s = 0.25;
  const auto follower = [](const char* name, std::optional<double> settle,
                           double rms, double steady, double max, double fin,
                           double clearance) {
    formsim::sim::FollowerResult f;
    f.name = name;
    f.settle_time_s = settle;
    f.rms_error_m = rms;
    f.steady_rms_error_m = steady;
    f.max_error_m = max;
    f.final_error_m = fin;
    f.min_clearance_m = clearance;
    return f;
  };
  r.followers.push_back(follower("a", s1, 0.3, 0.01, 2.0, 0.02, 1.5));
  r.followers.push_back(follower("b", s2, 0.4, 0.02, 3.0, 0.01,
                                 std::numeric_limits<double>::infinity()));
  if (!s1) r.followers[0].steady_rms_error_m = std::nan("");
  return r;
}
}  // namespace

TEST(SweepReport, FormationFiguresAndNeverSettled) {
  const auto r = record(5.0, 7.5);
  EXPECT_NEAR(*formationMetric(r, "rms_error_m"), std::sqrt(0.125), 1e-15);
  EXPECT_DOUBLE_EQ(*formationMetric(r, "settle_time_s"), 7.5);
  EXPECT_DOUBLE_EQ(*formationMetric(r, "max_error_m"), 3.0);
  EXPECT_DOUBLE_EQ(*formationMetric(r, "final_error_m"), 0.02);
  EXPECT_DOUBLE_EQ(*formationMetric(r, "min_clearance_m"), 1.5);
  EXPECT_DOUBLE_EQ(*formationMetric(r, "collisions"), 1.0);
  const auto n = record(std::nullopt, 7.5);
  EXPECT_FALSE(formationMetric(n, "settle_time_s"));
  EXPECT_FALSE(formationMetric(n, "steady_rms_error_m"));
}

TEST(SweepReport, RecordsRoundTripExactly) {
  auto r = record(std::nullopt, 1.0 / 3.0);
  r.followers[1].rms_error_m = 0.1 + 0.2;  // not a short decimal
  const auto back = recordFromJson(recordToJson(r), "t");
  EXPECT_EQ(recordToJson(back), recordToJson(r));
  EXPECT_FALSE(back.followers[0].settle_time_s);
  EXPECT_TRUE(std::isnan(back.followers[0].steady_rms_error_m));
  EXPECT_TRUE(std::isinf(back.followers[1].min_clearance_m));
  EXPECT_EQ(*back.followers[1].settle_time_s, 1.0 / 3.0);
  EXPECT_EQ(back.followers[1].rms_error_m, 0.1 + 0.2);
  EXPECT_THROW(recordFromJson("{\"id\": 1}", "t"), std::runtime_error);
}

TEST_F(StudyFiles, ResultsCsvRowsAndQuoting) {
  const auto st =
      loadStudy(study("seeds = 1, 2\n[grid]\nscenario.name = "
                      "a|b,c\n[report]\nplots = false\n"));
  ASSERT_EQ(st.runs.size(), 4u);
  std::vector<RunRecord> recs{record(5.0, 7.5), record(std::nullopt, 1.0),
                              record(1.0, 2.0), record(1.0, 2.0)};
  const auto csv = resultsCsv(st, recs);
  std::istringstream is(csv);
  std::string head, row0, row1, row3;
  std::getline(is, head);
  std::getline(is, row0);
  std::getline(is, row1);
  std::getline(is, row3);
  std::getline(is, row3);
  EXPECT_EQ(head.rfind("run,id,scenario.name,seed,rms_error_m,", 0), 0u)
      << head;
  EXPECT_NE(head.find(",a.settle_time_s,a.rms_error_m,"), std::string::npos);
  EXPECT_EQ(row0.rfind("0," + st.runs[0].id + ",a,1,", 0), 0u) << row0;
  EXPECT_NE(row0.find(",7.5,1,1.5,1,"), std::string::npos) << row0;
  // Never settled: empty settle time, settled = 0, empty steady RMS.
  EXPECT_NE(row1.find(",,0,1.5,1,,0.3,,"), std::string::npos) << row1;
  EXPECT_EQ(row3.rfind("3," + st.runs[3].id + ",\"b,c\",2,", 0), 0u) << row3;
}

TEST(SweepReference, ShippedReferenceIsCurrentAndParses) {
  const std::string path =
      std::string(FORMSIM_SOURCE_DIR) + "/config/studies/reference_study.ini";
  std::ifstream f(path, std::ios::binary);
  ASSERT_TRUE(f) << path;
  std::ostringstream shipped, now;
  shipped << f.rdbuf();
  writeStudyReference(now);
  EXPECT_EQ(shipped.str(), now.str())
      << "regenerate: formsim-sweep --write-reference "
         "config/studies/reference_study.ini";
  const auto st = loadStudy(path);
  EXPECT_EQ(st.runs.size(), 12u);
  EXPECT_EQ(st.grid.size(), 2u);
}

TEST(SweepReference, ShippedStudiesParse) {
  const std::string dir = std::string(FORMSIM_SOURCE_DIR) + "/config/studies/";
  EXPECT_EQ(loadStudy(dir + "estimator_noise.ini").runs.size(), 120u);
  // The link-fault studies: every cell validates against the scenario
  // loader (loss, latency + jitter, blackout windows, an empty one too).
  for (const char* file : {"packet_loss.ini", "latency.ini", "blackout.ini"})
    EXPECT_GT(loadStudy(dir + file).runs.size(), 0u) << file;
}

TEST_F(StudyFiles, StudyNameIsConfinedToTheOutputRoot) {
  for (const char* bad : {"../../x", "/tmp/x", "a/b", ".hidden", "..", "a b",
                          "x;y", "caf\xc3\xa9"}) {
    const auto e = errorOf(study(std::string("name = ") + bad +
                                 "\nseeds = 1\n[grid]\nlink.rate_hz = 10\n"));
    EXPECT_EQ(e.section(), "study") << e.what();
    EXPECT_EQ(e.key(), "name") << e.what();
    EXPECT_NE(std::string(e.what()).find("[A-Za-z0-9_.-]"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(loadStudy(study("name = ok_name-1.2\nseeds = 1\n")).study.name,
            "ok_name-1.2");
  EXPECT_TRUE(validStudyName("a.b"));
  EXPECT_FALSE(validStudyName(""));
  EXPECT_FALSE(validStudyName(std::string(101, 'a')));
}

TEST_F(StudyFiles, BaseMustBeABoundedRegularFile) {
  for (const char* dev : {"/dev/zero", "/dev/null"}) {
    const auto e = errorOf(write(
        "dev.ini", std::string("[study]\nbase = ") + dev + "\nseeds = 1\n"));
    EXPECT_EQ(e.key(), "base") << e.what();
    EXPECT_NE(std::string(e.what()).find(dev), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("regular"), std::string::npos)
        << e.what();
  }
  ASSERT_EQ(::mkfifo((dir_ / "fifo.ini").c_str(), 0600), 0);
  const auto e =
      errorOf(write("f.ini", "[study]\nbase = fifo.ini\nseeds = 1\n"));
  EXPECT_EQ(e.key(), "base") << e.what();
  // The study file itself too.
  const auto e2 = errorOf("/dev/zero");
  EXPECT_NE(std::string(e2.what()).find("/dev/zero"), std::string::npos);
}

TEST_F(StudyFiles, ChildrenDieWithTheParent) {
  // A parent running a slow study with 2 jobs is SIGKILLed: its children
  // (PR_SET_PDEATHSIG) must be gone shortly after.
  write("scen/slow.ini",
        "[scenario]\nduration_s = 100000\nfollowers = fa\n[fa]\n"
        "x_m = -1\n");
  const std::string st =
      write("slow_study.ini",
            "[study]\nbase = scen/slow.ini\nseeds = 1..2\n[report]\n"
            "plots = false\n");
  const std::string out = (dir_ / "out").string();
  const pid_t parent = fork();
  ASSERT_GE(parent, 0);
  if (parent == 0) {
    const std::string app = FORMSIM_SWEEP_APP;
    std::vector<char*> argv{
        const_cast<char*>(app.c_str()), const_cast<char*>(st.c_str()),
        const_cast<char*>("--jobs"),    const_cast<char*>("2"),
        const_cast<char*>("--quiet"),   const_cast<char*>("--out"),
        const_cast<char*>(out.c_str()), nullptr};
    execv(app.c_str(), argv.data());
    _exit(127);
  }
  // Wait for the two children to exist.
  const auto childrenOf = [](pid_t p) {
    std::vector<pid_t> kids;
    for (const auto& e : fs::directory_iterator("/proc")) {
      const std::string n = e.path().filename().string();
      if (n.find_first_not_of("0123456789") != std::string::npos) continue;
      std::ifstream f(e.path() / "stat");
      std::string stat((std::istreambuf_iterator<char>(f)), {});
      const auto rp = stat.rfind(')');
      if (rp == std::string::npos) continue;
      std::istringstream is(stat.substr(rp + 2));
      char state;
      pid_t ppid = 0;
      is >> state >> ppid;
      if (ppid == p && state != 'Z') kids.push_back(std::stoi(n));
    }
    return kids;
  };
  std::vector<pid_t> kids;
  for (int i = 0; i < 200 && kids.size() < 2; ++i) {
    ::usleep(50000);
    kids = childrenOf(parent);
  }
  ASSERT_EQ(kids.size(), 2u) << "the sweep did not start its runs";
  ASSERT_EQ(::kill(parent, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(parent, &status, 0), parent);
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    gone = true;
    for (pid_t k : kids) {
      std::ifstream f("/proc/" + std::to_string(k) + "/stat");
      std::string stat((std::istreambuf_iterator<char>(f)), {});
      const auto rp = stat.rfind(')');
      if (f && rp != std::string::npos && stat[rp + 2] != 'Z') gone = false;
    }
    if (!gone) ::usleep(50000);
  }
  EXPECT_TRUE(gone) << "children outlived the killed parent";
  for (pid_t k : kids) ::kill(k, SIGKILL);  // never leave them running
}

namespace {
/// The lines of report.gp's data block `name` ("x mean lo hi" each).
std::vector<std::vector<double>> gpBlock(const std::string& gp,
                                         const std::string& name) {
  std::vector<std::vector<double>> rows;
  std::istringstream is(gp.substr(gp.find(name + " << EOD\n")));
  std::string line;
  std::getline(is, line);
  while (std::getline(is, line) && line != "EOD") {
    std::istringstream ls(line);
    std::vector<double> row;
    for (double v; ls >> v;) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}

std::string slurpFile(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Records for every run of `st`: a's RMS error grows with the run index.
std::vector<RunRecord> records(const Study& st) {
  std::vector<RunRecord> recs;
  for (std::size_t i = 0; i < st.runs.size(); ++i) {
    recs.push_back(record(5.0, 7.5));
    recs.back().followers[0].rms_error_m = 0.1 + 0.01 * double(i);
  }
  return recs;
}

/// With gnuplot on PATH, the report's PNG `name` was made.
void expectPng(bool plotted, const fs::path& png) {
  if (!formsim::programOnPath("gnuplot")) return;
  EXPECT_TRUE(plotted);
  ASSERT_TRUE(fs::is_regular_file(png)) << png;
  EXPECT_EQ(slurpFile(png).substr(0, 8), "\x89PNG\r\n\x1a\n") << png;
}
}  // namespace

TEST_F(StudyFiles, CategoricalXPlotsPointsWithErrorBars) {
  const auto st = loadStudy(
      study("seeds = 1, 2\n[grid]\nfollowers.estimator = svsf, ekf, raw\n"
            "[report]\nmetrics = rms_error_m\n"));
  const fs::path out = dir_ / "out_cat";
  fs::create_directories(out);
  const bool plotted = writeReport(st, records(st), out.string());
  const std::string gp = slurpFile(out / "report.gp");
  // The names at 0, 1, 2 as tics; points with error bars, nothing between.
  EXPECT_NE(gp.find("set xrange [-0.5:2.5]\nset xtics ('svsf' 0, 'ekf' 1, "
                    "'raw' 2) noenhanced\n"),
            std::string::npos)
      << gp;
  EXPECT_NE(gp.find("$m0p0l0 using 1:2:3:4 with yerrorbars"), std::string::npos)
      << gp;
  for (const char* line :
       {"filledcurves", "linespoints", "with lines", "set style fill"})
    EXPECT_EQ(gp.find(line), std::string::npos) << line << "\n" << gp;
  // One point per name: the mean of its two seeds inside its 95 % CI.
  const auto rows = gpBlock(gp, "$m0p0l0");
  ASSERT_EQ(rows.size(), 3u) << gp;
  for (std::size_t x = 0; x < 3; ++x) {
    ASSERT_EQ(rows[x].size(), 4u);
    EXPECT_EQ(rows[x][0], double(x));
    EXPECT_LT(rows[x][2], rows[x][1]);
    EXPECT_GT(rows[x][3], rows[x][1]);
  }
  expectPng(plotted, out / "rms_error_m.png");
}

TEST_F(StudyFiles, CategoricalXWithLinesSetsTheirPointsSideBySide) {
  const auto st = loadStudy(
      study("seeds = 1\n[grid]\nfollowers.estimator = svsf, raw\n"
            "followers.controller = lyapunov, feedback_linearization\n"
            "[report]\nmetrics = rms_error_m\n"));
  const fs::path out = dir_ / "out_cat2";
  fs::create_directories(out);
  const bool plotted = writeReport(st, records(st), out.string());
  const std::string gp = slurpFile(out / "report.gp");
  for (const char* block : {"$m0p0l0", "$m0p0l1"})
    EXPECT_NE(gp.find(std::string(block) + " using 1:2:3:4 with yerrorbars"),
              std::string::npos)
        << gp;
  EXPECT_EQ(gp.find("filledcurves"), std::string::npos) << gp;
  // Each category's two lines 0.15 apart around it.
  const auto l0 = gpBlock(gp, "$m0p0l0"), l1 = gpBlock(gp, "$m0p0l1");
  ASSERT_EQ(l0.size(), 2u);
  ASSERT_EQ(l1.size(), 2u);
  for (std::size_t x = 0; x < 2; ++x) {
    EXPECT_DOUBLE_EQ(l0[x][0], double(x) - 0.075);
    EXPECT_DOUBLE_EQ(l1[x][0], double(x) + 0.075);
  }
  expectPng(plotted, out / "rms_error_m.png");
}

TEST_F(StudyFiles, NumericXPlotsALineWithItsBand) {
  const auto st = loadStudy(
      study("seeds = 1, 2\n[grid]\nlink.position_noise_m = 0.1, 0, 0.05\n"
            "[report]\nmetrics = rms_error_m\n"));
  const fs::path out = dir_ / "out_num";
  fs::create_directories(out);
  const bool plotted = writeReport(st, records(st), out.string());
  const std::string gp = slurpFile(out / "report.gp");
  EXPECT_NE(gp.find("$m0p0l0 using 1:3:4 with filledcurves"), std::string::npos)
      << gp;
  EXPECT_NE(gp.find("$m0p0l0 using 1:2 with linespoints"), std::string::npos)
      << gp;
  EXPECT_NE(gp.find("set style fill transparent solid 0.2 noborder\n"),
            std::string::npos);
  EXPECT_EQ(gp.find("yerrorbars"), std::string::npos) << gp;
  EXPECT_EQ(gp.find("set xtics"), std::string::npos) << gp;
  // At the values themselves, in increasing order.
  const auto rows = gpBlock(gp, "$m0p0l0");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0][0], 0.0);
  EXPECT_EQ(rows[1][0], 0.05);
  EXPECT_EQ(rows[2][0], 0.1);
  expectPng(plotted, out / "rms_error_m.png");
}

// --- Bounds (#29): seeds, counts and ranges checked before anything runs;
// run files read as untrusted input; --jobs capped.

namespace {
constexpr std::int64_t kTop = std::numeric_limits<std::int64_t>::max();

/// `fn`'s result, computed in a child process with bounded memory (1 GiB
/// more than now, unless under ASan) and 20 s of time, so that code that
/// would exhaust memory or hang fails the test instead: "killed by signal
/// N" (a hang), "exception: ..." (e.g. std::bad_alloc).
std::string inChild(const std::function<std::string()>& fn) {
  int fds[2];
  if (::pipe(fds) != 0) return "no pipe";
  const pid_t pid = fork();
  if (pid < 0) return "no fork";
  if (pid == 0) {
    ::close(fds[0]);
#ifndef __SANITIZE_ADDRESS__
    long pages = 0;
    std::ifstream("/proc/self/statm") >> pages;
    const rlim_t cap = static_cast<rlim_t>(pages) * ::sysconf(_SC_PAGESIZE) +
                       (rlim_t{1} << 30);
    const rlimit rl{cap, cap};
    ::setrlimit(RLIMIT_AS, &rl);
#endif
    ::alarm(20);
    std::string r;
    try {
      r = fn();
    } catch (const std::exception& e) {
      r = std::string("exception: ") + e.what();
    }
    if (::write(fds[1], r.data(), r.size()) < 0) _exit(1);
    _exit(0);
  }
  ::close(fds[1]);
  std::string r;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;)
    if (n > 0) r.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFSIGNALED(status))
    return "killed by signal " + std::to_string(WTERMSIG(status));
  return r;
}

std::string joined(const std::vector<std::int64_t>& seeds) {
  std::string s;
  for (const auto v : seeds) s += (s.empty() ? "" : " ") + std::to_string(v);
  return s;
}

/// loadFinished on `run`, in a child: "finished", "not finished", or
/// "error: <what>" for an InputError.
std::string resumeOutcome(const std::string& out, const Run& run) {
  return inChild([&]() -> std::string {
    try {
      return loadFinished(out, run) ? "finished" : "not finished";
    } catch (const InputError& e) {
      return std::string("error: ") + e.what();
    }
  });
}
}  // namespace

TEST(SweepSeeds, TopOfTheRangeWithoutOverflow) {
  // Was an endless loop (the seed counter wrapped) exhausting memory.
  EXPECT_EQ(
      inChild([] { return joined(parseSeeds(std::to_string(kTop), "s")); }),
      std::to_string(kTop));
  EXPECT_EQ(inChild([] {
              return joined(
                  parseSeeds("9223372036854775806..9223372036854775807", "s"));
            }),
            "9223372036854775806 9223372036854775807");
  // Past the top, and too many: errors naming the limit.
  for (const char* bad :
       {"9223372036854775808", "1..9223372036854775808", "0..100000",
        "0..9223372036854775807", "1, 5..100004"}) {
    try {
      parseSeeds(bad, "study.ini");
      ADD_FAILURE() << "accepted seeds '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_EQ(e.key(), "seeds");
      EXPECT_EQ(e.value(), bad);
      EXPECT_NE(e.expected().find("from 0 to 9223372036854775807"),
                std::string::npos)
          << e.what();
      EXPECT_NE(e.expected().find("at most 100000 seeds"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(parseSeeds("0..99999", "s").size(), kMaxRuns);
}

TEST_F(StudyFiles, ConsecutiveSeedsEndAtTheLargestSeed) {
  // Was: seeds wrapped to a negative one, run after two had run.
  const auto path = study("seed_count = 3\nfirst_seed = 9223372036854775806\n");
  const auto e = errorOf(path);
  EXPECT_EQ(e.where(), path);
  EXPECT_EQ(e.section(), "study");
  EXPECT_EQ(e.key(), "first_seed") << e.what();
  EXPECT_EQ(e.value(), "9223372036854775806");
  EXPECT_NE(e.expected().find("at most 9223372036854775805"), std::string::npos)
      << e.what();
  EXPECT_NE(e.expected().find("9223372036854775807"), std::string::npos);
  const auto st =
      loadStudy(study("seed_count = 3\nfirst_seed = 9223372036854775805\n"));
  EXPECT_EQ(st.seeds, (std::vector<std::int64_t>{kTop - 2, kTop - 1, kTop}));
  const auto e2 = errorOf(study("seed_count = 100001\n"));
  EXPECT_EQ(e2.key(), "seed_count");
  EXPECT_NE(e2.expected().find("[0, 100000]"), std::string::npos) << e2.what();
}

TEST_F(StudyFiles, StudySizeIsBoundedBeforeAnyCellIsChecked) {
  // Runs: cells x seeds at most kMaxRuns.
  const auto e =
      errorOf(study("seeds = 0..99999\n[grid]\nlink.rate_hz = 10, 20\n"));
  EXPECT_EQ(e.section(), "study");
  EXPECT_EQ(e.key(), "seeds");
  EXPECT_EQ(e.value(), "0..99999");
  EXPECT_NE(e.expected().find("at most 100000 runs"), std::string::npos)
      << e.what();
  EXPECT_NE(e.expected().find("2 x 100000 = 200000"), std::string::npos)
      << e.what();
  EXPECT_EQ(
      errorOf(study("seed_count = 50001\n[grid]\nlink.rate_hz = 10, 20\n"))
          .key(),
      "seed_count");
  EXPECT_EQ(loadStudy(study("seeds = 0..99999\n")).runs.size(), kMaxRuns);
  // Cells: the product checked axis by axis (never overflowing), named at
  // the key that takes it past kMaxCells (2^14 > 10000), before any cell
  // is checked against the scenario (a1.k is no scenario key).
  std::string grid = "seeds = 1\n[grid]\n";
  for (int a = 1; a <= 70; ++a) grid += "a" + std::to_string(a) + ".k = 0, 1\n";
  const auto e2 = errorOf(study(grid));
  EXPECT_EQ(e2.section(), "grid");
  EXPECT_EQ(e2.key(), "a14.k") << e2.what();
  EXPECT_NE(e2.expected().find("at most 10000 cells"), std::string::npos)
      << e2.what();
  // One axis of 10001 values (its first one invalid: the limit comes first).
  std::string values = "-1";
  for (int v = 1; v <= 10000; ++v) values += ", " + std::to_string(v);
  const auto e3 =
      errorOf(study("seeds = 1\n[grid]\nlink.rate_hz = " + values + "\n"));
  EXPECT_EQ(e3.key(), "link.rate_hz");
  EXPECT_NE(e3.expected().find("at most 10000 values"), std::string::npos)
      << e3.what();
  // Counted before they are split: 16 MiB of commas is no 16 M strings.
  const auto e4 = errorOf(study(
      "seeds = 1\n[grid]\nlink.rate_hz = " + std::string(1 << 20, ',') + "\n"));
  EXPECT_NE(e4.expected().find("this key has 1048577"), std::string::npos)
      << e4.what();
  // The reference study states the limits.
  std::ostringstream ref;
  writeStudyReference(ref);
  for (const char* limit : {"integers from 0 to 9223372036854775807",
                            "at most 100000 seeds", "valid: in [0, 100000]",
                            "At most 10000 cells, and at most 100000 runs"})
    EXPECT_NE(ref.str().find(limit), std::string::npos) << limit;
}

TEST_F(StudyFiles, BadRunFilesAreNamedNotReadWhole) {
  const auto st = loadStudy(study("seeds = 1\n"));
  const std::string out = (dir_ / "out").string();
  const formsim::sweep::Run& run = st.runs[0];
  const fs::path rdir = runDir(out, run), file = rdir / "result.json";
  const auto reset = [&] {
    fs::remove_all(rdir);
    fs::create_directories(rdir);
  };
  const auto expectBad = [&](const char* what, const char* why) {
    const std::string r = resumeOutcome(out, run);
    EXPECT_EQ(r.rfind("error: " + file.string() + ": expected a run record", 0),
              0u)
        << what << ": " << r;
    EXPECT_NE(r.find(why), std::string::npos) << what << ": " << r;
    EXPECT_EQ(r.find('\n'), std::string::npos) << what << ": " << r;
  };
  reset();
  fs::create_symlink("/dev/zero", file);
  expectBad("a link to /dev/zero", "this is a device");
  reset();
  std::ofstream(file).put('{');
  fs::resize_file(file, 3ull << 30);  // sparse: 3 GiB, no blocks
  expectBad("3 GiB sparse", "this one has 3221225472 bytes");
  reset();
  ASSERT_EQ(::mkfifo(file.c_str(), 0600), 0);
  expectBad("a FIFO", "this is a FIFO");
  reset();
  std::ofstream(file) << "{\"id\": \"" << run.id << "\", \n\x01";
  expectBad("malformed JSON", "not a run record: [json.exception.parse_error");
  reset();
  std::ofstream(file) << "{\"id\": \"" << run.id << "\"}";
  expectBad("no record", "not a run record");
  reset();
  fs::create_directory(file);
  expectBad("a directory", "this is a directory");
  reset();
  fs::create_symlink("nowhere", file);
  expectBad("a dangling link", "leads nowhere");
  // Not there: not finished. A record of another run: run again. A link to
  // a record elsewhere in the study's directory: finished.
  reset();
  EXPECT_EQ(resumeOutcome(out, run), "not finished");
  RunRecord rec = record(1.0, 2.0);
  rec.id = run.id;
  rec.key = "another key";
  std::ofstream(file) << recordToJson(rec);
  EXPECT_EQ(resumeOutcome(out, run), "not finished");
  reset();
  rec.key = run.key;
  std::ofstream(fs::path(out) / "kept.json") << recordToJson(rec);
  fs::create_symlink("../../kept.json", file);
  EXPECT_EQ(resumeOutcome(out, run), "finished");
  // A record the sweep could not read back is never written.
  rec.key = std::string(kMaxRunFileBytes, 'k');
  EXPECT_THROW(saveRecord(out, rec), std::runtime_error);
}

TEST_F(StudyFiles, ResumeStopsAtABadRunFileNamingIt) {
  const std::string st_path = study(
      "seeds = 1, 2\n[fixed]\nscenario.duration_s = 1\n"
      "scenario.backend = kinematic\n[report]\nplots = false\n");
  const std::string out = (dir_ / "out").string(), app = FORMSIM_SWEEP_APP;
  const std::vector<std::string> argv{app, st_path, "--quiet", "--jobs",
                                      "2", "--out", out};
  ASSERT_EQ(formsim::test::run(argv, "sweep_first").code, 0);
  const auto st = loadStudy(st_path);
  const fs::path bad = fs::path(runDir(out, st.runs[0])) / "result.json";
  const fs::path gone = fs::path(runDir(out, st.runs[1])) / "result.json";
  std::ofstream(bad, std::ios::trunc) << "{\"id\": ";
  fs::remove(gone);
  const auto r = formsim::test::run(argv, "sweep_resume");
  EXPECT_EQ(r.code, 2) << r.err;
  // One line, naming the file; nothing ran (the missing run is missing).
  EXPECT_EQ(r.err.rfind("formsim-sweep: error: " + bad.string() + ": ", 0), 0u)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(gone));
}

TEST_F(StudyFiles, JobsAreCapped) {
  const std::string st_path = study(
      "seeds = 1\n[fixed]\nscenario.duration_s = 1\n"
      "scenario.backend = kinematic\n[report]\nplots = false\n");
  const std::string out = (dir_ / "out").string(), app = FORMSIM_SWEEP_APP;
  const auto r = formsim::test::run(
      {app, st_path, "--quiet", "--jobs", "257", "--out", out}, "jobs_257");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(
      r.err.find("--jobs: '257': expected a number of jobs from 1 to 256"),
      std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(out)) << "ran with --jobs 257";
  EXPECT_EQ(kMaxJobs, 256u);
  const auto ok = formsim::test::run(
      {app, st_path, "--quiet", "--jobs", "256", "--out", out}, "jobs_256");
  EXPECT_EQ(ok.code, 0) << ok.err;
}
