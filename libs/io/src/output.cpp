#include "formsim/io/output.h"

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <future>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/formation/registry.h"
#include "formsim/io/plots.h"
#include "formsim/io/rawlog.h"
#include "formsim/io/scene.h"
#include "formsim/nav/simulated_robot.h"
#include "formsim/nav/trajectory.h"

namespace fs = std::filesystem;

namespace formsim::io {

void OutputParams::visit(params::Visitor& v) {
  v.flag("metrics_csv", metrics_csv, "write metrics.csv");
  v.flag("trajectories_csv", trajectories_csv, "write trajectories.csv");
  v.flag("localization_csv", localization_csv,
         "write localization_events.csv (every robot's localization lost "
         "and recovered) in a world with a map");
  v.flag("collisions_csv", collisions_csv,
         "write collisions.csv: every collision, who hit what, how long "
         "(backend = ode)");
  v.flag("plots", plots,
         "write the four plots as PNG, PDF and SVG, overview.png and "
         "formation.gif (look: [plots])");
  v.flag("rawlog", rawlog,
         "write run.rawlog (MRPT observations: odometry, ground truth, "
         "scans)");
  v.real("rawlog_rate_hz", rawlog_rate_hz, "Hz",
         "rate of the odometry and ground-truth entries in run.rawlog",
         params::Range::positive());
  v.flag("scans_walls_only", maps.walls_only,
         "the scans in run.rawlog, <robot>.rawlog, run.simplemap and the "
         "maps built from them without the other robots' hits (those beams "
         "invalid): icp-slam and observations2map then map the walls");
  v.flag("simplemap", maps.simplemap,
         "write run.simplemap (ground-truth poses + scans)");
  v.flag("gridmap", maps.gridmap,
         "write map.png and map.gridmap.gz built from the scans");
  v.flag("octomap", maps.octomap,
         "write map.bt (OctoMap) built from the scans");
  v.real("map_resolution_m", maps.resolution_m, "m",
         "cell size of the built grid map and OctoMap",
         params::Range::closed(0.01, 10.0));
  v.real("map_scan_rate_hz", maps.scan_rate_hz, "Hz",
         "scans per second of each laser that go into run.simplemap, the "
         "grid map and the OctoMap (the rawlog keeps every scan)",
         params::Range::positive());
  v.integer("plot_width_px", plot_width_px, "px", "plot width",
            params::Range::closed(200, 8000));
  v.integer("plot_height_px", plot_height_px, "px", "plot height",
            params::Range::closed(200, 8000));
  v.flag("scene3d", scene3d,
         "write run.3Dscene (walls, trajectories; MRPT SceneViewer3D)");
  v.flag("animation", animation,
         "write formation.gif, the formation moving (with plots)");
  v.integer("animation_frames", animation_frames, "-",
            "frames of formation.gif (0.08 s each)",
            params::Range::closed(2, 2000));
}

namespace {

/// A CSV file written as <name>.part and renamed into place on close(), so
/// that a failed or interrupted run never leaves a truncated file under the
/// final name (formsim/core/files.h).
class CsvFile {
 public:
  CsvFile(const fs::path& path, const char* header) : f_(path.string()) {
    f_.write(header);
  }
  OutputFile& get() { return f_; }
  void close() { f_.commit(); }

 private:
  OutputFile f_;
};

/// Builds CSV lines with std::to_chars: several times faster than printf,
/// which dominated the cost of a run with outputs on (measured).
class Line {
 public:
  Line& time(double t) { return put(t, std::chars_format::fixed, 6); }
  Line& num(double v) { return put(v, std::chars_format::general, 9); }
  Line& text(const std::string& s) {
    sep();
    buf_ += s;
    return *this;
  }
  Line& integer(int v) {
    sep();
    buf_ += std::to_string(v);
    return *this;
  }
  void write(OutputFile& f) {
    buf_ += '\n';
    f.write(buf_);
    buf_.clear();
    first_ = true;
  }

