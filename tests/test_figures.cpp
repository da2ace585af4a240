// Figures fit for a paper (issue #12, items 3-6): every plot as PNG, PDF
// and SVG with aligned time axes, the settle threshold and times, the
// Burger's limits, curves decimated per pixel column without losing a peak;
// formation.gif of full frames from t = 0; formsim-compare overlaying runs.
#include <gif_lib.h>
#include <png.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "formsim/io/plots.h"
#include "test_util.h"

namespace fs = std::filesystem;
using formsim::test::onPath;
using formsim::test::run;
using formsim::test::scratch;
using formsim::test::slurp;

namespace {

const std::string kApp = FORMSIM_APP;
const std::string kCompare = FORMSIM_COMPARE_APP;
const std::string kSrc = FORMSIM_SOURCE_DIR;
const std::string kSeed = kSrc + "/config/seed_rounded_lyapunov.ini";

/// Per column of [t0, t1] over `cols` columns: (min, max) of y.
std::vector<std::pair<double, double>> columnRanges(
    const std::vector<double>& t, const std::vector<double>& y,
    const std::vector<std::size_t>& idx, double t0, double t1,
    std::size_t cols) {
  std::vector<std::pair<double, double>> r(cols, {1e300, -1e300});
  for (std::size_t k : idx) {
    auto c = static_cast<std::size_t>(
        std::clamp(std::floor((t[k] - t0) / (t1 - t0) * double(cols)), 0.0,
                   double(cols - 1)));
    r[c].first = std::min(r[c].first, y[k]);
    r[c].second = std::max(r[c].second, y[k]);
  }
  return r;
}

std::vector<std::size_t> all(std::size_t n) {
  std::vector<std::size_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i;
  return v;
}

/// Well-formed XML, minimal check: every element closed in order, quoted
/// attributes, declarations and comments skipped.
bool wellFormedXml(const std::string& s, std::string& why) {
  std::vector<std::string> stack;
  std::size_t i = 0, roots = 0;
  while ((i = s.find('<', i)) != std::string::npos) {
    if (s.compare(i, 4, "<!--") == 0) {
      const auto e = s.find("-->", i);
      if (e == std::string::npos) return why = "open comment", false;
      i = e + 3;
      continue;
    }
    if (s.compare(i, 9, "<![CDATA[") == 0) {
      const auto e = s.find("]]>", i);
      if (e == std::string::npos) return why = "open CDATA", false;
      i = e + 3;
      continue;
    }
    if (s.compare(i, 2, "<?") == 0 || s.compare(i, 2, "<!") == 0) {
      const auto e = s.find('>', i);
      if (e == std::string::npos) return why = "open declaration", false;
      i = e + 1;
      continue;
    }
    // A tag: find its end outside quotes.
    std::size_t j = i + 1;
    char q = 0;
    for (; j < s.size(); ++j) {
      if (q) {
        if (s[j] == q) q = 0;
      } else if (s[j] == '"' || s[j] == '\'') {
        q = s[j];
      } else if (s[j] == '>') {
        break;
      } else if (s[j] == '<') {
        return why = "'<' inside a tag at " + std::to_string(j), false;
      }
    }
    if (j >= s.size()) return why = "unterminated tag", false;
    std::string tag = s.substr(i + 1, j - i - 1);
    const bool closing = !tag.empty() && tag[0] == '/';
    const bool empty = !tag.empty() && tag.back() == '/';
    std::string name = tag.substr(closing ? 1 : 0);
    name = name.substr(0, name.find_first_of(" \t\r\n/"));
    if (closing) {
      if (stack.empty() || stack.back() != name)
        return why = "</" + name + "> closes " +
                     (stack.empty() ? "nothing" : stack.back()),
               false;
      stack.pop_back();
    } else if (!empty) {
      if (stack.empty()) ++roots;
      stack.push_back(name);
    }
    i = j + 1;
  }
  if (!stack.empty()) return why = "<" + stack.back() + "> never closed", false;
  if (roots != 1) return why = std::to_string(roots) + " root elements", false;
  return true;
}

bool validPdf(const std::string& s) {
  if (s.compare(0, 5, "%PDF-") != 0) return false;
  const auto e = s.rfind("%%EOF");
  return e != std::string::npos && e + 8 >= s.size();
}

struct GifFrame {
  unsigned left, top, width, height;
};
/// The logical screen size and every image descriptor of a GIF; throws on
/// a malformed stream.
std::vector<GifFrame> gifFrames(const std::string& g, unsigned& w,
                                unsigned& h) {
  const auto u8 = [&](std::size_t i) {
    if (i >= g.size()) throw std::runtime_error("GIF cut short");
    return static_cast<unsigned>(static_cast<unsigned char>(g[i]));
  };
  const auto u16 = [&](std::size_t i) { return u8(i) | (u8(i + 1) << 8); };
  if (g.compare(0, 6, "GIF89a") != 0 && g.compare(0, 6, "GIF87a") != 0)
    throw std::runtime_error("not a GIF");
  w = u16(6);
  h = u16(8);
  std::size_t i = 13;
  if (u8(10) & 0x80) i += 3u << ((u8(10) & 7) + 1);
  const auto skipBlocks = [&](std::size_t& p) {
    while (const unsigned n = u8(p)) p += n + 1;
    ++p;
  };
  std::vector<GifFrame> frames;
  for (;;) {
    const unsigned b = u8(i);
    if (b == 0x3b) break;
    if (b == 0x21) {
      i += 2;
      skipBlocks(i);
    } else if (b == 0x2c) {
      frames.push_back({u16(i + 1), u16(i + 3), u16(i + 5), u16(i + 7)});
      const unsigned flags = u8(i + 9);
      i += 10;
      if (flags & 0x80) i += 3u << ((flags & 7) + 1);
      ++i;  // LZW minimum code size
      skipBlocks(i);
    } else {
      throw std::runtime_error("bad GIF block " + std::to_string(b));
    }
  }
  return frames;
}

std::vector<std::string> onlyPlots(std::vector<std::string> a) {
  for (const char* k :
       {"rawlog", "simplemap", "gridmap", "octomap", "scene3d"}) {
    a.push_back("--set");
    a.push_back(std::string("output.") + k + "=false");
  }
  return a;
}

}  // namespace

