#include "formsim/nav/reactive_leader.h"

#include <mrpt/config/CConfigFile.h>
#include <mrpt/math/CPolygon.h>
#include <mrpt/nav/reactive/CReactiveNavigationSystem.h>
#include <mrpt/nav/reactive/TWaypoint.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string_view>

#include "formsim/core/error.h"
#include "formsim/core/share.h"
#include "formsim/nav/sim_clock.h"
#include "formsim/nav/simulated_robot.h"

namespace formsim::nav {

void ReactiveNavParams::visit(params::Visitor& v) {
  v.realList("nav_waypoints_m", waypoints_m, "m",
             "reactive_nav driver: waypoints in W as x1 y1 x2 y2 ...");
  v.real("nav_tolerance_m", tolerance_m, "m",
         "reactive_nav driver: a waypoint counts as reached within this "
         "distance (of the leader's odometry pose)",
         params::Range::positive());
  v.real("nav_rate_hz", rate_hz, "Hz",
         "reactive_nav driver: navigator steps per second (at most the "
         "control rate)",
         params::Range::positive());
  v.text("nav_config", config,
         "reactive_nav driver: MRPT reactive-navigation .ini (PTGs, "
         "holonomic method), relative to this file; empty: the shipped "
         "share/formsim/reactive_nav_burger.ini");
  v.real("nav_margin_m", margin_m, "m",
         "reactive_nav driver: margin around the footprint in the PTG "
         "collision checks",
         params::Range::nonNegative());
  v.real("nav_waypoint_timeout_s", waypoint_timeout_s, "s",
         "reactive_nav driver: a waypoint not reached within this time of "
         "becoming the target is given up on (skipped or the navigation "
         "fails, nav_skip_unreachable); 0: 30 s + 3 times the straight-line "
         "time at the navigator's top speed",
         params::Range::nonNegative());
  v.flag("nav_skip_unreachable", skip_unreachable,
         "reactive_nav driver: a waypoint given up on (timed out, or MRPT "
         "found its way blocked) is skipped and the next one tried; false: "
         "the navigation fails and the leader stops");
  v.real("nav_max_leg_m", max_leg_m, "m",
         "reactive_nav driver: legs longer than this are split into equal "
         "sub-legs by intermediate targets (at most the PTGs' refDistance); "
         "0: never split",
         params::Range::nonNegative());
  v.real("nav_max_v_mps", max_v_mps, "m/s",
         "reactive_nav driver: the leader's top speed, a limit on the "
         "navigator's commands (below the followers' top speed they can "
         "catch up after a detour); 0: nav_config's robotMax_V_mps",
         params::Range::nonNegative());
}

namespace {
std::FILE* g_event_stream = nullptr;

/// A number as the shortest text that reads back to it (%.17g at most).
std::string num(double v) {
  char buf[32];
  for (int prec = 6; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}
}  // namespace

void streamEventsTo(std::FILE* stream) { g_event_stream = stream; }

std::FILE* eventStream() { return g_event_stream; }

std::string defaultNavConfigPath() {
  // formsim/core/share.h: $FORMSIM_SHARE_DIR, else next to the executable.
  const std::string share = formsim::shareDir();
  return (std::filesystem::path(share.empty() ? "share/formsim" : share) /
          "reactive_nav_burger.ini")
      .string();
}

namespace {

/// MRPT's reactive navigator, with formsim's event and clock handling.
class Navigator final : public mrpt::nav::CReactiveNavigationSystem {
 public:
  explicit Navigator(mrpt::nav::CRobot2NavInterface& robot)
      : CReactiveNavigationSystem(robot, /*enableConsoleOutput=*/false,
                                  /*enableLogFile=*/false) {
    // MRPT's wall-clock profilers would print their tables at exit.
    m_timelogger.enable(false);
    m_timlog_delays.enable(false);
  }
};

/// The messages of an MRPT exception without its banner, source locations
/// and backtrace: MRPT's what() holds one "Message: ..." line per level.
std::string mrptMessage(const std::string& what) {
  std::istringstream in(what);
  std::string line, out;
  while (std::getline(in, line)) {
    const auto m = line.find("Message:");
    if (m == std::string::npos) continue;
    std::string msg = line.substr(m + 8);
    msg.erase(0, msg.find_first_not_of(' '));
    while (!msg.empty() && (msg.back() == ' ' || msg.back() == '\r'))
      msg.pop_back();
    if (msg.empty() || out.find(msg) != std::string::npos) continue;
    out += (out.empty() ? "" : "; ") + msg;
  }
  if (out.empty()) {  // not MRPT's format: its first line
    std::istringstream again(what);
    std::getline(again, out);
  }
  return out;
}

}  // namespace

struct ReactiveLeader::Impl {
  explicit Impl(SimulatedRobot& r, const ReactiveNavParams& p)
      : robot(r), nav(r), params(p), due(1.0 / p.rate_hz, 1e-9 / p.rate_hz) {}
  SimulatedRobot& robot;
  Navigator nav;
  ReactiveNavParams params;
  PeriodicSchedule due;
  std::size_t total = 0;
  bool started = false;  ///< a sequence was handed to MRPT
  bool done = false;     ///< every waypoint reached or skipped
  bool failed = false;
  std::string failure;
  std::vector<Point2> wp;  ///< the scenario's waypoints
  std::vector<char> reached, skipped;
  /// The MRPT sequence now running: its point e is a target on the way to
  /// scenario waypoint user_of[e] (the waypoint itself if final[e]).
  std::vector<int> user_of;
  std::vector<char> final;
  int target = -1;              ///< scenario waypoint now targeted
  double target_since_s = 0.0;  ///< when it became the target
  double target_limit_s = 0.0;  ///< its time limit
  std::size_t raw_seen = 0;     ///< robot events already translated
  std::vector<NavEvent> events;
  double v_max = 0.2;

