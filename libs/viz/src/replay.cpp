#include "formsim/viz/replay.h"

#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CRawlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/nav/sim_clock.h"
#include "formsim/viz/live.h"

namespace fs = std::filesystem;

namespace formsim::viz {

namespace {

/// A CSV file read as rows of fields, its header checked.
class Csv {
 public:
  /// `optional` columns are read when the header has them (has()).
  Csv(const std::string& path, const std::vector<std::string>& needed,
      const std::vector<std::string>& optional = {})
      : path_(path), in_(path, std::ios::binary) {
    if (!in_)
      throw InputError(path, "", "", "",
                       "a readable file (a formsim run's output; is this a "
                       "run's --out directory?)");
    std::string header;
    std::getline(in_, header);
    const auto cols = split(header);
    for (const std::string& n : needed) {
      const auto it = std::find(cols.begin(), cols.end(), n);
      if (it == cols.end())
        throw InputError(path, "", "", header, "a header with the column " + n);
      index_[n] = static_cast<std::size_t>(it - cols.begin());
    }
    for (const std::string& n : optional) {
      const auto it = std::find(cols.begin(), cols.end(), n);
      if (it != cols.end())
        index_[n] = static_cast<std::size_t>(it - cols.begin());
    }
  }
  bool has(const std::string& col) const { return index_.count(col) > 0; }
  bool next() {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_no_;
      if (line.empty()) continue;
      row_ = split(line);
      return true;
    }
    return false;
  }
  const std::string& text(const std::string& col) const {
    const std::size_t i = index_.at(col);
    if (i >= row_.size()) fail(col, "", "a value");
    return row_[i];
  }
  double num(const std::string& col) const {
    const std::string& s = text(col);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') fail(col, s, "a number");
    return v;
  }
  [[noreturn]] void fail(const std::string& col, const std::string& v,
                         const std::string& what) const {
    throw InputError(path_ + ":" + std::to_string(line_no_ + 1), "", col, v,
                     what);
  }

 private:
  static std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::string cell;
    std::istringstream ss(line);
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
  }
  std::string path_;
  std::ifstream in_;
  std::map<std::string, std::size_t> index_;
  std::vector<std::string> row_;
  std::size_t line_no_ = 0;
};

}  // namespace