TEST(Decimation, KeepsEveryColumnsMinAndMax) {
  const std::size_t n = 20000, cols = 700;
  std::vector<double> t(n), y(n);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (std::size_t k = 0; k < n; ++k) {
    t[k] = 0.01 * double(k);
    y[k] = std::sin(0.05 * t[k]) + noise(rng);
  }
  y[12345] = 5.0;  // one-sample spike
  y[777] = -4.0;   // and a dip
  const auto idx = formsim::io::decimateMinMax(t, y, t.front(), t.back(), cols);
  EXPECT_LE(idx.size(), 2 * cols + 2);
  EXPECT_GE(idx.size(), cols);
  EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
  EXPECT_NE(std::find(idx.begin(), idx.end(), 12345u), idx.end());
  EXPECT_NE(std::find(idx.begin(), idx.end(), 777u), idx.end());
  const auto full = columnRanges(t, y, all(n), t.front(), t.back(), cols);
  const auto kept = columnRanges(t, y, idx, t.front(), t.back(), cols);
  EXPECT_EQ(full, kept);
  EXPECT_EQ(idx.front(), 0u);
  EXPECT_EQ(idx.back(), n - 1);
}

TEST(Decimation, EnvelopeKeepsEachBucketsFirstExtremesAndLastInOrder) {
  // Buckets of 4: the first of equal extremes, NaN kept only as an end,
  // a sample that is two picks kept once, the open bucket included.
  const double nan = std::nan("");
  const std::vector<double> y{3, 1, 5, 1,   nan, 2,   2,   nan, 7,
                              7, 7, 7, nan, nan, nan, nan, 4,   9};
  formsim::io::Envelope env(4);
  for (std::size_t k = 0; k < y.size(); ++k) env.add(double(k), y[k]);
  const std::vector<double> want_t{0, 1, 2, 3, 4, 5, 7, 8, 11, 12, 15, 16, 17};
  EXPECT_EQ(env.times(), want_t);
  const auto v = env.values();
  ASSERT_EQ(v.size(), want_t.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    const double want = y[std::size_t(want_t[k])];
    if (std::isnan(want))
      EXPECT_TRUE(std::isnan(v[k])) << k;
    else
      EXPECT_EQ(v[k], want) << k;
  }
}

TEST(Decimation, EnvelopeKeepsEveryPeakWithinOneColumn) {
  const std::size_t n = 30011, cols = 401;
  std::vector<double> t(n), y(n);
  formsim::io::Envelope env(23);
  for (std::size_t k = 0; k < n; ++k) {
    t[k] = 0.01 * double(k);
    y[k] = std::cos(0.3 * t[k]) * std::exp(-0.01 * t[k]) +
           (k % 997 == 0 ? 2.0 : 0.0);
    env.add(t[k], y[k]);
  }
  const auto et = env.times(), ey = env.values();
  EXPECT_LE(et.size(), 4 * (n / 23 + 1));
  const double t0 = t.front(), t1 = t.back();
  const auto a = columnRanges(t, y, all(n), t0, t1, cols);
  const auto b = columnRanges(
      et, ey, formsim::io::decimateMinMax(et, ey, t0, t1, cols), t0, t1, cols);
  // Every kept sample is a real one.
  for (std::size_t k = 0; k < et.size(); ++k) {
    const auto i = static_cast<std::size_t>(std::lround(et[k] / 0.01));
    ASSERT_EQ(ey[k], y[i]);
  }
  // Each column's range lies within its neighbours' and covers its own
  // but for a bucket's width at its edges: buckets (23 samples) are
  // narrower than columns (75 samples), so a peak moves at most one column.
  for (std::size_t c = 0; c < cols; ++c) {
    const std::size_t lo = c ? c - 1 : 0, hi = std::min(cols - 1, c + 1);
    double mn = 1e300, mx = -1e300;
    for (std::size_t d = lo; d <= hi; ++d) {
      mn = std::min(mn, a[d].first);
      mx = std::max(mx, a[d].second);
    }
    EXPECT_GE(b[c].first, mn);
    EXPECT_LE(b[c].second, mx);
  }
  // The spikes (2.0 every 997 samples) all survive.
  const double top = *std::max_element(ey.begin(), ey.end());
  EXPECT_EQ(top, *std::max_element(y.begin(), y.end()));
  std::size_t spikes = 0;
  for (double v : ey) spikes += v > 1.5;
  EXPECT_GE(spikes, n / 997 - 1);
}