 private:
  void sep() {
    if (!first_) buf_ += ',';
    first_ = false;
  }
  Line& put(double v, std::chars_format fmt, int prec) {
    sep();
    char tmp[64];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v, fmt, prec);
    buf_.append(tmp, r.ptr);
    return *this;
  }
  std::string buf_;
  bool first_ = true;
};

class MetricsWriter final : public sim::Observer {
 public:
  MetricsWriter(const fs::path& path, const sim::Scenario& sc)
      : file_(path,
              "t_s,robot,leader,x_e_m,y_e_m,error_m,theta_e_rad,separation_m,"
              "bearing_rad,"
              "v_mps,w_radps,x_m,y_m,theta_rad,est_valid,est_x_m,est_y_m,"
              "est_theta_rad,est_v_mps,est_w_radps\n"),
        sc_(sc) {}
  void onTick(const sim::TickView& tick) override {
    for (const auto& s : *tick.followers) {
      const auto& fp = sc_.followers[s.follower];
      const Pose2& p = (*tick.poses)[s.robot.index];
      const auto& e = s.estimate;
      line_.time(tick.t_s).text(fp.name).text(fp.leader);
      line_.num(s.x_e_m).num(s.y_e_m).num(s.error_m).num(s.theta_e_rad);
      line_.num(s.separation_m).num(s.bearing_rad);
      line_.num(s.command.v).num(s.command.w).num(p.x).num(p.y).num(p.theta);
      line_.integer(s.estimate_valid ? 1 : 0);
      line_.num(e.pose.x).num(e.pose.y).num(e.pose.theta);
      line_.num(e.twist.v).num(e.twist.w).write(file_.get());
    }
  }
  void close() { file_.close(); }

 private:
  CsvFile file_;
  const sim::Scenario& sc_;
  Line line_;
};

class TrajectoryWriter final : public sim::Observer {
 public:
  TrajectoryWriter(const fs::path& path, std::vector<std::string> names)
      : file_(path,
              "t_s,robot,x_m,y_m,theta_rad,v_mps,w_radps,est_x_m,est_y_m,"
              "est_theta_rad\n"),
        names_(std::move(names)) {}
  void onTick(const sim::TickView& tick) override {
    for (std::size_t i = 0; i < names_.size(); ++i) {
      const Pose2& p = (*tick.poses)[i];
      const Twist2& u = (*tick.twists)[i];
      line_.time(tick.t_s).text(names_[i]).num(p.x).num(p.y).num(p.theta);
      line_.num(u.v).num(u.w);
      if (tick.estimates) {
        const Pose2& e = (*tick.estimates)[i];
        line_.num(e.x).num(e.y).num(e.theta);
      } else {
        line_.text("").text("").text("");
      }
      line_.write(file_.get());
    }
  }
  void close() { file_.close(); }

 private:
  CsvFile file_;
  std::vector<std::string> names_;
  Line line_;
};

/// nav_events.csv: the leader navigator's events in order, every one (on
/// stderr they were streamed during the run, repeats collapsed:
/// formsim/nav/reactive_leader.h).
void writeNavEvents(const std::string& path,
                    const std::vector<nav::NavEvent>& events, bool quiet) {
  (void)quiet;
  std::string csv = "t_s,event,waypoint\n";
  for (const auto& e : events)
    csv += config::formatReal(e.t_s) + ',' + nav::toString(e.type) + ',' +
           std::to_string(e.waypoint) + '\n';
  writeFileAtomic(path, csv);
}

// ------------------------------------------------------------ the table --

/// A writer that is an observer with a close step.
template <class W>
class Observing final : public OutputWriter {
 public:
  template <class... A>
  explicit Observing(A&&... a) : w_(std::forward<A>(a)...) {}
  sim::Observer* observer() override { return &w_; }
  void finish(const sim::Result&) override { w_.close(); }

 private:
  W w_;
};

class MapsOutput final : public OutputWriter {
 public:
  explicit MapsOutput(const OutputContext& c)
      : dir_(c.out_dir), b_(*c.scenario, c.robot_names, c.output->maps) {}
  sim::Observer* observer() override { return &b_; }
  void finish(const sim::Result&) override { b_.write(dir_); }

 private:
  std::string dir_;
  MapBuilder b_;
};

class PlotsOutput final : public OutputWriter {
 public:
  explicit PlotsOutput(const OutputContext& c)
      : c_(c),
        rec_(*c.scenario, c.robot_names, 4000, true,
             c.output->animation && c.output->plot.animation_scans) {
    // The fonts made ready while the simulation runs (the loop leaves a
    // core partly idle); the figures are drawn after it.
    warm_ = std::async(std::launch::async, [out = c.output] {
      try {
        warmUpPlots(*out);
      } catch (const std::exception&) {
        // Drawing the figures meets the same problem and reports it.
      }
    });
  }
  sim::Observer* observer() override { return &rec_; }
  bool observesSimulationThread() const override { return true; }
  /// The figures are drawn while the other outputs
  /// finish; its notes wait for finish(), so stderr reads the same every
  /// run.
  void start(const sim::Result& r) override {
    if (warm_.valid()) warm_.wait();
    job_ = std::async(std::launch::async, [this, &r] {
      writePlots(c_.out_dir, *c_.output, rec_, c_.world,
                 PlotContext{&r, c_.scenario, c_.quiet, &log_, c_.plot_cpu});
    });
  }
  void finish(const sim::Result& r) override {
    if (!job_.valid()) start(r);
    job_.get();  // rethrows an OutputError
    std::cerr << log_.str();
  }
  ~PlotsOutput() override {
    if (warm_.valid()) warm_.wait();
    if (job_.valid()) job_.wait();
  }

