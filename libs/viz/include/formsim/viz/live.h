// formsim viz: formsim --gui, the live window as a simulation observer.
//
// Every control tick: the keys are read (pause, step, speed, camera,
// quit), the tick is paced to `speed` x real time (0: as fast as
// possible), and the window is redrawn at most ~30 times per wall second
// (every tick while paused or stepping, and at each snapshot time).
// While paused the simulation waits inside onTick. Quitting (q, Esc, the
// window closed) sets *stop, which ends the run after that tick as a
// SIGINT would (outputs written up to there).
#pragma once

#include <csignal>
#include <memory>
#include <string>
#include <vector>

#include "formsim/sim/simulation.h"
#include "formsim/viz/viewer.h"

namespace formsim::viz {

class LiveView : public sim::Observer {
 public:
  /// Opens the window (requireDisplay() first: throws InputError without
  /// a display).
  LiveView(const sim::Simulation& simu, const sim::Scenario& sc,
           LiveOptions opt);
  ~LiveView() override;
  void onTick(const sim::TickView& tick) override;
  /// After the run: draws the last tick with the run's outcome and, unless
  /// the user quit or snapshots were asked for, keeps the window open
  /// until it is closed (q, Esc).
  void finish(const sim::Result& r);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// SceneInfo of a scenario (footprint, laser height, link period) with the
/// robots' names and the world (may be null).
SceneInfo sceneInfo(const sim::Scenario& sc,
                    const std::vector<std::string>& names,
                    const world::OccupancyWorld* world);

/// The keys' line of the status text.
std::string keysHelp(bool replay);
/// The legend lines of the symbols (with the link colours if known).
std::vector<std::string> symbolsHelp(const SceneInfo& info, bool link_known);

}  // namespace formsim::viz