class FiguresRun : public ::testing::Test {
 protected:
  /// One short run of the seed scenario (30 s) per preset, shared, with
  /// every format: the figures checked in their pixels, SVG and PDF.
  static const fs::path& out(const std::string& preset) {
    static std::map<std::string, fs::path> dirs;
    const std::string key = "fig_" + preset;
    auto it = dirs.find(key);
    if (it != dirs.end()) return it->second;
    const fs::path d = scratch(key);
    const auto r = run(onlyPlots({kApp, kSeed, "--out", d.string(), "-q",
                                  "--set", "scenario.duration_s=30", "--set",
                                  "output.animation_frames=12", "--set",
                                  "plots.preset=" + preset, "--set",
                                  "plots.formats=png pdf svg"}),
                       key);
    EXPECT_EQ(r.code, 0) << r.err;
    return dirs.emplace(key, d).first->second;
  }
};

TEST_F(FiguresRun, EveryPlotIsAlsoAValidPdfAndSvg) {
  for (const char* preset : {"screen", "paper"}) {
    const fs::path& d = out(preset);
    for (const auto& base : formsim::io::plotBaseNames()) {
      EXPECT_TRUE(fs::exists(d / (base + ".png"))) << preset << " " << base;
      EXPECT_TRUE(validPdf(slurp(d / (base + ".pdf"))))
          << preset << " " << base;
      std::string why;
      const std::string svg = slurp(d / (base + ".svg"));
      EXPECT_NE(svg.find("<svg"), std::string::npos) << base;
      EXPECT_TRUE(wellFormedXml(svg, why))
          << preset << " " << base << ": " << why;
    }
  }
}

TEST(FiguresXml, TheMinimalCheckRejectsBrokenXml) {
  std::string why;
  EXPECT_TRUE(
      wellFormedXml("<?xml v='1'?><svg a=\"<>\"><g><p/></g></svg>", why))
      << why;
  EXPECT_FALSE(wellFormedXml("<svg><g></svg>", why));
  EXPECT_FALSE(wellFormedXml("<svg><g></g>", why));
  EXPECT_FALSE(wellFormedXml("<svg></svg><svg></svg>", why));
  EXPECT_FALSE(validPdf("%PDF-1.5\n...truncated"));
}

TEST_F(FiguresRun, AnimationHasFullFramesFromTimeZero) {
  {
    unsigned w = 0, h = 0;
    const auto frames = gifFrames(slurp(out("screen") / "formation.gif"), w, h);
    EXPECT_EQ(w, 640u);
    EXPECT_EQ(h, 480u);
    ASSERT_EQ(frames.size(), 13u);  // t = 0 and 12 more
    for (const auto& f : frames) {
      EXPECT_EQ(f.left, 0u);
      EXPECT_EQ(f.top, 0u);
      EXPECT_EQ(f.width, w);
      EXPECT_EQ(f.height, h);
    }
  }
}

TEST_F(FiguresRun, Mp4BesideTheGifOnlyWithFfmpeg) {
  const fs::path d = scratch("fig_mp4");
  const auto r = run(onlyPlots({kApp, kSeed, "--out", d.string(), "--set",
                                "scenario.duration_s=5", "--set",
                                "output.animation_frames=4"}),
                     "fig_mp4");
  ASSERT_EQ(r.code, 0) << r.err;
  if (onPath("ffmpeg")) {
    EXPECT_GT(fs::file_size(d / "formation.mp4"), 0u);
  } else {
    EXPECT_FALSE(fs::exists(d / "formation.mp4"));
    EXPECT_NE(r.err.find("formation.mp4 not made (ffmpeg not on PATH)"),
              std::string::npos)
        << r.err;
  }
}

TEST_F(FiguresRun, Mp4FromTheFfmpegOnPathIsPutInPlaceOrNamedAsFailed) {
  // A stand-in ffmpeg first on PATH: it writes its last argument (the
  // MP4), or fails; the MP4 is committed beside the GIF, or a note says
  // how ffmpeg ended and nothing is left.
  const fs::path bin = scratch("fig_fake_ffmpeg");
  fs::create_directories(bin);
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  ::setenv("PATH", (bin.string() + ":" + saved).c_str(), 1);
  for (const bool works : {true, false}) {
    {
      std::ofstream f(bin / "ffmpeg");
      f << "#!/bin/sh\n";
      f << (works ? "for a; do last=$a; done; printf mp4 > \"$last\"\n"
                  : "exit 3\n");
    }
    fs::permissions(bin / "ffmpeg", fs::perms::owner_all);
    const fs::path d = scratch(works ? "fig_mp4_ok" : "fig_mp4_bad");
    const auto r = run(onlyPlots({kApp, kSeed, "--out", d.string(), "--set",
                                  "scenario.duration_s=5", "--set",
                                  "output.animation_frames=4"}),
                       "fig_mp4_fake");
    ASSERT_EQ(r.code, 0) << r.err;
    if (works) {
      EXPECT_EQ(fs::file_size(d / "formation.mp4"), 3u) << r.err;
    } else {
      EXPECT_FALSE(fs::exists(d / "formation.mp4"));
      EXPECT_NE(r.err.find("formation.mp4 not made (ffmpeg exit 3)"),
                std::string::npos)
          << r.err;
    }
    EXPECT_FALSE(fs::exists(d / "plots.part"));
  }
  ::setenv("PATH", saved.c_str(), 1);
}

