#include "formsim/io/plots.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <mutex>
#include <thread>

#include "figures.h"
#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/core/process.h"
#include "formsim/figure/canvas.h"
#include "formsim/figure/figure.h"
#include "formsim/figure/gif.h"
#include "formsim/io/output.h"

namespace fs = std::filesystem;

namespace formsim::io {

// -------------------------------------------------------------- [plots] --

void PlotParams::visit(params::Visitor& v) {
  v.choice("preset", preset, {"screen", "paper"},
           "how the figures look: screen ([output] plot_width_px x "
           "plot_height_px) or paper (single column, 3.5 in wide, 8 pt "
           "fonts; PNG at 300 dpi)");
  v.choice("overview_extent", overview_extent, {"run", "map"},
           "overview.png shows the run's bounding box plus overview_margin_m "
           "(run) or the whole map (map)");
  v.real("overview_margin_m", overview_margin_m, "m",
         "margin around the run in overview.png (and formation.gif with "
         "animation_view = run)",
         params::Range::closed(0.0, 1000.0));
  v.flag("animation_scans", animation_scans,
         "draw the leader's laser scan hits in formation.gif");
  v.textList("formats", formats,
             "the files of each plot (trajectories, tracking_errors, "
             "linear_velocity, angular_velocity): any of png pdf svg, drawn "
             "by cairo; overview.png and formation.gif are raster only");
  v.choice("animation_view", animation_view, {"follow", "run"},
           "formation.gif's view: follow (a window around the robots that "
           "moves with them: the largest extent the robots take over the "
           "run plus animation_margin_m each side, at least "
           "animation_window_min_m across) or run (the whole run's box, as "
           "overview.png)");
  v.real("animation_margin_m", animation_margin_m, "m",
         "follow view: the margin around the robots in formation.gif",
         params::Range::closed(0.0, 1000.0));
  v.real("animation_window_min_m", animation_window_min_m, "m",
         "follow view: the smallest width and height of formation.gif's "
         "window",
         params::Range::closed(0.1, 10000.0));
}

const std::vector<std::string>& plotBaseNames() {
  static const std::vector<std::string> n{
      "trajectories", "tracking_errors", "linear_velocity", "angular_velocity"};
  return n;
}

std::string plotFormatsProblem(const PlotParams& p) {
  static const std::vector<std::string> known{"png", "pdf", "svg"};
  if (p.formats.empty()) return "at least one of png pdf svg";
  for (std::size_t i = 0; i < p.formats.size(); ++i) {
    if (std::find(known.begin(), known.end(), p.formats[i]) == known.end())
      return "each of png pdf svg (got '" + p.formats[i] + "')";
    for (std::size_t j = 0; j < i; ++j)
      if (p.formats[j] == p.formats[i])
        return "each of png pdf svg at most once ('" + p.formats[i] +
               "' twice)";
  }
  return {};
}

// ----------------------------------------------------------- decimation --

namespace {
/// Smallest and largest of y[a, b) (b > a; the first of equals, NaN left
/// out), in index order, each once, appended to `out`.
void keepExtremes(const std::vector<double>& y, std::size_t a, std::size_t b,
                  std::vector<std::size_t>& out) {
  std::size_t lo = b, hi = b;
  for (std::size_t k = a; k < b; ++k) {
    if (std::isnan(y[k])) continue;
    if (lo == b || y[k] < y[lo]) lo = k;
    if (hi == b || y[k] > y[hi]) hi = k;
  }
  for (std::size_t p : {std::min(lo, hi), std::max(lo, hi)})
    if (p < b && (out.empty() || out.back() != p)) out.push_back(p);
}
}  // namespace

std::vector<std::size_t> decimateMinMax(const std::vector<double>& t,
                                        const std::vector<double>& y, double t0,
                                        double t1, std::size_t columns) {
  std::vector<std::size_t> out;
  const std::size_t n = std::min(t.size(), y.size());
  if (n == 0) return out;
  if (columns == 0) columns = 1;
  const double span = t1 > t0 ? t1 - t0 : 1.0;
  const auto column = [&](double tk) {
    const double c = std::floor((tk - t0) / span * double(columns));
    if (!(c > 0)) return std::size_t{0};
    return std::min(columns - 1, static_cast<std::size_t>(c));
  };
  std::size_t a = 0;
  while (a < n) {
    const std::size_t c = column(t[a]);
    std::size_t b = a + 1;
    while (b < n && column(t[b]) == c) ++b;
    keepExtremes(y, a, b, out);
    a = b;
  }
  // The curve's own ends, so it spans its whole time range.
  if (out.empty() || out.front() != 0) out.insert(out.begin(), 0);
  if (out.back() != n - 1) out.push_back(n - 1);
  return out;
}

void Envelope::add(double t, double y) {
  // The open bucket keeps its first, smallest, largest (the first of
  // equals, NaN left out) and last sample as they come.
  const Sample s{t, y, open_};
  if (open_ == 0) first_ = s;
  last_ = s;
  if (!std::isnan(y)) {
    if (lo_.at == kNone || y < lo_.y) lo_ = s;
    if (hi_.at == kNone || y > hi_.y) hi_ = s;
  }
  ++open_;
  if (open_ == per_) flush();
}

void Envelope::flush() {
  if (open_ == 0) return;
  Sample pick[4] = {first_, lo_, hi_, last_};
  std::sort(pick, pick + 4,
            [](const Sample& a, const Sample& b) { return a.at < b.at; });
  std::size_t kept = kNone;
  for (const Sample& p : pick)
    if (p.at != kNone && p.at != kept) {
      t_.push_back(p.t);
      y_.push_back(p.y);
      kept = p.at;
    }
  open_ = 0;
  lo_.at = hi_.at = kNone;
}

std::vector<double> Envelope::times() const {
  Envelope e(*this);
  e.flush();
  return e.t_;
}

std::vector<double> Envelope::values() const {
  Envelope e(*this);
  e.flush();
  return e.y_;
}

// ----------------------------------------------------------- PlotRecorder --

PlotRecorder::PlotRecorder(const sim::Scenario& sc,
                           std::vector<std::string> robot_names,
                           std::size_t max_points, bool envelopes, bool scans)
    : names_(std::move(robot_names)),
      series_(names_.size()),
      offset_m_(names_.size(), 0.0),
      laser_(sc.laser),
      envelopes_(envelopes),
      record_scans_(scans) {
  const double ticks = sc.scenario.duration_s * sc.scenario.control_rate_hz;
  stride_ = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(ticks / double(max_points))));
  const auto per = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(ticks / double(kEnvelopeBuckets))));
  for (auto& s : series_)
    for (Envelope* e : {&s.ev, &s.ew, &s.ex_e, &s.ey_e, &s.eerror, &s.etheta_e,
                        &s.ecmd_v, &s.ecmd_w})
      *e = Envelope(per);
  for (std::size_t f = 0; f < sc.followers.size(); ++f)
    if (f + 1 < offset_m_.size())
      offset_m_[f + 1] = sc.followers[f].slot.offset_m;
}

