#include "formsim/viz/live.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/sensors/laser.h"

namespace formsim::viz {

SceneInfo sceneInfo(const sim::Scenario& sc,
                    const std::vector<std::string>& names,
                    const world::OccupancyWorld* world) {
  SceneInfo in;
  in.names = names;
  in.length_m = sc.burger.length_m;
  in.width_m = sc.burger.width_m;
  in.height_m = sc.burger.height_m;
  in.chassis_x_m = sc.burger.chassis_x_m;
  in.scan_height_m = sc.laser.mount_z_m;
  in.link_late_s = 2.0 / sc.link.rate_hz;
  in.world = world;
  return in;
}

std::string keysHelp(bool replay) {
  return replay ? "keys: space play  <- -> frame  up/down 10 s  home/end  "
                  "+/- speed  c follow  t top  q quit"
                : "keys: space pause  s step  +/- speed  c follow  t top "
                  "view  q quit";
}

std::vector<std::string> symbolsHelp(const SceneInfo& info, bool link_known) {
  std::vector<std::string> out{
      "x slot (line to it: error)  outline: follower's estimate of its "
      "leader  dots: laser hits",
      "dark outline: a robot's estimate of its own pose, its localization "
      "(line to it: its error)"};
  char buf[160];
  if (link_known)
    std::snprintf(buf, sizeof buf,
                  "links: grey ok, orange late (newest message > %.2f s "
                  "old), magenta message lost",
                  info.link_late_s);
  else
    std::snprintf(buf, sizeof buf,
                  "links: grey (a run's files do not record the link's "
                  "messages)");
  out.push_back(buf);
  return out;
}

namespace {
/// The hits of `s` in W.
ScanView scanView(const sensors::LaserScan& s, const sensors::LaserParams& p) {
  ScanView v;
  v.robot = s.robot;
  v.t_s = s.t_s;
  v.sensor_W = s.sensor_W;
  for (std::size_t k = 0; k < s.ranges.size(); ++k) {
    if (!s.valid[k]) continue;
    const double a = s.sensor_W.theta + sensors::beamAngle(p, k);
    v.hits_W.push_back({s.sensor_W.x + s.ranges[k] * std::cos(a),
                        s.sensor_W.y + s.ranges[k] * std::sin(a)});
  }
  return v;
}
}  // namespace

struct LiveView::Impl {
  LiveOptions opt;
  sim::Scenario sc;
  std::string scenario_name;
  double duration_s = 0.0;
  SceneInfo info;
  std::unique_ptr<Viewer> viewer;
  Playback playback;
  Trails trails;
  Frame frame;
  std::vector<double> lost_at;  ///< per follower: last loss seen [s]
  std::vector<std::size_t> lost_prev;
  std::size_t next_snapshot = 0;
  double last_draw_wall = -1e9;
  bool quit = false, stepping = false;
  std::string outcome;
  Impl(LiveOptions o, const sim::Scenario& s)
      : opt(std::move(o)), sc(s), playback(opt.speed) {}
  std::vector<std::string> status() const;
  void draw();
  /// Applies the keys pressed; true if one asked to advance one tick.
  void handleKeys();
};

LiveView::LiveView(const sim::Simulation& simu, const sim::Scenario& sc,
                   LiveOptions opt)
    : impl_(std::make_unique<Impl>(std::move(opt), sc)) {
  requireDisplay("--gui");
  Impl& m = *impl_;
  std::sort(m.opt.snapshots.begin(), m.opt.snapshots.end(),
            [](const SnapshotRequest& a, const SnapshotRequest& b) {
              return a.t_s < b.t_s;
            });
  m.scenario_name = sc.scenario.name;
  m.duration_s = sc.scenario.duration_s;
  Viewer::Options vo;
  vo.title = "formsim: " + sc.scenario.name;
  vo.width_px = m.opt.width_px;
  vo.height_px = m.opt.height_px;
  for (const SnapshotRequest& q : m.opt.snapshots)
    if (q.t_s > m.duration_s + 1e-9)
      throw InputError("--gui-snapshot", "", "",
                       q.path + "@" + config::formatReal(q.t_s),
                       "a time within the run, at most [scenario] "
                       "duration_s = " +
                           config::formatReal(m.duration_s) + " s");
  m.info = sceneInfo(sc, simu.robotNames(), simu.world());
  m.viewer = std::make_unique<Viewer>(m.info, vo);
}

LiveView::~LiveView() = default;

std::vector<std::string> LiveView::Impl::status() const {
  char buf[256];
  const double rtf = playback.realTimeFactor();
  char speed[32];
  if (playback.speed() <= 0.0)
    std::snprintf(speed, sizeof speed, "max");
  else
    std::snprintf(speed, sizeof speed, "x%g", playback.speed());
  char rtf_text[32] = "-";  // not measured yet (the first second)
  if (rtf > 0.0) std::snprintf(rtf_text, sizeof rtf_text, "x%.3g", rtf);
  std::snprintf(buf, sizeof buf,
                "%s   t = %7.2f / %.2f s   speed %s   real time %s%s%s",
                scenario_name.c_str(), frame.t_s, duration_s, speed, rtf_text,
                playback.paused() ? "   PAUSED" : "",
                outcome.empty() ? "" : ("   " + outcome).c_str());
  std::vector<std::string> lines{buf, keysHelp(false)};
  for (auto& l : symbolsHelp(info, true)) lines.push_back(l);
  return lines;
}

void LiveView::Impl::draw() {
  viewer->show(frame, trails.paths(), status());
  last_draw_wall = std::chrono::duration<double>(
                       std::chrono::steady_clock::now().time_since_epoch())
                       .count();
}

void LiveView::Impl::handleKeys() {
  for (const Action a : viewer->poll()) switch (a) {
      case Action::quit:
        quit = true;
        if (opt.stop && *opt.stop == 0) *opt.stop = SIGINT;
        break;
      case Action::pause:
        playback.setPaused(!playback.paused());
        stepping = false;
        break;
      case Action::step:
        playback.setPaused(true);
        stepping = true;
        break;
      case Action::faster:
        playback.faster();
        break;
      case Action::slower:
        playback.slower();
        break;
      default:
        viewer->apply(a);
    }
}

void LiveView::onTick(const sim::TickView& tick) {
  Impl& m = *impl_;
  Frame& f = m.frame;
  f.t_s = tick.t_s;
  f.poses = *tick.poses;
  if (tick.estimates)
    f.estimates = *tick.estimates;
  else
    f.estimates.clear();
  const auto& samples = *tick.followers;
  f.followers.resize(samples.size());
  m.lost_at.resize(samples.size(), -1e9);
  m.lost_prev.resize(samples.size(), 0);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const sim::FollowerSample& s = samples[k];
    FollowerView& v = f.followers[k];
    v.robot = s.robot.index;
    v.leader = s.leader.index;
    v.slot_W = s.slot_W;
    const Pose2& F = f.poses[v.robot];
    const double c = std::cos(F.theta), sn = std::sin(F.theta);
    // e = R(thF)^T (slot - control point).
    v.control_W = {s.slot_W.x - (c * s.x_e_m - sn * s.y_e_m),
                   s.slot_W.y - (sn * s.x_e_m + c * s.y_e_m)};
    v.error_m = s.error_m;
    v.estimate_valid = s.estimate_valid;
    v.estimate_W = s.estimate.pose;
    v.link_known = true;
    v.link_age_s = std::isnan(s.link_stamp_s)
                       ? std::numeric_limits<double>::infinity()
                       : tick.t_s - s.link_stamp_s;
    if (s.link_lost > m.lost_prev[k]) m.lost_at[k] = tick.t_s;
    m.lost_prev[k] = s.link_lost;
    v.link_lost_now = tick.t_s - m.lost_at[k] < 0.5;
    v.link_sent = s.link_sent;
    v.link_lost = s.link_lost;
  }
  if (tick.scans)
    for (const sensors::LaserScan& s : *tick.scans) {
      ScanView sv = scanView(s, m.sc.laser);
      auto it =
          std::find_if(f.scans.begin(), f.scans.end(),
                       [&](const ScanView& o) { return o.robot == s.robot; });
      if (it == f.scans.end())
        f.scans.push_back(std::move(sv));
      else
        *it = std::move(sv);
    }
  m.trails.add(tick.t_s, f.poses);