TEST(Compare, OverlaysTwoRunsWithTablesAndPlots) {
  const fs::path a = scratch("cmp_a"), b = scratch("cmp_b"),
                 o = scratch("cmp_out");
  for (const auto& [dir, law] :
       {std::pair{a, "lyapunov"}, std::pair{b, "feedback_linearization"}}) {
    std::vector<std::string> args{kApp,
                                  kSeed,
                                  "--out",
                                  dir.string(),
                                  "-q",
                                  "--set",
                                  "scenario.duration_s=15",
                                  "--set",
                                  "output.plots=false"};
    for (const char* f : {"fol1", "fol2", "fol3"}) {
      args.push_back("--set");
      args.push_back(std::string(f) + ".controller=" + law);
    }
    const auto r = run(onlyPlots(args), "cmp_run");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const auto r = run({kCompare, a.string(), b.string(), "--out", o.string(),
                      "--label", "Lyapunov", "--label", "FL"},
                     "cmp");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string md = slurp(o / "comparison.md");
  EXPECT_NE(md.find("| Lyapunov | seed_rounded_lyapunov | fol1 | lyapunov"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| FL | seed_rounded_lyapunov | fol3 | "
                    "feedback_linearization"),
            std::string::npos)
      << md;
  const std::string csv = slurp(o / "comparison.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);  // header + 2 x 3
  for (const char* base : {"compare_errors", "compare_velocity"}) {
    EXPECT_TRUE(fs::exists(o / (std::string(base) + ".png")));
    EXPECT_TRUE(validPdf(slurp(o / (std::string(base) + ".pdf")))) << base;
    std::string why;
    EXPECT_TRUE(wellFormedXml(slurp(o / (std::string(base) + ".svg")), why))
        << base << ": " << why;
  }
  const std::string gp = slurp(o / "compare.gp");
  EXPECT_NE(gp.find("title 'Lyapunov'"), std::string::npos);
  EXPECT_NE(gp.find("title 'FL'"), std::string::npos);
  // Without labels: the scenario names, told apart.
  const fs::path o2 = scratch("cmp_out2");
  ASSERT_EQ(
      run({kCompare, a.string(), b.string(), "--out", o2.string()}, "cmp2")
          .code,
      0);
  EXPECT_NE(slurp(o2 / "comparison.md").find("seed_rounded_lyapunov #2"),
            std::string::npos);
}

TEST(Compare, BadInputExitsTwoAndWritesNothing) {
  const fs::path a = scratch("cmpbad_a"), empty = scratch("cmpbad_empty");
  fs::create_directories(empty);
  const auto r0 = run({kApp, kSeed, "--out", a.string(), "-q", "--set",
                       "scenario.duration_s=2", "--set", "output.plots=false"},
                      "cmpbad_run");
  ASSERT_EQ(r0.code, 0) << r0.err;
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const fs::path o = scratch("cmpbad_out");
  const std::vector<Case> cases{
      {{a.string(), (a / "missing").string(), "--out", o.string()},
       "a formsim output directory"},
      {{a.string(), empty.string(), "--out", o.string()}, "no summary.json"},
      {{a.string(), "--out", (a / "cmp").string()}, "outside every OUTDIR"},
      {{a.string(), "--out", a.string()}, "outside every OUTDIR"},
      {{a.string(), "--out", o.string(), "--label", "x", "--label", "y"},
       "one --label per OUTDIR"},
      {{a.string()}, "--out"},
      {{"--out", o.string()}, "no OUTDIR"},
      {{a.string(), "--out", o.string(), "--bogus"}, "unknown option"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> argv{kCompare};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    const auto r = run(argv, "cmpbad");
    EXPECT_EQ(r.code, 2) << c.says << "\n" << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(o));
    EXPECT_FALSE(fs::exists(a / "cmp"));
    EXPECT_FALSE(fs::exists(a / "comparison.md"));
  }
}

/// A 5 s run of two robots started inside the ROS map's room (4 x 3 m in
/// grey unknown space), only the plots written, without the animation;
/// `settings`: more --set KEY=VALUE.
std::vector<std::string> rosRoomRun(const fs::path& out,
                                    const std::vector<std::string>& settings) {
  std::vector<std::string> a{
      kApp,
      kSeed,
      "--out",
      out.string(),
      "-q",
      "--set",
      "scenario.world=" + kSrc + "/worlds/ros_example.ini",
      "--set",
      "scenario.duration_s=5",
      "--set",
      "output.animation=false",
      "--set",
      "scenario.backend=kinematic",
      "--set",
      "scenario.followers=fol1",
      "--set",
      "leader.x_m=-0.5",
      "--set",
      "leader.y_m=-0.5",
      "--set",
      "fol1.x_m=-1.2",
      "--set",
      "fol1.y_m=-0.5"};
  for (const auto& kv : settings) {
    a.push_back("--set");
    a.push_back(kv);
  }
  return onlyPlots(a);
}

TEST(Overview, BadPlotsKeysExitTwo) {
  for (const char* kv :
       {"plots.preset=poster", "plots.overview_extent=all",
        "plots.overview_margin_m=-1", "plots.nope=1", "plots.formats=jpg",
        "plots.formats=png png", "plots.formats=", "plots.renderer=gnuplot",
        "plots.animation_view=zoom", "plots.animation_window_min_m=0"}) {
    const fs::path d = scratch("ov_bad");
    const auto r =
        run({kApp, kSeed, "--out", d.string(), "-q", "--set", kv}, "ov_bad");
    EXPECT_EQ(r.code, 2) << kv << "\n" << r.err;
    EXPECT_NE(r.err.find("plots"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d / "summary.json"));
  }
}

TEST(Overview, TheFormatsAreThoseAskedFor) {
  // PNG only by default; any subset of png pdf svg on request.
  for (const std::string formats : {"", "svg", "pdf png"}) {
    const fs::path d = scratch("formats");
    std::vector<std::string> a{kApp,
                               kSeed,
                               "--out",
                               d.string(),
                               "-q",
                               "--set",
                               "scenario.duration_s=2",
                               "--set",
                               "output.animation=false"};
    if (!formats.empty()) {
      a.push_back("--set");
      a.push_back("plots.formats=" + formats);
    }
    const auto r = run(onlyPlots(a), "formats");
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string want = formats.empty() ? "png" : formats;
    for (const auto& base : formsim::io::plotBaseNames())
      for (const char* ext : {"png", "pdf", "svg"})
        EXPECT_EQ(fs::exists(d / (base + "." + ext)),
                  want.find(ext) != std::string::npos)
            << formats << ": " << base << "." << ext;
    EXPECT_TRUE(fs::exists(d / "overview.png"));
  }
  // The old renderer key names what replaced it.
  const fs::path d = scratch("formats_old");
  const auto r = run({kApp, kSeed, "--out", d.string(), "-q", "--set",
                      "plots.renderer=gnuplot"},
                     "formats_old");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("[plots] renderer"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("formats"), std::string::npos) << r.err;
}

TEST(FiguresBytes, SameRunSameFigureBytes) {
  std::string first[6];
  const char* files[6] = {"tracking_errors.pdf", "tracking_errors.svg",
                          "tracking_errors.png", "linear_velocity.pdf",
                          "formation.gif",       "overview.png"};
  for (int k = 0; k < 2; ++k) {
    const fs::path d = scratch("bytes" + std::to_string(k));
    const auto r = run(onlyPlots({kApp, kSeed, "--out", d.string(), "-q",
                                  "--set", "scenario.duration_s=5", "--set",
                                  "output.animation_frames=3", "--set",
                                  "plots.formats=png pdf svg"}),
                       "bytes");
    ASSERT_EQ(r.code, 0) << r.err;
    for (int i = 0; i < 6; ++i) {
      const std::string b = slurp(d / files[i]);
      ASSERT_FALSE(b.empty()) << files[i];
      if (k % 2 == 0)
        first[i] = b;
      else
        EXPECT_EQ(first[i], b) << files[i];
    }
    EXPECT_TRUE(validPdf(first[0]));
  }
}

// ------------------------------------------------- the figures' pixels --

namespace {

/// An RGB image decoded from a PNG (8-bit RGB, any row filter).
struct Image {
  unsigned w = 0, h = 0;
  std::vector<unsigned char> rgb;
  const unsigned char* at(unsigned x, unsigned y) const {
    return &rgb[(std::size_t(y) * w + x) * 3];
  }
};

/// A PNG's pixels as 8-bit RGB, read by libpng (empty if it is not one).
Image rgbPng(const std::string& png) {
  Image im;
  png_image pi{};
  pi.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&pi, png.data(), png.size())) return {};
  pi.format = PNG_FORMAT_RGB;
  im.rgb.resize(PNG_IMAGE_SIZE(pi));
  if (!png_image_finish_read(&pi, nullptr, im.rgb.data(), 0, nullptr))
    return {};
  im.w = pi.width;
  im.h = pi.height;
  return im;
}

/// The words poppler reads in a PDF (pdftotext -bbox), each with its box's
/// height in pt (about 1.16 times the font size for DejaVu Sans).
struct Word {
  std::string text;
  double height_pt = 0;
};
std::vector<Word> pdfWords(const fs::path& pdf) {
  const auto r = run({"pdftotext", "-bbox", pdf.string(), "-"}, "pdf_words");
  std::vector<Word> out;
  const std::regex re(
      "<word xMin=\"[-0-9.]+\" yMin=\"([-0-9.]+)\" xMax=\"[-0-9.]+\" "
      "yMax=\"([-0-9.]+)\">([^<]*)</word>");
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), re);
       it != std::sregex_iterator(); ++it)
    out.push_back({(*it)[3], std::stod((*it)[2]) - std::stod((*it)[1])});
  return out;
}
/// The PDF's text, its words joined by spaces.
std::string pdfText(const fs::path& pdf) {
  std::string t;
  for (const Word& w : pdfWords(pdf)) t += w.text + " ";
  return t;
}