  // The stream's collapse state: the last line printed (its key) and how
  // often it came again since.
  std::string last_key, last_text;
  std::size_t repeats = 0;
  double last_t = 0.0, repeat_last_s = 0.0;
  double now_s = 0.0;           ///< the current navigation step's sim time
  std::string name = "leader";  ///< on the event stream

  std::string describe(const NavEvent& e) const {
    std::string s = toString(e.type);
    if (e.waypoint >= 0)
      s += " (waypoint " + std::to_string(e.waypoint) + " of " +
           std::to_string(total) + ": " + num(wp[e.waypoint].x) + " " +
           num(wp[e.waypoint].y) + ")";
    return s;
  }
  void printLine(double t, const std::string& text,
                 const std::string& suffix) const {
    std::FILE* f = g_event_stream;
    std::fprintf(f, "%s[%8.2f s] %s: %s%s\n", isatty(fileno(f)) ? "\r" : "", t,
                 name.c_str(), text.c_str(), suffix.c_str());
    std::fflush(f);
  }
  void flush() {
    if (!g_event_stream || repeats == 0) return;
    printLine(repeat_last_s, last_text,
              " (repeated " + std::to_string(repeats) + " more times since " +
                  num(last_t) + " s)");
    repeats = 0;
  }
  /// A line on the event stream; the same line back to back is counted.
  void stream(double t, const std::string& key, const std::string& text) {
    if (!g_event_stream) return;
    if (key == last_key) {
      ++repeats;
      repeat_last_s = t;
      return;
    }
    flush();
    last_key = key;
    last_text = text;
    last_t = t;
    printLine(t, text, "");
  }
  void emit(double t, NavEvent::Type type, int waypoint) {
    const NavEvent e{t, type, waypoint};
    events.push_back(e);
    stream(t, std::string(toString(type)) + "#" + std::to_string(waypoint),
           describe(e));
  }
  /// MRPT's navigator's own log lines (errors only), on the same stream.
  void mrptLog(std::string_view msg) {
    const std::string m = mrptMessage(std::string(msg));
    stream(now_s, "mrpt:" + m, "MRPT: " + m);
  }

