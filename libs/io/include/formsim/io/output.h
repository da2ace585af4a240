// formsim io: what a run writes into its output directory.
//
// Every output is a writer in one table (outputWriters()), keyed by the
// [output] flag that turns it on: it observes the run tick by tick and
// writes its files when the run ends. summary.json is written after all of
// them (writeSummary, summary.h): its presence means they are complete, for
// the sim time it gives (a run stopped early says so: "interrupted",
// "stopped").
//
// Output directory contents:
//   metrics.csv       one row per follower per control tick (ground truth
//                     errors, command, the follower's leader estimate)
//   trajectories.csv  one row per robot per control tick (ground truth pose
//                     and twist), for plots and external tools
//   trajectories.png, tracking_errors.png, linear_velocity.png,
//   angular_velocity.png   the thesis's four plots (and .pdf, .svg)
//   overview.png, formation.gif   the run over the world map, and animated
//   run.3Dscene       MRPT 3-D scene: walls, trajectories
//   run.rawlog        MRPT rawlog: odometry, ground truth, laser scans
//   run.simplemap, map.png, map.gridmap.gz, map.bt   maps from the scans
//   nav_events.csv    the leader navigator's events (driver = reactive_nav)
//   collisions.csv    every collision: onset, robot, what it hit (a wall or
//                     a robot), contact duration (backend = ode)
//   summary.json      per-follower settle time and errors, real-time factor
//
// Each file is written under a temporary name (<name>.part; the plots in a
// plots.part/ directory) and renamed only once complete and on disk
// (formsim/core/files.h). Before a run, prepareOutputDir removes the files
// an earlier run recorded as its own (dir/.formsim.files), so none stays
// beside the new ones; a user's file or directory with an output's name is
// an error, and nothing else in the directory is touched.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/io/maps.h"
#include "formsim/io/plots.h"
#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::io {

struct OutputParams {
  bool metrics_csv = true;
  bool trajectories_csv = true;
  bool collisions_csv = true;
  bool localization_csv = true;
  bool plots = true;
  bool rawlog = true;
  double rawlog_rate_hz = 10.0;
  MapOutputs maps;
  std::int64_t plot_width_px = 1000;
  std::int64_t plot_height_px = 750;
  bool scene3d = true;
  bool animation = true;
  std::int64_t animation_frames = 50;
  PlotParams plot;  ///< [plots], a section of its own
  void visit(params::Visitor& v);
};

/// What a writer knows about the run it writes.
struct OutputContext {
  std::string out_dir;
  const sim::Scenario* scenario = nullptr;
  const OutputParams* output = nullptr;
  std::vector<std::string> robot_names;          ///< indexed by sim::RobotId
  const world::OccupancyWorld* world = nullptr;  ///< or null
  bool quiet = false;  ///< nothing on stderr but warnings
  /// Filled with the native plots' CPU time per figure, if set (--profile).
  PlotCpu* plot_cpu = nullptr;
};

/// One output of a run.
class OutputWriter {
 public:
  virtual ~OutputWriter() = default;
  /// What observes the ticks (null: it needs only the result).
  virtual sim::Observer* observer() { return nullptr; }
  /// True if that observer is cheap (it keeps a few samples of each tick)
  /// and observes the simulation thread itself rather than the outputs'
  /// thread, whose work is the loop's critical path; start() is then called
  /// as soon as the loop ends, while the outputs' thread catches up.
  virtual bool observesSimulationThread() const { return false; }
  /// Once the run has ended, before any finish(): starts what can run in
  /// the background while the other outputs finish (the plots' gnuplot).
  virtual void start(const sim::Result&) {}
  /// Writes its files once the run has ended.
  virtual void finish(const sim::Result& r) = 0;
};

/// One row of the table: the writer, the [output] flag that turns it on.
struct OutputSpec {
  const char* name;  ///< [output] flag, or what switches it on
  bool (*enabled)(const OutputParams&, const sim::Scenario&);
  std::unique_ptr<OutputWriter> (*make)(const OutputContext&);
};

/// Every output formsim writes, in the order they finish.
const std::vector<OutputSpec>& outputWriters();

/// Every name formsim writes in an output directory (files, and the plots'
/// temporary directory plots.part), without the ".part" temporaries.
const std::vector<std::string>& outputFileNames();

/// formsim's record of what it writes in an output directory: one file
/// name a line.
inline constexpr const char* kOutputRecord = ".formsim.files";

/// Readies `dir` for a run of `robots` (their names give the per-robot
/// files): refuses (InputError, nothing touched) an input of `inputs`
/// inside dir under an output's name, and any path there with a name this
/// run writes that is not in dir's record (a user's file, or any
/// directory but plots.part); then removes the files the record names
/// (an earlier run's) and writes the record of this run's names. Nothing
/// else in the directory is touched. Throws OutputError if a file cannot
/// be removed or the record written.
void prepareOutputDir(const std::string& dir,
                      const std::vector<std::string>& robots,
                      const std::vector<std::string>& inputs);

}  // namespace formsim::io