bool dark(const unsigned char* p) {
  return p[0] < 80 && p[1] < 80 && p[2] < 80;
}

/// The plot frames' vertical edges: every run of at least `min_len` dark
/// pixels down one column, as (x, first y, last y).
struct VRun {
  unsigned x, y0, y1;
};
std::vector<VRun> verticalRuns(const Image& im, unsigned min_len) {
  std::vector<VRun> out;
  for (unsigned x = 0; x < im.w; ++x) {
    unsigned start = 0, n = 0;
    for (unsigned y = 0; y <= im.h; ++y) {
      if (y < im.h && dark(im.at(x, y))) {
        if (!n) start = y;
        ++n;
        continue;
      }
      if (n >= min_len) out.push_back({x, start, y - 1});
      n = 0;
    }
  }
  return out;
}

/// Left and right frame edges: the first and last column with a long dark
/// run, and the runs on the left edge (one per panel).
struct Frames {
  unsigned left = 0, right = 0;
  std::vector<VRun> panels;
};
Frames framesOf(const Image& im) {
  Frames f;
  const auto runs = verticalRuns(im, 100);
  if (runs.empty()) return f;
  f.left = runs.front().x;
  for (const VRun& r : runs)
    if (r.x == f.left) f.panels.push_back(r);
  // The right edge: the last column with a run of the first panel's
  // height (a key's frame beside it is shorter or elsewhere).
  for (const VRun& r : runs)
    if (std::abs(int(r.y0) - int(f.panels[0].y0)) <= 2 &&
        std::abs(int(r.y1) - int(f.panels[0].y1)) <= 2)
      f.right = r.x;
  return f;
}