 private:
  OutputContext c_;
  PlotRecorder rec_;
  std::ostringstream log_;
  std::future<void> warm_, job_;
};

class SceneOutput final : public OutputWriter {
 public:
  explicit SceneOutput(const OutputContext& c)
      : c_(c), rec_(*c.scenario, c.robot_names) {}
  sim::Observer* observer() override { return &rec_; }
  bool observesSimulationThread() const override { return true; }
  void finish(const sim::Result&) override {
    const auto& b = c_.scenario->burger;
    write3DScene((fs::path(c_.out_dir) / "run.3Dscene").string(), rec_,
                 c_.world, b.length_m, b.width_m, b.height_m);
  }

 private:
  OutputContext c_;
  PlotRecorder rec_;
};

/// collisions.csv: every collision in onset order.
class CollisionsOutput final : public OutputWriter {
 public:
  explicit CollisionsOutput(const OutputContext& c) : c_(c) {}
  void finish(const sim::Result& r) override {
    CsvFile f(fs::path(c_.out_dir) / "collisions.csv",
              "t_s,robot,other,duration_s\n");
    Line line;
    for (const auto& c : r.collision_log) {
      line.time(c.t_s).text(c_.robot_names.at(c.robot));
      line.text(c.other < 0
                    ? std::string("wall")
                    : c_.robot_names.at(static_cast<std::size_t>(c.other)));
      line.time(c.duration_s).write(f.get());
    }
    f.close();
  }

 private:
  OutputContext c_;
};

/// formation_events.csv: the formation's shape switches (and on stderr).
class ShapeEventsOutput final : public OutputWriter {
 public:
  explicit ShapeEventsOutput(const OutputContext& c) : c_(c) {}
  void finish(const sim::Result& r) override {
    CsvFile f(fs::path(c_.out_dir) / "formation_events.csv",
              "t_s,event,from,to,free_width_m\n");
    Line line;
    for (const auto& e : r.shape_events) {
      line.time(e.t_s).text(e.reason).text(e.from).text(e.to);
      line.num(e.free_width_m).write(f.get());
      if (!c_.quiet)
        std::fprintf(stderr, "[%8.2f s] formation: %s -> %s (%s)\n", e.t_s,
                     e.from.empty() ? "(own slots)" : e.from.c_str(),
                     e.to.empty() ? "(own slots)" : e.to.c_str(),
                     e.reason.c_str());
    }
    f.close();
  }

 private:
  OutputContext c_;
};

/// localization_events.csv: every robot's localization lost and found
/// again (streamed on stderr as they happened).
class LocalizationEventsOutput final : public OutputWriter {
 public:
  explicit LocalizationEventsOutput(const OutputContext& c) : c_(c) {}
  void finish(const sim::Result& r) override {
    CsvFile f(fs::path(c_.out_dir) / "localization_events.csv",
              "t_s,robot,event,error_m,spread_m\n");
    Line line;
    for (const auto& e : r.localization_events) {
      line.time(e.t_s).text(e.robot).text(e.lost ? "lost" : "recovered");
      line.num(e.error_m).num(e.spread_m).write(f.get());
    }
    f.close();
  }

 private:
  OutputContext c_;
};

/// deadlocks.csv: every deadlock an avoidance filter declared (and on
/// stderr).
class DeadlocksOutput final : public OutputWriter {
 public:
  explicit DeadlocksOutput(const OutputContext& c) : c_(c) {}
  void finish(const sim::Result& r) override {
    CsvFile f(fs::path(c_.out_dir) / "deadlocks.csv",
              "t_s,blocked_since_s,follower,filter,duration_s,x_m,y_m,"
              "error_m\n");
    Line line;
    for (const auto& d : r.deadlocks) {
      line.time(d.t_s).time(d.blocked_since_s).text(d.follower).text(d.filter);
      if (d.duration_s < 0.0)
        line.text("");
      else
        line.time(d.duration_s);
      line.num(d.pose.x).num(d.pose.y).num(d.error_m).write(f.get());
      if (!c_.quiet) {
        std::string held = "still stuck at the end";
        if (d.duration_s >= 0.0)
          held = "released after " + config::formatReal(d.duration_s) + " s";
        std::fprintf(stderr,
                     "[%8.2f s] deadlock: %s held by its %s filter at (%.2f, "
                     "%.2f) m, error %.2f m; %s\n",
                     d.t_s, d.follower.c_str(), d.filter.c_str(), d.pose.x,
                     d.pose.y, d.error_m, held.c_str());
      }
    }
    f.close();
  }