Recording loadRecording(const std::string& dir, const sim::Scenario& sc,
                        const std::vector<std::string>& names) {
  Recording rec;
  rec.names = names;
  std::map<std::string, std::size_t> robot_of;
  for (std::size_t i = 0; i < names.size(); ++i)
    robot_of[config::lower(names[i])] = i;
  const auto robot = [&robot_of](const Csv& c, const std::string& col) {
    const auto it = robot_of.find(config::lower(c.text(col)));
    if (it == robot_of.end())
      c.fail(col, c.text(col), "a robot of the run's config");
    return it->second;
  };
  // Frames from trajectories.csv; rows of one tick share its t_s text.
  std::map<std::string, std::size_t> frame_of;
  {
    Csv c((fs::path(dir) / "trajectories.csv").string(),
          {"t_s", "robot", "x_m", "y_m", "theta_rad"},
          {"est_x_m", "est_y_m", "est_theta_rad"});
    const bool estimates =
        c.has("est_x_m") && c.has("est_y_m") && c.has("est_theta_rad");
    while (c.next()) {
      const std::string& t = c.text("t_s");
      auto it = frame_of.find(t);
      if (it == frame_of.end()) {
        it = frame_of.emplace(t, rec.frames.size()).first;
        Frame f;
        f.t_s = c.num("t_s");
        f.poses.assign(names.size(), Pose2{});
        if (estimates) f.estimates.assign(names.size(), Pose2{});
        rec.frames.push_back(std::move(f));
      }
      Frame& f = rec.frames[it->second];
      const std::size_t r = robot(c, "robot");
      f.poses[r] = {c.num("x_m"), c.num("y_m"), c.num("theta_rad")};
      if (estimates && !c.text("est_x_m").empty())
        f.estimates[r] = {c.num("est_x_m"), c.num("est_y_m"),
                          c.num("est_theta_rad")};
    }
  }
  if (rec.frames.empty())
    throw InputError((fs::path(dir) / "trajectories.csv").string(), "", "", "",
                     "at least one row");
  // Followers from metrics.csv.
  {
    Csv c((fs::path(dir) / "metrics.csv").string(),
          {"t_s", "robot", "leader", "x_e_m", "y_e_m", "error_m", "x_m", "y_m",
           "theta_rad", "est_valid", "est_x_m", "est_y_m", "est_theta_rad"});
    while (c.next()) {
      const auto it = frame_of.find(c.text("t_s"));
      if (it == frame_of.end()) continue;  // a tick trajectories.csv lacks
      FollowerView v;
      v.robot = robot(c, "robot");
      v.leader = robot(c, "leader");
      if (v.robot == 0) c.fail("robot", c.text("robot"), "a follower");
      const double d = sc.followers[v.robot - 1].slot.offset_m;
      const double th = c.num("theta_rad");
      const double co = std::cos(th), sn = std::sin(th);
      v.control_W = {c.num("x_m") + d * co, c.num("y_m") + d * sn};
      const double xe = c.num("x_e_m"), ye = c.num("y_e_m");
      v.slot_W = {v.control_W.x + co * xe - sn * ye,
                  v.control_W.y + sn * xe + co * ye};
      v.error_m = c.num("error_m");
      v.estimate_valid = c.num("est_valid") != 0.0;
      if (v.estimate_valid)
        v.estimate_W = {c.num("est_x_m"), c.num("est_y_m"),
                        c.num("est_theta_rad")};
      rec.frames[it->second].followers.push_back(v);
    }
  }
  // Scans from run.rawlog, if it was written.
  const fs::path rawlog = fs::path(dir) / "run.rawlog";
  if (fs::exists(rawlog)) {
    mrpt::obs::CRawlog log;
    if (!log.loadFromRawLogFile(rawlog.string()))
      throw InputError(rawlog.string(), "", "", "",
                       "an MRPT rawlog (as formsim writes it)");
    for (std::size_t i = 0; i < log.size(); ++i) {
      if (log.getType(i) != mrpt::obs::CRawlog::etObservation) continue;
      const auto scan =
          std::dynamic_pointer_cast<mrpt::obs::CObservation2DRangeScan>(
              log.getAsObservation(i));
      if (!scan) continue;
      const std::string& label = scan->sensorLabel;
      const auto at = label.rfind("_laser");
      if (at == std::string::npos) continue;
      const auto r = robot_of.find(config::lower(label.substr(0, at)));
      if (r == robot_of.end()) continue;
      ScanView v;
      v.robot = r->second;
      v.t_s = nav::simSeconds(scan->timestamp);
      const Pose2& X = rec.frames[frameAt(rec, v.t_s + 1e-9)].poses[v.robot];
      const double co = std::cos(X.theta), sn = std::sin(X.theta);
      const double mx = scan->sensorPose.x(), my = scan->sensorPose.y();
      v.sensor_W = {X.x + co * mx - sn * my, X.y + sn * mx + co * my,
                    X.theta + scan->sensorPose.yaw()};
      for (std::size_t k = 0; k < scan->getScanSize(); ++k) {
        if (!scan->getScanRangeValidity(k)) continue;
        const double a = v.sensor_W.theta + scan->getScanAngle(k);
        const double rg = scan->getScanRange(k);
        v.hits_W.push_back(
            {v.sensor_W.x + rg * std::cos(a), v.sensor_W.y + rg * std::sin(a)});
      }
      rec.scans.push_back(std::move(v));
    }
    std::stable_sort(
        rec.scans.begin(), rec.scans.end(),
        [](const ScanView& a, const ScanView& b) { return a.t_s < b.t_s; });
  }
  return rec;
}

std::size_t frameAt(const Recording& rec, double t_s) {
  const auto it =
      std::upper_bound(rec.frames.begin(), rec.frames.end(), t_s,
                       [](double t, const Frame& f) { return t < f.t_s; });
  return it == rec.frames.begin()
             ? 0
             : static_cast<std::size_t>(it - rec.frames.begin()) - 1;
}

Frame frameWithScans(const Recording& rec, std::size_t k) {
  Frame f = rec.frames[k];
  const double t = f.t_s;
  auto it =
      std::upper_bound(rec.scans.begin(), rec.scans.end(), t + 1e-9,
                       [](double x, const ScanView& s) { return x < s.t_s; });
  while (it != rec.scans.begin()) {
    --it;
    if (it->t_s < t - 1.0) break;
    const bool seen =
        std::any_of(f.scans.begin(), f.scans.end(),
                    [&](const ScanView& s) { return s.robot == it->robot; });
    if (!seen) f.scans.push_back(*it);
  }
  return f;
}

std::vector<std::vector<Point2>> trailsUpTo(const Recording& rec, std::size_t k,
                                            double kept_s) {
  Trails tr(kept_s);
  const double t = rec.frames[k].t_s;
  std::size_t first = frameAt(rec, t - kept_s);
  for (std::size_t i = first; i <= k; ++i)
    tr.add(rec.frames[i].t_s, rec.frames[i].poses);
  return tr.paths();
}