/// p is `hex` or that colour blended with white by up to half (an
/// anti-aliased line's edge), within 12 levels.
bool tinted(const unsigned char* p, const std::string& hex) {
  const long v = std::strtol(hex.c_str() + 1, nullptr, 16);
  const int c[3] = {int(v >> 16) & 255, int(v >> 8) & 255, int(v) & 255};
  // The blend factor from the channel that moves most.
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (255 - c[i] > 255 - c[k]) k = i;
  if (255 - c[k] < 40) return false;
  const double t = double(p[k] - c[k]) / (255 - c[k]);
  if (t < -0.05 || t > 0.5) return false;
  for (int i = 0; i < 3; ++i)
    if (std::abs(p[i] - (c[i] + t * (255 - c[i]))) > 12) return false;
  return true;
}

std::string hexOf(const unsigned char* p) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", p[0], p[1], p[2]);
  return b;
}

}  // namespace

TEST_F(FiguresRun, TimePanelsShareOnePlotAreaLeftAndRight) {
  for (const char* preset : {"screen", "paper"}) {
    std::set<unsigned> lefts, rights;
    for (const char* fig :
         {"tracking_errors", "linear_velocity", "angular_velocity"}) {
      const Image im = rgbPng(slurp(out(preset) / (std::string(fig) + ".png")));
      ASSERT_GT(im.w, 0u) << fig;
      const Frames f = framesOf(im);
      // tracking_errors: four panels stacked top to bottom, no overlap.
      ASSERT_EQ(f.panels.size(),
                std::string(fig) == "tracking_errors" ? 4u : 1u)
          << preset << " " << fig;
      for (std::size_t p = 1; p < f.panels.size(); ++p)
        EXPECT_LT(f.panels[p - 1].y1, f.panels[p].y0);
      lefts.insert(f.left);
      rights.insert(f.right);
    }
    EXPECT_EQ(lefts.size(), 1u) << preset;
    EXPECT_EQ(rights.size(), 1u) << preset;
  }
}

TEST_F(FiguresRun, SettleTimesAndThresholdAreDrawnWhereTheSummarySays) {
  const fs::path& d = out("screen");
  const auto j = nlohmann::json::parse(slurp(d / "summary.json"));
  const Image im = rgbPng(slurp(d / "tracking_errors.png"));
  const Frames f = framesOf(im);
  ASSERT_EQ(f.panels.size(), 4u);
  const VRun& e = f.panels[2];  // the |e| panel
  const double t1 = j.at("sim_time_s").get<double>();
  const char* colours[] = {"#d62728", "#2ca02c", "#1f77b4"};
  int settled = 0, k = 0;
  for (const auto& fo : j.at("followers")) {
    const std::string colour = colours[k++ % 3];
    if (fo.at("settle_time_s").is_null()) continue;
    ++settled;
    // A vertical line of the follower's colour at its settle time, down
    // most of the panel (dashed: 5 on, 3 off).
    const double ts = fo.at("settle_time_s").get<double>();
    const double x = f.left + ts / t1 * (f.right - f.left);
    unsigned best = 0;
    for (int dx = -1; dx <= 1; ++dx) {
      unsigned n = 0;
      for (unsigned y = e.y0; y <= e.y1; ++y)
        n += tinted(im.at(unsigned(std::lround(x) + dx), y), colour);
      best = std::max(best, n);
    }
    EXPECT_GT(best, (e.y1 - e.y0) / 3) << fo.at("name") << " at " << ts;
  }
  EXPECT_GT(settled, 0);
  // The threshold's label in the PDF's text (read by poppler).
  const std::string text = pdfText(d / "tracking_errors.pdf");
  char buf[64];
  std::snprintf(buf, sizeof buf, "settle threshold %.3g m",
                j.at("followers")[0].at("settle_threshold_m").get<double>());
  EXPECT_NE(text.find(buf), std::string::npos) << buf << " in " << text;
  // Robots differ by dash pattern too: the followers' three patterns, the
  // grid's and the threshold's dots besides.
  const std::string svg = slurp(d / "tracking_errors.svg");
  std::set<std::string> dashes;
  const std::regex re("stroke-dasharray:([0-9.,]+)");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), re);
       it != std::sregex_iterator(); ++it)
    dashes.insert((*it)[1].str());
  EXPECT_GE(dashes.size(), 4u);
}

TEST_F(FiguresRun, VelocitiesShowCommandedAndMeasuredWithTheLimits) {
  const fs::path& d = out("screen");
  const std::string v = pdfText(d / "linear_velocity.pdf");
  const std::string w = pdfText(d / "angular_velocity.pdf");
  EXPECT_NE(v.find("limit ±0.22 m/s"), std::string::npos) << v;
  EXPECT_NE(w.find("limit ±2.84 rad/s"), std::string::npos) << w;
  for (const std::string* s : {&v, &w}) {
    EXPECT_NE(s->find("commanded"), std::string::npos);
    EXPECT_NE(s->find("measured"), std::string::npos);
  }
  // The limits: two dotted grey lines across the plot area in the PNG
  // (dots 2.5 line widths apart).
  const Image im = rgbPng(slurp(d / "linear_velocity.png"));
  const Frames f = framesOf(im);
  int rows = 0;
  for (unsigned y = 0; y < im.h; ++y) {
    unsigned n = 0;
    for (unsigned x = f.left; x <= f.right; ++x)
      n += tinted(im.at(x, y), "#707070");
    rows += n > (f.right - f.left) / 6;
  }
  EXPECT_GE(rows, 2);
}