 private:
  OutputContext c_;
};

class NavEventsOutput final : public OutputWriter {
 public:
  explicit NavEventsOutput(const OutputContext& c) : c_(c) {}
  void finish(const sim::Result& r) override {
    for (const sim::LeaderResult* l : r.leaders())
      if (l->driver == nav::kReactiveNavDriver)
        writeNavEvents((fs::path(c_.out_dir) /
                        (l == &r.leader ? std::string("nav_events.csv")
                                        : "nav_events_" + l->name + ".csv"))
                           .string(),
                       l->events, c_.quiet);
  }

 private:
  OutputContext c_;
};

}  // namespace

const std::vector<OutputSpec>& outputWriters() {
  using S = sim::Scenario;
  static const std::vector<OutputSpec> table{
      {"metrics_csv",
       [](const OutputParams& o, const S&) { return o.metrics_csv; },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<Observing<MetricsWriter>>(
             fs::path(c.out_dir) / "metrics.csv", *c.scenario);
       }},
      {"trajectories_csv",
       [](const OutputParams& o, const S&) { return o.trajectories_csv; },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<Observing<TrajectoryWriter>>(
             fs::path(c.out_dir) / "trajectories.csv", c.robot_names);
       }},
      {"rawlog", [](const OutputParams& o, const S&) { return o.rawlog; },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<Observing<RawlogWriter>>(
             (fs::path(c.out_dir) / "run.rawlog").string(), *c.scenario,
             c.robot_names, c.output->rawlog_rate_hz,
             c.output->maps.walls_only);
       }},
      {"simplemap gridmap octomap",
       [](const OutputParams& o, const S&) {
         return o.maps.simplemap || o.maps.gridmap || o.maps.octomap;
       },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<MapsOutput>(c);
       }},
      {"scene3d", [](const OutputParams& o, const S&) { return o.scene3d; },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<SceneOutput>(c);
       }},
      {"collisions_csv",
       [](const OutputParams& o, const S& sc) {
         return o.collisions_csv && sc.scenario.backend == "ode";
       },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<CollisionsOutput>(c);
       }},
      {"[formation] schedule",
       [](const OutputParams&, const S& sc) {
         return !sc.schedule.empty() || sc.narrow_shape.has_value();
       },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<ShapeEventsOutput>(c);
       }},
      {"an avoidance filter",
       [](const OutputParams&, const S& sc) {
         for (const auto& f : sc.followers)
           for (const auto& name : f.filters) {
             const auto* c = formation::commandFilters().find(name);
             if (c && c->perceives) return true;
           }
         return false;
       },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<DeadlocksOutput>(c);
       }},
      {"driver = reactive_nav",
       [](const OutputParams&, const S& sc) {
         bool any = false;
         sim::forEachLeader(
             sc, [&any](const std::string&, const sim::LeaderParams& l) {
               any = any || l.trajectory.driver == nav::kReactiveNavDriver;
             });
         return any;
       },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<NavEventsOutput>(c);
       }},
      {"localization_csv",
       [](const OutputParams& o, const S& sc) {
         return o.localization_csv && !sc.world_path.empty();
       },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<LocalizationEventsOutput>(c);
       }},
      // Last: the figures are drawn in the background from the end of the
      // loop on, while the outputs above finish.
      {"plots", [](const OutputParams& o, const S&) { return o.plots; },
       [](const OutputContext& c) -> std::unique_ptr<OutputWriter> {
         return std::make_unique<PlotsOutput>(c);
       }},
  };
  return table;
}

const std::vector<std::string>& outputFileNames() {
  static const std::vector<std::string> names{"metrics.csv",
                                              "trajectories.csv",
                                              "summary.json",
                                              "plots.gp",
                                              "trajectories.png",
                                              "tracking_errors.png",
                                              "linear_velocity.png",
                                              "angular_velocity.png",
                                              "trajectories.pdf",
                                              "tracking_errors.pdf",
                                              "linear_velocity.pdf",
                                              "angular_velocity.pdf",
                                              "trajectories.svg",
                                              "tracking_errors.svg",
                                              "linear_velocity.svg",
                                              "angular_velocity.svg",
                                              "overview.png",
                                              "world_map.png",
                                              "formation.gif",
                                              "formation.mp4",
                                              "run.rawlog",
                                              "run.simplemap",
                                              "run.3Dscene",
                                              "map.png",
                                              "map.gridmap.gz",
                                              "map.bt",
                                              "nav_events.csv",
                                              "collisions.csv",
                                              "formation_events.csv",
                                              "deadlocks.csv",
                                              "localization_events.csv",
                                              kPlotsStagingDir};
  return names;
}