  m.handleKeys();
  while (m.next_snapshot < m.opt.snapshots.size() &&
         m.opt.snapshots[m.next_snapshot].t_s <= tick.t_s + 1e-9) {
    m.viewer->snapshot(m.opt.snapshots[m.next_snapshot].path, f,
                       m.trails.paths(), m.status());
    ++m.next_snapshot;
  }
  if (m.quit) return;
  const double now = std::chrono::duration<double>(
                         std::chrono::steady_clock::now().time_since_epoch())
                         .count();
  if (m.playback.paused() || now - m.last_draw_wall >= 1.0 / 30.0) m.draw();
  if (m.stepping) {
    // One tick done: wait for the next key.
    m.stepping = false;
    m.draw();
  }
  while (m.playback.paused() && !m.quit && !m.stepping) {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    m.handleKeys();
    if (m.playback.paused()) m.draw();
  }
  m.playback.waitUntil(tick.t_s);
}

void LiveView::finish(const sim::Result& r) {
  Impl& m = *impl_;
  m.outcome = r.stopped.empty() ? "run complete" : "stopped: " + r.stopped;
  m.playback.setPaused(false);
  // A signal (or quitting) ended the run, or one comes while the window
  // waits: it closes as a headless run would end.
  const auto stopped = [&m] { return m.opt.stop && *m.opt.stop != 0; };
  if (m.quit || !m.opt.snapshots.empty() || stopped()) return;
  m.outcome += " (q to close)";
  m.draw();
  while (!m.quit && !stopped()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (const Action a : m.viewer->poll()) {
      if (a == Action::quit) m.quit = true;
      m.viewer->apply(a);
    }
    m.draw();
  }
}

}  // namespace formsim::viz