TEST_F(FiguresRun, PaperPresetIsSingleColumnWithEightPointFonts) {
  const fs::path& d = out("paper");
  for (const auto& base : formsim::io::plotBaseNames()) {
    const std::string svg = slurp(d / (base + ".svg"));
    EXPECT_NE(svg.find("width=\"252pt\""), std::string::npos) << base;
    // Every word at 8 pt or more (its box about 1.16 em high; subscripts,
    // 0.7 em, are words of their own and few).
    const auto words = pdfWords(d / (base + ".pdf"));
    std::size_t small = 0;
    for (const Word& w : words) small += w.height_pt / 1.16 < 8.0 - 0.05;
    EXPECT_GT(words.size(), 5u) << base;
    EXPECT_LE(small * 5, words.size()) << base;
    const std::string pdf = slurp(d / (base + ".pdf"));
    EXPECT_NE(pdf.find("/MediaBox [ 0 0 252 "), std::string::npos) << base;
    const Image im = rgbPng(slurp(d / (base + ".png")));
    EXPECT_EQ(im.w, 1050u) << base;  // 3.5 in at 300 dpi
  }
}

TEST_F(FiguresRun, AnimationFramesShowEveryRobotAndMove) {
  const fs::path& d = out("screen");
  // Decoded by giflib (the encoder is formsim's own).
  int err = 0;
  GifFileType* g = DGifOpenFileName((d / "formation.gif").c_str(), &err);
  ASSERT_NE(g, nullptr) << GifErrorString(err);
  ASSERT_EQ(DGifSlurp(g), GIF_OK) << GifErrorString(g->Error);
  EXPECT_EQ(g->ImageCount, 13);
  std::vector<std::string> frames;
  for (int f = 0; f < g->ImageCount; ++f) {
    const SavedImage& im = g->SavedImages[f];
    ASSERT_EQ(im.ImageDesc.Width, 640);
    ASSERT_EQ(im.ImageDesc.Height, 480);
    const ColorMapObject* map =
        im.ImageDesc.ColorMap ? im.ImageDesc.ColorMap : g->SColorMap;
    std::set<std::string> colours;
    for (int k = 0; k < 640 * 480; ++k) {
      const GifColorType c = map->Colors[im.RasterBits[k]];
      const unsigned char p[3] = {c.Red, c.Green, c.Blue};
      colours.insert(hexOf(p));
    }
    // Every robot's colour (footprint, trail) in every frame.
    for (const char* c : {"#000000", "#d62728", "#2ca02c", "#1f77b4"})
      EXPECT_TRUE(colours.count(c)) << "frame " << f << " " << c;
    frames.emplace_back(reinterpret_cast<const char*>(im.RasterBits),
                        640 * 480);
  }
  // The formation moves: no two frames alike.
  EXPECT_EQ(std::set<std::string>(frames.begin(), frames.end()).size(),
            frames.size());
  DGifCloseFile(g, &err);
}

TEST(FiguresAnimation, ScansOnlyWithTheKey) {
  for (const bool on : {false, true}) {
    const fs::path d = scratch(std::string("scans_") + (on ? "on" : "off"));
    const auto r = run(onlyPlots({kApp, kSeed, "--out", d.string(), "-q",
                                  "--set", "scenario.duration_s=4", "--set",
                                  "output.animation_frames=4", "--set",
                                  std::string("plots.animation_scans=") +
                                      (on ? "true" : "false")}),
                       "scans");
    ASSERT_EQ(r.code, 0) << r.err;
    int err = 0;
    GifFileType* g = DGifOpenFileName((d / "formation.gif").c_str(), &err);
    ASSERT_NE(g, nullptr) << GifErrorString(err);
    ASSERT_EQ(DGifSlurp(g), GIF_OK);
    EXPECT_EQ(g->ImageCount, 5);
    // The scans' colour (#1f9e89): its key entry and the hits, or nothing.
    std::size_t teal = 0;
    const SavedImage& last = g->SavedImages[g->ImageCount - 1];
    for (int k = 0; k < 640 * 480; ++k) {
      const GifColorType c = g->SColorMap->Colors[last.RasterBits[k]];
      teal += c.Red == 0x1f && c.Green == 0x9e && c.Blue == 0x89;
    }
    EXPECT_EQ(teal > 0, on) << teal;
    DGifCloseFile(g, &err);
  }
}

TEST(Overview, UnknownCellsAreGreyAndTheKeyInside) {
  const fs::path d = scratch("ov_ros_native");
  const auto r = run(rosRoomRun(d, {}), "ov_ros_native");
  ASSERT_EQ(r.code, 0) << r.err;
  const Image im = rgbPng(slurp(d / "overview.png"));
  ASSERT_GT(im.w, 0u);
  std::map<std::string, std::size_t> count;
  for (unsigned y = 0; y < im.h; ++y)
    for (unsigned x = 0; x < im.w; ++x) ++count[hexOf(im.at(x, y))];
  EXPECT_GT(count["#cdcdcd"], 1000u);  // unknown
  EXPECT_GT(count["#000000"], 1000u);  // walls
}