void replay(const Recording& rec, const SceneInfo& info,
            const ReplayOptions& opt) {
  Viewer::Options vo;
  vo.title = opt.title;
  vo.width_px = opt.width_px;
  vo.height_px = opt.height_px;
  Viewer viewer(info, vo);
  const std::size_t last = rec.frames.size() - 1;
  const double t_end = rec.frames[last].t_s;
  Playback play(opt.speed);
  std::size_t k = frameAt(rec, opt.start_s);
  const auto status = [&](std::size_t i) {
    char buf[256], speed[32];
    if (play.speed() <= 0.0)
      std::snprintf(speed, sizeof speed, "max");
    else
      std::snprintf(speed, sizeof speed, "x%g", play.speed());
    std::snprintf(buf, sizeof buf,
                  "replay %s   t = %7.2f / %.2f s   frame %zu / %zu   speed "
                  "%s%s",
                  opt.title.c_str(), rec.frames[i].t_s, t_end, i, last, speed,
                  play.paused() ? "   PAUSED" : (i == last ? "   END" : ""));
    // A time bar: where frame i lies in the run.
    constexpr int kBar = 60;
    const int at =
        t_end > 0.0
            ? static_cast<int>(std::lround(kBar * rec.frames[i].t_s / t_end))
            : kBar;
    std::string bar = "0 s [" + std::string(static_cast<std::size_t>(at), '=') +
                      "|" +
                      std::string(static_cast<std::size_t>(kBar - at), ' ') +
                      "] " + config::formatReal(t_end) + " s";
    std::vector<std::string> lines{buf, bar, keysHelp(true)};
    for (auto& l : symbolsHelp(info, false)) lines.push_back(l);
    return lines;
  };
  if (!opt.snapshots.empty()) {
    for (const SnapshotRequest& q : opt.snapshots) {
      if (q.t_s > t_end + 1e-9)
        throw InputError("--gui-snapshot", "", "",
                         q.path + "@" + config::formatReal(q.t_s),
                         "a time within the run, at most " +
                             config::formatReal(t_end) + " s");
      std::size_t i = frameAt(rec, q.t_s);
      if (rec.frames[i].t_s < q.t_s - 1e-9 && i < last) ++i;
      const Frame f = frameWithScans(rec, i);
      const auto tr = trailsUpTo(rec, i);
      viewer.show(f, tr, status(i));
      viewer.snapshot(q.path, f, tr, status(i));
    }
    return;
  }
  using clock = std::chrono::steady_clock;
  // Playing: the frame due at anchor_t + (wall - anchor_wall) * speed.
  auto anchor_wall = clock::now();
  double anchor_t = rec.frames[k].t_s;
  const auto reanchor = [&] {
    anchor_wall = clock::now();
    anchor_t = rec.frames[k].t_s;
  };
  const auto jump = [&](double dt) {
    k = frameAt(rec, rec.frames[k].t_s + dt);
    reanchor();
  };
  while (viewer.isOpen()) {
    bool quit = false;
    for (const Action a : viewer.poll()) switch (a) {
        case Action::quit:
          quit = true;
          break;
        case Action::pause:
          play.setPaused(!play.paused());
          if (!play.paused() && k == last) k = 0;
          reanchor();
          break;
        case Action::step:
          play.setPaused(true);
          k = std::min(k + 1, last);
          break;
        case Action::step_back:
          play.setPaused(true);
          k = k > 0 ? k - 1 : 0;
          break;
        case Action::jump_forward:
          jump(10.0);
          break;
        case Action::jump_back:
          jump(-10.0);
          break;
        case Action::to_start:
          k = 0;
          reanchor();
          break;
        case Action::to_end:
          k = last;
          reanchor();
          break;
        case Action::faster:
          play.faster();
          reanchor();
          break;
        case Action::slower:
          play.slower();
          reanchor();
          break;
        default:
          viewer.apply(a);
      }
    if (quit) break;
    viewer.show(frameWithScans(rec, k), trailsUpTo(rec, k), status(k));
    std::this_thread::sleep_for(std::chrono::milliseconds(33));
    if (!play.paused() && k < last) {
      if (play.speed() <= 0.0) {
        ++k;
      } else {
        const double wall =
            std::chrono::duration<double>(clock::now() - anchor_wall).count();
        k = std::max(k, frameAt(rec, anchor_t + wall * play.speed()));
      }
    }
  }
}

}  // namespace formsim::viz
