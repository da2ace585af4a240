// formsim-compare on hand-made run directories: the stuck and deadlock
// columns taken from summary.json (empty where a summary lacks them), cells
// escaped so that no label or robot name breaks comparison.csv (RFC 4180)
// or comparison.md, and summary.json / metrics.csv read with a bound (a
// larger file is exit 2, nothing written).
#include <sys/stat.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace fs = std::filesystem;
using formsim::test::onPath;
using formsim::test::run;
using formsim::test::scratch;
using formsim::test::slurp;

namespace {

const std::string kCompare = FORMSIM_COMPARE_APP;
constexpr std::uintmax_t kCap = 64ull << 20;  // compare.h's cap

/// A follower's record as formsim writes it in summary.json.
nlohmann::json follower(const std::string& name, bool with_stuck) {
  nlohmann::json f = {{"name", name},
                      {"leader", "leader"},
                      {"controller", "lyapunov"},
                      {"estimator", "svsf"},
                      {"settle_threshold_m", 0.05},
                      {"settle_time_s", 4.5},
                      {"rms_error_m", 0.125},
                      {"steady_rms_error_m", 0.01},
                      {"max_error_m", 1.0},
                      {"final_error_m", 0.002},
                      {"rms_heading_error_rad", 0.25},
                      {"steady_rms_heading_error_rad", 0.1},
                      {"min_clearance_m", 0.75},
                      {"min_wall_clearance_m", 0.75},
                      {"min_robot_clearance_m", nullptr},
                      {"collisions", 0}};
  if (with_stuck) {
    f["stuck_time_s"] = 12.5;
    f["deadlocks"] = 2;
    f["deadlock_time_s"] = 3.25;
  }
  return f;
}

nlohmann::json deadlock(const std::string& follower,
                        const std::string& filter) {
  return {{"t_s", 10.0},      {"blocked_since_s", 8.0}, {"follower", follower},
          {"filter", filter}, {"duration_s", 1.5},      {"x_m", 1.0},
          {"y_m", 2.0},       {"error_m", 0.5}};
}

/// A run directory: summary.json as given, metrics.csv with a few samples
/// of robot "fol".
fs::path runDir(const std::string& name, const nlohmann::json& summary) {
  const fs::path d = scratch(name);
  fs::create_directories(d);
  std::ofstream(d / "summary.json") << summary.dump(2) << "\n";
  std::ofstream m(d / "metrics.csv");
  m << "t_s,robot,error_m,theta_e_rad,v_mps,w_radps\n";
  for (int k = 0; k <= 20; ++k)
    m << 0.5 * k << ",fol," << 1.0 / (1 + k) << ",0.1,0.2,0.05\n";
  return d;
}

/// A summary.json of scenario "hand_made"; without `deadlocks` if null.
nlohmann::json summaryOf(const std::vector<nlohmann::json>& followers,
                         const nlohmann::json& deadlocks) {
  nlohmann::json s;
  s["scenario"] = "hand_made";
  s["followers"] = followers;
  if (!deadlocks.is_null()) s["deadlocks"] = deadlocks;
  return s;
}

nlohmann::json events(const std::vector<nlohmann::json>& e) { return e; }

/// RFC 4180 records of `text`.
std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"')
        cell += text[++i];
      else if (c == '"')
        quoted = false;
      else
        cell += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',' || c == '\n') {
      row.push_back(cell);
      cell.clear();
      if (c == '\n') rows.push_back(row), row.clear();
    } else {
      cell += c;
    }
  }
  return rows;
}

/// comparison.csv's records as maps from column name to cell.
std::vector<std::map<std::string, std::string>> csvMaps(const fs::path& f) {
  const auto rows = parseCsv(slurp(f));
  std::vector<std::map<std::string, std::string>> out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    EXPECT_EQ(rows[r].size(), rows[0].size()) << "row " << r;
    std::map<std::string, std::string> m;
    for (std::size_t k = 0; k < rows[0].size() && k < rows[r].size(); ++k)
      m[rows[0][k]] = rows[r][k];
    out.push_back(m);
  }
  return out;
}

