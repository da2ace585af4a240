// formsim viz: formsim-replay, the live view over a finished run's files.
//
// A run's output directory holds what is needed: trajectories.csv (every
// robot's ground-truth pose per control tick), metrics.csv (each
// follower's tracking error in its own frame, from which its slot point is
// rebuilt with its control-point offset, and its estimate of its leader)
// and run.rawlog (every carrier's scans, placed in W at the carrier's
// ground-truth pose of that tick). The world, the footprint and the
// offsets come from the run's config. The link's message state is not in
// the files: the replay draws every link grey.
#pragma once

#include <string>
#include <vector>

#include "formsim/sim/scenario.h"
#include "formsim/viz/frame.h"
#include "formsim/viz/viewer.h"

namespace formsim::viz {

struct Recording {
  std::vector<std::string> names;  ///< per robot, as in the simulation
  std::vector<Frame> frames;       ///< per recorded tick, time order
  std::vector<ScanView> scans;     ///< every scan, time order
};

/// Reads `dir`'s trajectories.csv, metrics.csv and (if present) run.rawlog
/// for the robots `names` of scenario `sc`. Throws InputError naming the
/// file, line and what was expected on a missing or malformed file.
Recording loadRecording(const std::string& dir, const sim::Scenario& sc,
                        const std::vector<std::string>& names);

/// Index of the last frame at or before t_s (0 if t_s is before the first).
std::size_t frameAt(const Recording& rec, double t_s);
/// Frame k with its newest scans (at most 1 s old) filled in.
Frame frameWithScans(const Recording& rec, std::size_t k);
/// The trails up to frame k: the last kept_s seconds.
std::vector<std::vector<Point2>> trailsUpTo(const Recording& rec, std::size_t k,
                                            double kept_s = 60.0);

struct ReplayOptions {
  double speed = 1.0;  ///< sim s per wall s; 0: every frame, at once
  double start_s = 0.0;
  /// If any: write them (first frame at or after each time) and return.
  std::vector<SnapshotRequest> snapshots;
  unsigned width_px = 1024, height_px = 768;
  std::string title;
};

/// Opens the window over `rec` and plays it until the user quits (or the
/// snapshots are written). `info` as sceneInfo() gives it.
void replay(const Recording& rec, const SceneInfo& info,
            const ReplayOptions& opt);

}  // namespace formsim::viz