  /// Hands MRPT the sequence from scenario waypoint `from` on, starting at
  /// `here` (long legs split), and makes `from` the target at t.
  void startFrom(std::size_t from, Point2 here, double t) {
    mrpt::nav::TWaypointSequence seq;
    user_of.clear();
    final.clear();
    const double L = params.max_leg_m;
    const double mid_tol = std::max(params.tolerance_m, 0.25 * L);
    Point2 prev = here;
    for (std::size_t i = from; i < wp.size(); ++i) {
      const double d = std::hypot(wp[i].x - prev.x, wp[i].y - prev.y);
      const int parts = L > 0.0 ? static_cast<int>(std::ceil(d / L - 1e-9)) : 1;
      for (int k = 1; k < parts; ++k) {
        const double a = static_cast<double>(k) / parts;
        seq.waypoints.emplace_back(prev.x + a * (wp[i].x - prev.x),
                                   prev.y + a * (wp[i].y - prev.y), mid_tol,
                                   /*allow_skip=*/false);
        user_of.push_back(static_cast<int>(i));
        final.push_back(0);
      }
      seq.waypoints.emplace_back(wp[i].x, wp[i].y, params.tolerance_m,
                                 /*allow_skip=*/false);
      user_of.push_back(static_cast<int>(i));
      final.push_back(1);
      prev = wp[i];
    }
    if (!started) emit(t, NavEvent::Type::navigation_start, -1);
    nav.navigateWaypoints(seq);
    started = true;
    newTarget(static_cast<int>(from), here, t);
  }
  void newTarget(int i, Point2 here, double t) {
    target = i;
    target_since_s = t;
    const double d = std::hypot(wp[i].x - here.x, wp[i].y - here.y);
    target_limit_s = params.waypoint_timeout_s > 0.0 ? params.waypoint_timeout_s
                                                     : 30.0 + 3.0 * d / v_max;
    emit(t, NavEvent::Type::new_waypoint_target, i);
  }
  Point2 pose() {
    mrpt::math::TPose2D p, o;
    mrpt::math::TTwist2D v;
    mrpt::system::TTimeStamp ts;
    std::string frame = "map";
    robot.getCurrentPoseAndSpeeds(p, v, ts, o, frame);
    return {p.x, p.y};
  }
  /// Gives up on the current target: skip it or fail.
  void giveUp(double t, const std::string& why) {
    const int i = target;
    if (nav.getCurrentState() == mrpt::nav::CAbstractNavigator::NAVIGATING)
      nav.cancel();
    if (params.skip_unreachable) {
      skipped[i] = 1;
      emit(t, NavEvent::Type::waypoint_skipped, i);
      if (static_cast<std::size_t>(i) + 1 < wp.size()) {
        startFrom(static_cast<std::size_t>(i) + 1, pose(), t);
        return;
      }
      done = true;
      emit(t, NavEvent::Type::navigation_end, -1);
      robot.stop(false);
      return;
    }
    failed = true;
    failure = "waypoint " + std::to_string(i) + " (" + num(wp[i].x) + " " +
              num(wp[i].y) + ") " + why + " at t = " + num(t) + " s";
    robot.stop(false);
  }
  /// The robot's new raw MRPT events, per scenario waypoint. MRPT's own
  /// start and end are replaced by formsim's (once per run, not per
  /// sequence handed to MRPT).
  void translate(double t) {
    const auto& raw = robot.events();
    while (raw_seen < raw.size()) {
      const NavEvent e = raw[raw_seen++];
      using T = NavEvent::Type;
      const bool has = e.waypoint >= 0 &&
                       static_cast<std::size_t>(e.waypoint) < user_of.size();
      const int u =
          has ? user_of[static_cast<std::size_t>(e.waypoint)] : target;
      switch (e.type) {
        case T::navigation_start:
        case T::navigation_end:
          break;
        case T::new_waypoint_target:
          if (u != target) newTarget(u, pose(), e.t_s);
          break;
        case T::waypoint_reached:
        case T::waypoint_skipped:
          if (has && final[static_cast<std::size_t>(e.waypoint)]) {
            (e.type == T::waypoint_reached ? reached : skipped)[u] = 1;
            emit(e.t_s, e.type, u);
            if (reachedAll()) {
              done = true;
              emit(e.t_s, T::navigation_end, -1);
              raw_seen = raw.size();
              return;
            }
          }
          break;
        case T::navigation_error: {
          emit(e.t_s, e.type, u);
          raw_seen = raw.size();  // the rest belongs to the old sequence
          const auto& why = nav.getErrorReason();
          giveUp(t, "not reachable (MRPT: " +
                        (why.error_msg.empty() ? std::string("navigation error")
                                               : why.error_msg) +
                        ")");
          return;
        }
        default:
          emit(e.t_s, e.type, u);
      }
    }
  }
  bool reachedAll() const {
    for (std::size_t i = 0; i < wp.size(); ++i)
      if (!reached[i] && !skipped[i]) return false;
    return true;
  }
};

void ReactiveLeader::setName(const std::string& name) { impl_->name = name; }

ReactiveLeader::ReactiveLeader(SimulatedRobot& robot,
                               const ReactiveNavParams& p,
                               const std::string& config_path,
                               const NavFootprint& shape)
    : impl_(std::make_unique<Impl>(robot, p)) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(config_path, ec))
    throw InputError(config_path, "", "", "",
                     "an MRPT reactive-navigation .ini file (not found)");
  ScopedSimClock clock(0.0);
  Navigator& nav = impl_->nav;
  nav.setMinLoggingLevel(mrpt::system::LVL_ERROR);
  try {
    mrpt::config::CConfigFile cfg(config_path);
    nav.loadConfigFile(cfg);
  } catch (const std::exception& e) {
    throw InputError(config_path, "", "", "",
                     "a valid MRPT reactive-navigation config (MRPT: " +
                         mrptMessage(e.what()) + ")");
  }
  if (p.max_v_mps > 0.0) {
    auto& limits =
        nav.params_abstract_ptg_navigator.robot_absolute_speed_limits;
    if (limits.robotMax_V_mps > 0.0 && p.max_v_mps > limits.robotMax_V_mps)
      throw InputError(config_path, "", "", "",
                       "a navigator whose robotMax_V_mps (" +
                           num(limits.robotMax_V_mps) +
                           " m/s) is at least the leader's nav_max_v_mps = " +
                           num(p.max_v_mps) +
                           " m/s (a limit above it would have no effect)");
    limits.robotMax_V_mps = p.max_v_mps;
  }
  // Never read or write PTG cache files: MRPT fails to open a file in a
  // directory that cannot exist and computes the grids instead.
  nav.params_abstract_ptg_navigator.ptg_cache_files_directory =
      "/proc/formsim-no-ptg-cache";
  mrpt::math::CPolygon poly;
  const double hx = 0.5 * shape.length_m + p.margin_m;
  const double hy = 0.5 * shape.width_m + p.margin_m;
  poly.AddVertex(shape.centre_x_m - hx, -hy);
  poly.AddVertex(shape.centre_x_m + hx, -hy);
  poly.AddVertex(shape.centre_x_m + hx, hy);
  poly.AddVertex(shape.centre_x_m - hx, hy);
  nav.changeRobotShape(poly);
  try {
    nav.initialize();
  } catch (const std::exception& e) {
    throw InputError(config_path, "", "", "",
                     "a reactive-navigation config MRPT can initialise "
                     "(MRPT: " +
                         mrptMessage(e.what()) + ")");
  }
  Impl& m = *impl_;
  // MRPT's navigator logs its errors (an exception in a step, the error
  // state) to the console with backtraces: formsim puts their message on
  // the event stream instead.
  nav.logging_enable_console_output = false;
  Impl* self = impl_.get();
  nav.logRegisterCallback(
      [self](std::string_view msg, const mrpt::system::VerbosityLevel level,
             std::string_view, const mrpt::Clock::time_point) {
        if (level >= mrpt::system::LVL_ERROR) self->mrptLog(msg);
      });
  const double vmax = nav.params_abstract_ptg_navigator
                          .robot_absolute_speed_limits.robotMax_V_mps;
  if (vmax > 0.0) m.v_max = vmax;
  for (std::size_t i = 0; i + 1 < p.waypoints_m.size(); i += 2)
    m.wp.push_back({p.waypoints_m[i], p.waypoints_m[i + 1]});
  m.total = m.wp.size();
  m.reached.assign(m.total, 0);
  m.skipped.assign(m.total, 0);
}