/// The '|' of a Markdown table line that separate cells (not "\|").
std::size_t cellBars(const std::string& line) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < line.size(); ++i)
    if (line[i] == '|' && (i == 0 || line[i - 1] != '\\')) ++n;
  return n;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream is(text);
  for (std::string l; std::getline(is, l);) v.push_back(l);
  return v;
}

/// Exit code formsim-compare gives when every input is good: 0, or 1
/// without gnuplot (the tables written anyway).
int goodExit() { return onPath("gnuplot") ? 0 : 1; }

}  // namespace

TEST(CompareTable, StuckAndDeadlockColumnsFromTheSummary) {
  const fs::path a =
      runDir("tab_a",
             summaryOf({follower("fa", true), follower("fb", true)},
                       events({deadlock("fa", "cbf"), deadlock("fa", "apf"),
                               deadlock("fa", "cbf"), deadlock("fc", "apf")})));
  // Written before formsim recorded deadlocks: no such fields at all.
  const fs::path b =
      runDir("tab_b", summaryOf({follower("fa", false)}, nullptr));
  const fs::path o = scratch("tab_out");
  const auto r = run({kCompare, a.string(), b.string(), "--out", o.string(),
                      "--label", "new", "--label", "old"},
                     "tab");
  ASSERT_EQ(r.code, goodExit()) << r.err;
  const auto rows = csvMaps(o / "comparison.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].at("follower"), "fa");
  EXPECT_EQ(rows[0].at("stuck_time_s"), "12.5");
  EXPECT_EQ(rows[0].at("deadlocks"), "2");
  EXPECT_EQ(rows[0].at("deadlock_time_s"), "3.25");
  EXPECT_EQ(rows[0].at("deadlock_filters"), "cbf apf");
  // fb: figures, but no deadlock event of its own.
  EXPECT_EQ(rows[1].at("stuck_time_s"), "12.5");
  EXPECT_EQ(rows[1].at("deadlock_filters"), "");
  for (const char* k :
       {"stuck_time_s", "deadlocks", "deadlock_time_s", "deadlock_filters"})
    EXPECT_EQ(rows[2].at(k), "") << k;
  EXPECT_EQ(rows[2].at("rms_error_m"), "0.125");
  const auto md = lines(slurp(o / "comparison.md"));
  ASSERT_EQ(md.size(), 5u);
  EXPECT_NE(md[0].find("| collisions | stuck [s] | deadlocks | deadlock "
                       "time [s] | deadlock filters |"),
            std::string::npos)
      << md[0];
  EXPECT_NE(md[2].find("| 0 | 12.50 | 2 | 3.25 | cbf apf |"), std::string::npos)
      << md[2];
  EXPECT_NE(md[4].find("| 0 |  |  |  |  |"), std::string::npos) << md[4];
}

TEST(CompareTable, LabelsAndNamesCannotBreakTheTables) {
  const std::string label = "L,1 \"q\" |x\ny\r";
  const std::string name = "f|1,\"z\"\r\nw";
  const fs::path a = runDir(
      "esc_a",
      summaryOf({follower(name, true)}, events({deadlock(name, "a|b,c")})));
  const fs::path o = scratch("esc_out");
  const auto r =
      run({kCompare, a.string(), "--out", o.string(), "--label", label}, "esc");
  ASSERT_EQ(r.code, goodExit()) << r.err;
  // comparison.csv: RFC 4180 gives back the very text.
  const std::string csv = slurp(o / "comparison.csv");
  EXPECT_NE(csv.find("\"L,1 \"\"q\"\" |x\ny\r\""), std::string::npos) << csv;
  const auto rows = csvMaps(o / "comparison.csv");
  ASSERT_EQ(rows.size(), 1u) << csv;
  EXPECT_EQ(rows[0].at("run"), label);
  EXPECT_EQ(rows[0].at("follower"), name);
  EXPECT_EQ(rows[0].at("deadlock_filters"), "a|b,c");
  EXPECT_EQ(rows[0].at("deadlocks"), "2");
  // comparison.md: one line per row, as many cells as the header.
  const auto md = lines(slurp(o / "comparison.md"));
  ASSERT_EQ(md.size(), 3u) << slurp(o / "comparison.md");
  EXPECT_EQ(cellBars(md[2]), cellBars(md[0])) << md[2];
  EXPECT_EQ(cellBars(md[1]), cellBars(md[0])) << md[1];
  EXPECT_EQ(
      md[2].rfind("| L,1 \"q\" \\|x y  | hand_made | f\\|1,\"z\"  w |", 0), 0u)
      << md[2];
  EXPECT_NE(md[2].find("| a\\|b,c |"), std::string::npos) << md[2];
}

TEST(CompareInput, OversizedFilesExitTwoAndWriteNothing) {
  for (const char* file : {"summary.json", "metrics.csv"}) {
    const fs::path a =
        runDir("big_a", summaryOf({follower("fa", true)}, nullptr));
    // Sparse: a byte past the cap costs no disk.
    fs::resize_file(a / file, kCap + 1);
    const fs::path o = scratch("big_out");
    const auto r = run({kCompare, a.string(), "--out", o.string()}, "big");
    EXPECT_EQ(r.code, 2) << file << "\n" << r.err;
    EXPECT_NE(r.err.find((a / file).string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("at most 64 MiB"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(std::to_string(kCap + 1) + " bytes"),
              std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(o)) << file;
  }
}

TEST(CompareInput, BadSummariesExitTwoAndWriteNothing) {
  struct Case {
    std::string name;
    std::string says;
  };
  const std::vector<Case> cases{
      {"fifo", "regular file"},
      {"deadlocks", "deadlocks = '7': expected an array of deadlock events"},
      {"filter", "formsim's summary.json"},
      {"stuck", "formsim's summary.json"},
  };
  for (const auto& c : cases) {
    auto fol = follower("fa", true);
    nlohmann::json dl = nlohmann::json::array();
    if (c.name == "filter") {
      dl.push_back(deadlock("fa", "x"));
      dl[0]["filter"] = 3;
    }
    if (c.name == "stuck") fol["stuck_time_s"] = "long";
    nlohmann::json summary = summaryOf({fol}, dl);
    if (c.name == "deadlocks") summary["deadlocks"] = 7;
    const fs::path a = runDir("bad_" + c.name, summary);
    if (c.name == "fifo") {
      fs::remove(a / "summary.json");
      ASSERT_EQ(::mkfifo((a / "summary.json").c_str(), 0600), 0);
    }
    const fs::path o = scratch("bad_out");
    const auto r = run({kCompare, a.string(), "--out", o.string()}, "bad");
    EXPECT_EQ(r.code, 2) << c.name << "\n" << r.err;
    EXPECT_NE(r.err.find((a / "summary.json").string()), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(o)) << c.name;
  }
}

TEST(CompareFigures, LongLabelsAndMarkupReachTheKeyWhole) {
  if (!onPath("gnuplot")) GTEST_SKIP() << "no gnuplot";
  // A label longer than any fixed buffer; a robot name with gnuplot's
  // markup (an '_' would be drawn as a subscript).
  const std::string label(1000, 'x');
  const fs::path a =
      runDir("key_a", summaryOf({follower("fa", true)}, nullptr));
  {
    std::ofstream m(a / "metrics.csv");
    m << "t_s,robot,error_m,theta_e_rad,v_mps,w_radps\n0,fol_1,1,0,0,0\n"
         "1,fol_1,0.5,0,0,0\n";
  }
  const fs::path o = scratch("key_out");
  const auto r =
      run({kCompare, a.string(), "--out", o.string(), "--label", label}, "key");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string gp = slurp(o / "compare.gp");
  EXPECT_NE(gp.find("title '" + label + "'"), std::string::npos);
  EXPECT_NE(gp.find("title 'fol\\_1'"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(o / "compare_errors.png"));
}