void PlotRecorder::onTick(const sim::TickView& tick) {
  if (record_scans_ && tick.scans)
    for (const auto& sc : *tick.scans)
      if (sc.robot == 0) {  // the leader's
        std::vector<Point2> b;
        sensors::scanPointsB(sc, laser_, b);
        const Pose2& p = (*tick.poses)[0];
        const double c = std::cos(p.theta), s = std::sin(p.theta);
        last_scan_.clear();
        for (const Point2& q : b)
          last_scan_.push_back(
              {p.x + c * q.x - s * q.y, p.y + s * q.x + c * q.y});
      }
  if (envelopes_) {
    for (std::size_t i = 0; i < series_.size(); ++i) {
      const Twist2& u = (*tick.twists)[i];
      series_[i].ev.add(tick.t_s, u.v);
      series_[i].ew.add(tick.t_s, u.w);
    }
    for (const auto& f : *tick.followers) {
      Series& s = series_[f.robot.index];
      s.ex_e.add(tick.t_s, f.x_e_m);
      s.ey_e.add(tick.t_s, f.y_e_m);
      s.eerror.add(tick.t_s, f.error_m);
      s.etheta_e.add(tick.t_s, f.theta_e_rad);
      s.ecmd_v.add(tick.t_s, f.command.v);
      s.ecmd_w.add(tick.t_s, f.command.w);
    }
  }
  if (k_++ % stride_ != 0) return;
  for (std::size_t i = 0; i < series_.size(); ++i) {
    Series& s = series_[i];
    const Pose2& p = (*tick.poses)[i];
    const Twist2& u = (*tick.twists)[i];
    s.t.push_back(tick.t_s);
    s.x.push_back(p.x);
    s.y.push_back(p.y);
    s.theta.push_back(p.theta);
    s.v.push_back(u.v);
    s.w.push_back(u.w);
  }
  for (const auto& f : *tick.followers) {
    Series& s = series_[f.robot.index];
    s.x_e.push_back(f.x_e_m);
    s.y_e.push_back(f.y_e_m);
    s.error.push_back(f.error_m);
    s.theta_e.push_back(f.theta_e_rad);
    // The slot's point: the control point plus the error (follower frame).
    const Pose2& p = (*tick.poses)[f.robot.index];
    const double c = std::cos(p.theta), sn = std::sin(p.theta);
    const double d = offset_m_[f.robot.index];
    s.slot_x.push_back(p.x + d * c + c * f.x_e_m - sn * f.y_e_m);
    s.slot_y.push_back(p.y + d * sn + sn * f.x_e_m + c * f.y_e_m);
    s.leader = static_cast<long>(f.leader.index);
  }
  if (record_scans_) scans_.push_back(last_scan_);
}

