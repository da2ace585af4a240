// formsim io: a whole run from a config: load, simulate, write outputs.
//
// Output directory contents:
//   metrics.csv       one row per follower per control tick (ground truth
//                     errors, command, the follower's leader estimate)
//   trajectories.csv  one row per robot per control tick (ground truth pose
//                     and twist), for plots and external tools
//   summary.json      per-follower settle time and errors, real-time factor
//   trajectories.png, tracking_errors.png, linear_velocity.png,
//   angular_velocity.png   the thesis's four plots (gnuplot)
//   overview.png, formation.gif   the run over the world map, and animated
//   run.3Dscene       MRPT 3-D scene: walls, trajectories (with plots on)
//   run.rawlog        MRPT rawlog: odometry, ground truth, laser scans
//   run.simplemap, map.png, map.gridmap.gz, map.bt   maps from the scans
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/io/maps.h"
#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::io {

struct OutputParams {
  bool metrics_csv = true;
  bool trajectories_csv = true;
  bool plots = true;
  bool rawlog = true;
  double rawlog_rate_hz = 10.0;
  MapOutputs maps;
  std::int64_t plot_width_px = 1000;
  std::int64_t plot_height_px = 750;
  bool scene3d = true;
  bool animation = true;
  std::int64_t animation_frames = 50;
  void visit(params::Visitor& v);
};

/// Everything a run needs, loaded and validated before anything is written.
struct RunConfig {
  sim::Scenario scenario;
  OutputParams output;
};

/// Loads `path`, applies `overrides` ("SECTION.KEY=VALUE") and, if given,
/// the seed; checks that no unknown section or key remains.
/// Throws InputError on any problem.
RunConfig loadRunConfig(const std::string& path,
                        const std::vector<std::string>& overrides,
                        const std::int64_t* seed_override);

/// Writes config/reference.ini: every section and key with unit, default and
/// doc. The result is itself a valid scenario.
void writeReferenceConfig(std::ostream& os);

struct RunOptions {
  std::string out_dir = "out";
  bool quiet = false;     ///< no progress line
  bool progress = false;  ///< progress line on stderr (when it is a TTY)
};

/// Runs the scenario and writes every enabled output into out_dir (created
/// if needed). summary.json is written last, atomically: its presence means
/// the run completed. Returns the result.
sim::Result runScenario(const RunConfig& cfg, const RunOptions& opt);

/// Writes summary.json for a finished run (atomic: temp file + rename).
void writeSummary(const std::string& path, const RunConfig& cfg,
                  const sim::Result& r);

/// Decimated time series of every robot, kept for the plots (at most about
/// `max_points` samples per robot whatever the run length).
class PlotRecorder final : public sim::Observer {
 public:
  PlotRecorder(const sim::Scenario& sc, std::vector<std::string> robot_names,
               std::size_t max_points = 4000);
  void onTick(const sim::TickView& tick) override;

  struct Series {
    std::vector<double> t, x, y, v, w;    // every robot
    std::vector<double> x_e, y_e, error;  // followers only
  };
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<Series>& series() const { return series_; }

 private:
  std::vector<std::string> names_;
  std::vector<Series> series_;
  std::size_t stride_ = 1, k_ = 0;
};

/// Writes plots.gp (self-contained: the data is inlined) and runs gnuplot on
/// it to make the four PNGs. Returns false, with a message on stderr, if
/// gnuplot is missing or fails; the script stays in out_dir either way.
/// Also writes overview.png (every trajectory over the world map, start and
/// end poses) and, if enabled, formation.gif (the formation moving); the
/// world map goes to world_map.png when there is a world.
bool writePlots(const std::string& out_dir, const OutputParams& out,
                const PlotRecorder& rec, const world::OccupancyWorld* world);

}  // namespace formsim::io
