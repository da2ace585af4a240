// formsim viz: the live 3-D window (MRPT CDisplayWindow3D) over a
// FormationScene, its keys, its playback state and its snapshots; shared by
// formsim --gui and formsim-replay.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "formsim/viz/frame.h"
#include "formsim/viz/options.h"
#include "formsim/viz/scene.h"

namespace formsim::viz {

/// Throws InputError (where = `flag`) if no X display can be opened:
/// DISPLAY unset or empty, or the server named by it unreachable. Call
/// before anything else of the GUI: MRPT's window would abort instead.
void requireDisplay(const std::string& flag);

/// What the keys do; applied by Playback::key().
enum class Action {
  none,
  quit,          ///< q, Esc (or the window closed)
  pause,         ///< space: pause / resume
  step,          ///< s, '.', right arrow: one tick (live), one frame (replay)
  step_back,     ///< left arrow (replay)
  faster,        ///< + or =: speed x2
  slower,        ///< -: speed / 2
  jump_forward,  ///< page down, up arrow: +10 s (replay)
  jump_back,     ///< page up, down arrow: -10 s (replay)
  to_start,      ///< home (replay)
  to_end,        ///< end (replay)
  follow,        ///< c: camera following the formation on / off
  top_view,      ///< t: top-down / oblique view
};
/// The action of an MRPT key code (mrpt/gui/keycodes.h).
Action actionOfKey(int mrpt_key);

/// Real-time pacing: sim time advances at `speed` x wall time (0: as fast
/// as possible), anchored anew at every speed change or resume.
class Playback {
 public:
  explicit Playback(double speed) : speed_(speed) {}
  double speed() const { return speed_; }
  bool paused() const { return paused_; }
  void setPaused(bool p);
  void faster();
  void slower();
  /// Sleeps until sim time t_s is due (no sleep at speed 0 or paused).
  void waitUntil(double t_s);
  /// Measured sim s per wall s over the last second or so (0: unknown).
  double realTimeFactor() const { return rtf_; }
  void reanchor() { anchored_ = false; }

 private:
  double speed_;
  bool paused_ = false;
  bool anchored_ = false;
  double t0_sim_ = 0.0, t0_wall_ = 0.0;
  double rtf_ = 0.0, rtf_sim_ = 0.0, rtf_wall_ = 0.0;
};

class Viewer {
 public:
  struct Options {
    std::string title = "formsim";
    unsigned width_px = 1024, height_px = 768;
  };
  /// Opens the window (requireDisplay() first) and builds the scene.
  Viewer(SceneInfo info, Options opt);
  ~Viewer();
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  /// Draws `f` (camera on the robots' centroid while following).
  void show(const Frame& f, const std::vector<std::vector<Point2>>& trails,
            const std::vector<std::string>& status);
  /// The keys pressed since the last call (as actions; quit when the
  /// window was closed).
  std::vector<Action> poll();
  bool isOpen() const;
  /// Applies the view actions (follow, top_view); others are ignored.
  void apply(Action a);

  /// Writes `path` (PNG) of `f`: the scene of the window rendered off-screen
  /// at the window's size, seen from straight above (a 10 degree perspective
  /// from high up: the ground at a known scale, px_per_m) centred
  /// on the robots' centroid, at a scale that fits every robot with a 1.5 m
  /// margin (20 to 400 px per metre); and `path`.json beside it: t_s,
  /// width_px, height_px, centre_x_m, centre_y_m, px_per_m and per robot its
  /// name, pose and pixel (px = W/2 + (x - cx) s, py = H/2 - (y - cy) s,
  /// row 0 at the top). Throws OutputError if it cannot be written.
  void snapshot(const std::string& path, const Frame& f,
                const std::vector<std::vector<Point2>>& trails,
                const std::vector<std::string>& status);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formsim::viz