ReactiveLeader::~ReactiveLeader() = default;

void ReactiveLeader::tick(double t_s) {
  Impl& m = *impl_;
  if (!m.due.due(t_s) || m.wp.empty() || m.done || m.failed) return;
  ScopedSimClock clock(t_s);
  m.now_s = t_s;
  if (!m.started) m.startFrom(0, m.pose(), t_s);
  m.nav.navigationStep();
  m.translate(t_s);
  if (m.done || m.failed || m.target < 0) return;
  if (t_s - m.target_since_s > m.target_limit_s + 1e-9) {
    m.emit(t_s, NavEvent::Type::waypoint_timeout, m.target);
    m.giveUp(t_s, "not reached within " + num(m.target_limit_s) + " s");
  }
}

std::size_t ReactiveLeader::waypointsTotal() const { return impl_->total; }

std::size_t ReactiveLeader::waypointsReached() const {
  std::size_t n = 0;
  for (char r : impl_->reached) n += r ? 1 : 0;
  return n;
}

std::size_t ReactiveLeader::waypointsSkipped() const {
  std::size_t n = 0;
  for (char r : impl_->skipped) n += r ? 1 : 0;
  return n;
}

bool ReactiveLeader::finished() const {
  return impl_->wp.empty() || impl_->done || impl_->failed;
}

bool ReactiveLeader::failed() const { return impl_->failed; }

const std::string& ReactiveLeader::failure() const { return impl_->failure; }

const std::vector<NavEvent>& ReactiveLeader::events() const {
  return impl_->events;
}

void ReactiveLeader::flushEvents() { impl_->flush(); }

}  // namespace formsim::nav
