// formsim viz: the GUI's options, and the plugin through which the formsim
// app opens its window.
//
// The formsim app does not link the GUI (MRPT's gui module, wxWidgets,
// GTK: ~70 more shared libraries, ~0.15 s more at every start of a
// headless run): with --gui it loads the module formsim-gui.so (found
// beside the executable, or in <exe>/../<libdir>/formsim) with dlopen and
// reaches the live view through GuiPlugin. This header needs no GUI
// library.
#pragma once

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "formsim/core/error.h"

namespace formsim::sim {
class Observer;
class Simulation;
struct Scenario;
struct Result;
}  // namespace formsim::sim

namespace formsim::viz {

/// "FILE@T" of --gui-snapshot: write FILE (PNG) at sim time T [s].
struct SnapshotRequest {
  std::string path;
  double t_s = 0.0;
};

/// Parses "FILE@T" (the last '@' splits; T >= 0, finite). Throws
/// InputError naming `flag` and what was expected.
inline SnapshotRequest parseSnapshot(const std::string& text,
                                     const std::string& flag) {
  const auto at = text.rfind('@');
  const std::string expected =
      "FILE@T: a PNG path, '@', a sim time T >= 0 in seconds (e.g. "
      "snap.png@12.5)";
  if (at == std::string::npos || at == 0 || at + 1 == text.size())
    throw InputError(flag, "", "", text, expected);
  SnapshotRequest r;
  r.path = text.substr(0, at);
  const std::string t = text.substr(at + 1);
  char* end = nullptr;
  r.t_s = std::strtod(t.c_str(), &end);
  if (end == t.c_str() || *end != '\0' || !std::isfinite(r.t_s) || r.t_s < 0)
    throw InputError(flag, "", "", text, expected);
  return r;
}

struct LiveOptions {
  double speed = 1.0;  ///< sim s per wall s; 0: as fast as possible
  /// Written at the first tick at or after each time (sorted here).
  std::vector<SnapshotRequest> snapshots;
  /// Set to SIGINT when the user quits (null: quitting only closes).
  volatile std::sig_atomic_t* stop = nullptr;
  unsigned width_px = 1024, height_px = 768;
};

/// What formsim-gui.so gives the formsim app.
struct GuiPlugin {
  /// requireDisplay() (viewer.h).
  void (*require_display)(const std::string& flag);
  /// A LiveView (live.h) over `simu`.
  std::unique_ptr<sim::Observer> (*make_live_view)(const sim::Simulation& simu,
                                                   const sim::Scenario& sc,
                                                   const LiveOptions& opt);
  /// LiveView::finish() of a view make_live_view() made.
  void (*finish)(sim::Observer& view, const sim::Result& r);
};

/// The module's file name and its one exported function, which returns
/// the plugin (static storage).
inline constexpr const char* kGuiPluginFile = "formsim-gui.so";
inline constexpr const char* kGuiPluginEntry = "formsim_gui_plugin";

}  // namespace formsim::viz