namespace {

/// The names in dir/.formsim.files (empty if there is none): what formsim
/// wrote there. A record that is not a bounded regular file of plain names
/// is an error: nothing in the directory can then be told formsim's.
std::set<std::string> readOutputRecord(const fs::path& dir) {
  const fs::path p = dir / kOutputRecord;
  std::error_code ec;
  const auto st = fs::symlink_status(p, ec);
  std::set<std::string> names;
  if (ec || !fs::exists(st)) return names;
  // Not followed if it is a link: formsim writes it as a plain file.
  const BoundedFile f = fs::is_regular_file(st)
                            ? readBoundedFile(p.string(), 1u << 20)
                            : BoundedFile{};
  if (!fs::is_regular_file(st) || f.problem != BoundedFile::Problem::none)
    throw InputError("--out", "", "", p.string(),
                     "formsim's record of its files there: a regular file of "
                     "at most 1 MiB (move it away to start afresh)");
  std::istringstream in(f.text);
  for (std::string n; std::getline(in, n);) {
    if (n.empty() || n.find('/') != std::string::npos || n == "." || n == "..")
      throw InputError("--out", "", "", p.string(),
                       "formsim's record of its files there: one plain file "
                       "name a line (move it away to start afresh)");
    names.insert(n);
  }
  return names;
}

/// This run's names in `dir`: outputFileNames(), each robot's rawlog and
/// navigation events.
std::set<std::string> runNames(const std::vector<std::string>& robots) {
  std::set<std::string> n(outputFileNames().begin(), outputFileNames().end());
  for (const auto& r : robots) {
    n.insert(r + ".rawlog");
    n.insert("nav_events_" + r + ".csv");
  }
  return n;
}

/// True if `name` (or the file it is the ".part" of) is in `record`.
bool recorded(const std::set<std::string>& record, const std::string& name) {
  const std::string part = ".part";
  if (record.count(name)) return true;
  return name.size() > part.size() &&
         name.compare(name.size() - part.size(), part.size(), part) == 0 &&
         record.count(name.substr(0, name.size() - part.size()));
}

}  // namespace

void prepareOutputDir(const std::string& dir_s,
                      const std::vector<std::string>& robots,
                      const std::vector<std::string>& inputs) {
  const fs::path dir(dir_s);
  const std::set<std::string> record = readOutputRecord(dir);
  const std::set<std::string> mine = runNames(robots);
  std::error_code ec;
  // 1. No input of this run inside dir under one of its output names.
  const fs::path canonical_dir = fs::weakly_canonical(dir, ec);
  for (const auto& in : inputs) {
    std::error_code in_ec;
    const fs::path c = fs::weakly_canonical(in, in_ec);
    const std::string name = c.filename().string();
    if (!ec && !in_ec && c.parent_path() == canonical_dir &&
        (mine.count(name) || recorded(record, name)))
      throw InputError("--out", "", "", in,
                       "no input inside the output directory under an "
                       "output's name (this run would overwrite it)");
  }
  // 2. Every path with a name formsim writes is formsim's own, or nothing
  // is touched. Others of an earlier run's record are removed too.
  std::vector<fs::path> remove;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string n = it->path().filename().string();
    const bool ours = recorded(record, n);
    const bool clash = mine.count(n) || recorded(mine, n);
    if (!ours && !clash) continue;
    const auto st = it->symlink_status();
    const bool dir_ok = n == kPlotsStagingDir;
    if (!ours || (fs::is_directory(st) && !dir_ok))
      throw InputError(
          "--out", "", "", it->path().string(),
          std::string("a name formsim writes, but this ") +
              (fs::is_directory(st) ? "directory" : "file") +
              " is not formsim's (not in " + kOutputRecord +
              "): move it away or choose another --out; nothing was touched");
    remove.push_back(it->path());
  }
  for (const auto& p : remove) removeOutput(p.string());
  // 3. The record: what this run may write, and what is left of the last.
  std::set<std::string> now = mine;
  for (const auto& n : record)
    if (fs::exists(fs::symlink_status(dir / n, ec))) now.insert(n);
  std::string text;
  for (const auto& n : now) text += n + "\n";
  writeFileAtomic((dir / kOutputRecord).string(), text);
}

}  // namespace formsim::io