TEST(Overview, TheMapExtentChangesOnlyTheOverview) {
  // overview_extent = map widens overview.png (and the animation) to the
  // whole map; the trajectories plot keeps the run's own box.
  {
    const fs::path a = scratch("extent_run"), b = scratch("extent_map");
    const std::string r = "plots.formats=png svg";
    ASSERT_EQ(run(rosRoomRun(a, {r}), "extent_run").code, 0);
    ASSERT_EQ(
        run(rosRoomRun(b, {r, "plots.overview_extent=map"}), "extent_map").code,
        0);
    for (const char* f :
         {"trajectories.png", "trajectories.svg", "tracking_errors.png"})
      EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
    EXPECT_NE(slurp(a / "overview.png"), slurp(b / "overview.png"));
  }
}

namespace {
/// A short run of the corridor scenario (five robots in a 30 x 3 m
/// corridor), only the plots; `settings`: more --set KEY=VALUE.
fs::path corridorRun(const std::string& name,
                     const std::vector<std::string>& settings) {
  const fs::path d = scratch(name);
  std::vector<std::string> a{kApp,
                             kSrc + "/config/corridor_wedge.ini",
                             "--out",
                             d.string(),
                             "-q",
                             "--set",
                             "scenario.duration_s=40",
                             "--set",
                             "output.animation_frames=6"};
  for (const auto& kv : settings) {
    a.push_back("--set");
    a.push_back(kv);
  }
  const auto r = run(onlyPlots(a), name);
  // 4: the run's checks fail (the route is not driven in 40 s); the
  // figures are written all the same.
  EXPECT_TRUE(r.code == 0 || r.code == 4) << r.err;
  EXPECT_TRUE(fs::exists(d / "overview.png")) << r.err;
  return d;
}

std::size_t countColour(const Image& im, const char* hex) {
  std::size_t n = 0;
  for (unsigned y = 0; y < im.h; ++y)
    for (unsigned x = 0; x < im.w; ++x) n += hexOf(im.at(x, y)) == hex;
  return n;
}

/// The last frame of a GIF as RGB, decoded by giflib.
Image lastGifFrame(const fs::path& gif) {
  Image im;
  int err = 0;
  GifFileType* g = DGifOpenFileName(gif.c_str(), &err);
  if (!g) return im;
  if (DGifSlurp(g) == GIF_OK && g->ImageCount > 0) {
    const SavedImage& f = g->SavedImages[g->ImageCount - 1];
    im.w = unsigned(f.ImageDesc.Width);
    im.h = unsigned(f.ImageDesc.Height);
    for (std::size_t k = 0; k < std::size_t(im.w) * im.h; ++k) {
      const GifColorType c = g->SColorMap->Colors[f.RasterBits[k]];
      im.rgb.insert(im.rgb.end(), {c.Red, c.Green, c.Blue});
    }
  }
  DGifCloseFile(g, &err);
  return im;
}
}  // namespace

TEST(FiguresMap, TrajectoriesAreDrawnOverTheWorldsWalls) {
  // The corridor: its walls (black) under the paths, as in the overview;
  // the key names them.
  const fs::path d = corridorRun("traj_walls", {"plots.formats=png pdf"});
  const Image im = rgbPng(slurp(d / "trajectories.png"));
  ASSERT_GT(im.w, 0u);
  EXPECT_GT(countColour(im, "#000000"), 5000u);
  const std::string text = pdfText(d / "trajectories.pdf");
  EXPECT_NE(text.find("wall"), std::string::npos) << text;
  EXPECT_EQ(text.find("unknown"), std::string::npos) << text;
  // Without a world: no map, no such entries.
  const fs::path e = scratch("traj_nowalls");
  ASSERT_EQ(
      run(onlyPlots({kApp, kSeed, "--out", e.string(), "-q", "--set",
                     "scenario.duration_s=2", "--set", "output.animation=false",
                     "--set", "plots.formats=pdf"}),
          "traj_nowalls")
          .code,
      0);
  EXPECT_EQ(pdfText(e / "trajectories.pdf").find("wall"), std::string::npos);
}

TEST(FiguresMap, TheOverviewsKeyShowsOnlyWhatIsDrawnAndIsNeverCut) {
  // A wide corridor of five robots: the key goes below the map, in as many
  // columns as fit the page; no unknown cells, so no "unknown" entry.
  const fs::path d = corridorRun("ov_key", {});
  const Image im = rgbPng(slurp(d / "overview.png"));
  ASSERT_GT(im.w, 0u);
  // (A few anti-aliased pixels of other greys land on #cdcdcd; the key's
  // "unknown" box alone is over 200.)
  EXPECT_LT(countColour(im, "#cdcdcd"), 100u);
  // Nothing dark touches the page's left or right edge: no key runs off.
  for (unsigned y = 0; y < im.h; ++y)
    for (unsigned x : {0u, 1u, im.w - 2, im.w - 1})
      ASSERT_FALSE(dark(im.at(x, y))) << x << "," << y;
}

TEST(FiguresAnimation, TheViewFollowsTheFormation) {
  // follow (the default): a window around the robots, so their
  // footprints are drawn larger than in the view of the whole map (run,
  // with overview_extent = map: the corridor's 30 m).
  const Image follow =
                  lastGifFrame(corridorRun("gif_follow", {}) / "formation.gif"),
              whole = lastGifFrame(
                  corridorRun("gif_run", {"plots.animation_view=run",
                                          "plots.overview_extent=map"}) /
                  "formation.gif");
  ASSERT_EQ(follow.w, 640u);
  ASSERT_EQ(whole.w, 640u);
  const char* robots[] = {"#d62728", "#2ca02c", "#1f77b4", "#ff7f0e"};
  std::size_t a = 0, b = 0;
  for (const char* c : robots) {
    a += countColour(follow, c);
    b += countColour(whole, c);
  }
  EXPECT_GT(a, 2 * b) << a << " against " << b;
}