namespace {

/// The plots' temporary directory in `out_dir`, made empty; removed on
/// every way out.
struct Staging {
  fs::path dir;
  /// Syncs the figures written with writeStaged as they come, beside the
  /// threads drawing them: once it is done, renames put them in place.
  std::unique_ptr<FileSyncer> sync = std::make_unique<FileSyncer>();
  explicit Staging(fs::path d) : dir(std::move(d)) {}
  Staging(const Staging&) = delete;
  Staging& operator=(const Staging&) = delete;
  static Staging make(const fs::path& out_dir) {
    const fs::path d = out_dir / kPlotsStagingDir;
    removeOutput(d.string());
    std::error_code ec;
    fs::create_directory(d, ec);
    if (ec) throw OutputError(d.string(), ec.message());
    return Staging(d);
  }
  ~Staging() {
    sync.reset();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

}  // namespace

namespace {

/// formation.mp4 beside stage/formation.gif, if ffmpeg is there (not a
/// dependency): its name joins `images` (true), or a note says why not.
bool makeMp4(const fs::path& stage, std::vector<std::string>& images,
             const PlotContext& ctx, std::ostream& err) {
  // Looked up first: a fork that finds no ffmpeg took 7-10 ms at the end
  // of every run.
  if (!programOnPath("ffmpeg")) {
    if (!ctx.quiet)
      err << "formsim: note: formation.mp4 not made (ffmpeg not on PATH)\n";
    return false;
  }
  const ProcessResult mp4 = runProcess(
      {"ffmpeg",        "-nostdin",   "-y",
       "-loglevel",     "error",      "-i",
       "formation.gif", "-an",        "-pix_fmt",
       "yuv420p",       "-vf",        "scale=trunc(iw/2)*2:trunc(ih/2)*2",
       "-threads",      "1",          "-fflags",
       "+bitexact",     "-flags:v",   "+bitexact",
       "-movflags",     "+faststart", "formation.mp4"},
      stage.string());
  std::error_code ec;
  if (mp4.ok() && fs::file_size(stage / "formation.mp4", ec) > 0 && !ec) {
    images.push_back("formation.mp4");
    return true;
  }
  if (!ctx.quiet)
    err << "formsim: note: formation.mp4 not made ("
        << (mp4.started ? "ffmpeg " + mp4.describe()
                        : std::string("ffmpeg not on PATH"))
        << ")\n";
  return false;
}

}  // namespace

// ------------------------------------------------------ native renderer --

namespace {

namespace fg = formsim::figure;

/// Work items of the native renderer, each writing its own file or frame
/// (`name`: what the profile calls it); the argument is the worker's number.
struct Task {
  std::string name;
  std::function<void(int)> run;
};
using Tasks = std::vector<Task>;

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// Runs the tasks on up to four threads, each taking the next one left;
/// rethrows the first exception once all have stopped. With `cpu`, each
/// task's thread CPU time is added to its name's entry (in task order).
void runParallel(Tasks& tasks, PlotCpu* cpu) {
  const unsigned workers =
      std::max(1u, std::min({4u, std::thread::hardware_concurrency(),
                             static_cast<unsigned>(tasks.size())}));
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex m;
  std::vector<double> spent(tasks.size(), 0.0);
  const auto work = [&](int id) {
    // The pool's threads run below the run's other outputs (the outputs'
    // thread catching up, the logs' and maps' last writes: the critical
    // path after the loop), so the figures take the cores those leave idle
    // first. Linux: a thread's own nice value (the caller's is left as it
    // is: it could not be raised back).
    if (id > 0) {
      const auto tid = static_cast<id_t>(gettid());
      errno = 0;
      const int was = getpriority(PRIO_PROCESS, tid);
      if (errno == 0 && was < 10) setpriority(PRIO_PROCESS, tid, 10);
    }
    for (;;) {
      const std::size_t i = next++;
      if (i >= tasks.size()) return;
      try {
        const double c0 = cpu ? threadCpuSeconds() : 0.0;
        tasks[i].run(id);
        if (cpu) spent[i] = threadCpuSeconds() - c0;
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!failure) failure = std::current_exception();
        next = tasks.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned w = 1; w < workers; ++w) pool.emplace_back(work, int(w));
  work(0);
  for (auto& t : pool) t.join();
  if (cpu)
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      auto it = std::find_if(cpu->begin(), cpu->end(), [&](const auto& e) {
        return e.first == tasks[i].name;
      });
      if (it == cpu->end()) it = cpu->insert(cpu->end(), {tasks[i].name, 0.0});
      it->second += spent[i];
    }
  tasks.clear();
  if (failure) std::rethrow_exception(failure);
}

/// Writes `bytes` to stage/name; a failure names out_dir/name, the file
/// the user asked for.
void writeStaged(const Staging& stage, const fs::path& out_dir,
                 const std::string& name, const std::string& bytes) {
  const std::string staged = (stage.dir / name).string(),
                    shown = (out_dir / name).string();
  try {
    writeFileAtomic(staged, bytes, ".part", OutputFile::Sync::later);
  } catch (const OutputError& e) {
    throw OutputError(shown, e.reason());
  }
  stage.sync->add(staged, shown);
}

/// Tasks drawing a figure's page in each format (base.png, .pdf, .svg).
void addPages(Tasks& tasks, const std::vector<fg::Format>& formats,
              std::shared_ptr<const fg::Figure> fig, const Staging& stage,
              const fs::path& out_dir, const std::string& base,
              std::vector<std::string>& images) {
  for (fg::Format f : formats) {
    const char* ext = f == fg::Format::png   ? ".png"
                      : f == fg::Format::pdf ? ".pdf"
                                             : ".svg";
    const std::string name = base + ext;
    images.push_back(name);
    tasks.push_back({name, [f, fig, &stage, out_dir, name](int) {
                       writeStaged(stage, out_dir, name, fg::render(*fig, f));
                     }});
  }
}

bool writePlotsNative(const std::string& out_dir, const OutputParams& out,
                      const PlotRecorder& rec,
                      const world::OccupancyWorld* world,
                      const PlotContext& ctx) {
  const fs::path dir(out_dir);
  const Staging stage = Staging::make(dir);
  const detail::RunFigures figs(out, rec, world, ctx);
  // The vector pages first: they take longest.
  std::vector<fg::Format> formats;
  for (const auto& [name, f] :
       {std::pair<const char*, fg::Format>{"pdf", fg::Format::pdf},
        {"svg", fg::Format::svg},
        {"png", fg::Format::png}})
    if (std::find(out.plot.formats.begin(), out.plot.formats.end(), name) !=
        out.plot.formats.end())
      formats.push_back(f);
  std::vector<std::string> images;
  Tasks tasks;
  // Each plot described once, drawn in every format.
  const auto plot = [&](const std::string& base, fg::Figure f) {
    addPages(tasks, formats, std::make_shared<const fg::Figure>(std::move(f)),
             stage, dir, base, images);
  };
  plot("trajectories", figs.trajectories());
  if (figs.hasFollowers()) plot("tracking_errors", figs.trackingErrors());
  plot("linear_velocity", figs.velocity(false));
  plot("angular_velocity", figs.velocity(true));
  tasks.push_back({"overview.png", [&](int) {
                     writeStaged(stage, dir, "overview.png",
                                 fg::render(figs.overview(), fg::Format::png));
                   }});
  images.push_back("overview.png");
  const std::size_t frames = figs.frames();
  if (frames > 0) {
    const fg::GifWriter g(detail::RunFigures::kFrameW,
                          detail::RunFigures::kFrameH, 8, figs.palette());
    std::vector<std::string> encoded(frames + 1);
    for (std::size_t f = 0; f <= frames; ++f)
      tasks.push_back({"formation.gif frames", [&, f](int) {
                         fg::Canvas c(fg::Format::pixels,
                                      detail::RunFigures::kFrameW,
                                      detail::RunFigures::kFrameH);
                         fg::draw(figs.frame(f), c);
                         encoded[f] = g.encode(c);
                       }});
    // The figures' pages and the frames in one pool (the frames taken as
    // the pages run out).
    runParallel(tasks, ctx.cpu);
    writeStaged(stage, dir, "formation.gif", g.file(encoded));
    images.push_back("formation.gif");
  }
  runParallel(tasks, ctx.cpu);  // the pages, if there is no animation

  std::ostream& err = ctx.log ? *ctx.log : std::cerr;
  if (frames > 0 && makeMp4(stage.dir, images, ctx, err))
    stage.sync->add((stage.dir / "formation.mp4").string(),
                    (dir / "formation.mp4").string());
  // Every file went through the syncer: on disk once it is done, so the
  // renames alone put them in place.
  stage.sync->wait();
  for (const auto& im : images)
    commitSyncedFile((stage.dir / im).string(), (dir / im).string());
  return true;
}
}  // namespace

void warmUpPlots(const OutputParams& out) {
  const detail::Look look = detail::lookFor(out, 12);
  // The figures' text size and the animation's (13 px).
  formsim::figure::warmUp({look.font_pt * look.dpi / 72.0, 13.0});
}

bool writePlots(const std::string& out_dir, const OutputParams& out,
                const PlotRecorder& rec, const world::OccupancyWorld* world,
                const PlotContext& ctx) {
  try {
    return writePlotsNative(out_dir, out, rec, world, ctx);
  } catch (const OutputError&) {
    throw;
  } catch (const std::exception& e) {
    // Drawing failed (cairo, memory): the run's other outputs stand.
    (ctx.log ? *ctx.log : std::cerr)
        << "formsim: warning: plots not made: " << e.what() << "\n";
    return false;
  }
}

}  // namespace formsim::io
