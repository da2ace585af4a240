// formsim io: the run's plots (drawn by libs/figure on cairo) and the data
// they are drawn from.
#pragma once

#include <iosfwd>

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::io {

struct OutputParams;

/// The temporary directory (in the output directory) the plots are made in.
inline constexpr const char* kPlotsStagingDir = "plots.part";

/// [plots]: how the figures look.
struct PlotParams {
  /// screen: [output] plot_width_px x plot_height_px PNGs (PDF and SVG of
  /// the same proportions); paper: single-column figures, 3.5 in wide,
  /// 8 pt fonts at that size (PNG at 300 dpi).
  std::string preset = "screen";
  /// overview.png: run (the trajectories' bounding box plus a margin) or
  /// map (the whole map).
  std::string overview_extent = "run";
  double overview_margin_m = 1.0;
  /// formation.gif: draw the leader's laser scans.
  bool animation_scans = false;
  /// The plots' files: any of png, pdf, svg (each drawn by cairo).
  std::vector<std::string> formats{"png"};
  /// formation.gif's view: follow (a window around the robots, moving
  /// with them) or run (the run's whole box, as the overview).
  std::string animation_view = "follow";
  double animation_margin_m = 1.0;      ///< follow: around the robots
  double animation_window_min_m = 3.0;  ///< follow: smallest width, height
  void visit(params::Visitor& v);
};

/// The plots written in every format of [plots] formats: the base names,
/// without extension.
const std::vector<std::string>& plotBaseNames();

/// What is wrong with [plots] formats (empty: nothing): each of png, pdf,
/// svg at most once, at least one.
std::string plotFormatsProblem(const PlotParams& p);

/// Indices into (t, y) of the samples to draw so that a curve over
/// [t0, t1] drawn at `columns` pixel columns covers the same pixels as with
/// every sample: per column its smallest and largest sample (in time order,
/// each once), so no peak is lost, plus the first and last sample of all.
/// Samples outside [t0, t1] fall into the first or last column; NaN values
/// are never the smallest or largest. t must be non-decreasing.
std::vector<std::size_t> decimateMinMax(const std::vector<double>& t,
                                        const std::vector<double>& y, double t0,
                                        double t1, std::size_t columns);

/// A scalar time series kept as per-bucket first/min/max/last samples
/// (fixed buckets of `ticks` control ticks): bounded memory whatever the
/// run length. Every kept sample is a real one and every bucket's extremes
/// are kept, so decimateMinMax on it at a coarser resolution loses no peak;
/// a column's range can only take a bucket-wide neighbour's samples (a
/// peak is drawn at most one bucket away from its column).
class Envelope {
 public:
  explicit Envelope(std::size_t ticks_per_bucket = 1)
      : per_(ticks_per_bucket ? ticks_per_bucket : 1) {}
  void add(double t, double y);
  /// The kept samples, in time order (the open bucket included).
  std::vector<double> times() const;
  std::vector<double> values() const;

 private:
  void flush();
  static constexpr std::size_t kNone = ~std::size_t{0};
  /// A sample of the open bucket: its time, value and place in the bucket.
  struct Sample {
    double t = 0, y = 0;
    std::size_t at = kNone;
  };
  std::size_t per_;
  std::vector<double> t_, y_;  // the closed buckets' kept samples
  std::size_t open_ = 0;       // samples in the open bucket
  Sample first_, lo_, hi_, last_;
};

/// Decimated time series of every robot, kept for the plots and the 3-D
/// scene (at most about `max_points` samples per robot whatever the run
/// length), and with `envelopes` the min/max envelopes of the plotted
/// quantities (at most 4 x 2048 samples each).
class PlotRecorder final : public sim::Observer {
 public:
  /// Buckets of the envelopes over the run's duration.
  static constexpr std::size_t kEnvelopeBuckets = 2048;
  PlotRecorder(const sim::Scenario& sc, std::vector<std::string> robot_names,
               std::size_t max_points = 4000, bool envelopes = false,
               bool scans = false);
  void onTick(const sim::TickView& tick) override;

  struct Series {
    std::vector<double> t, x, y, theta, v, w;      // every robot
    std::vector<double> x_e, y_e, error, theta_e;  // followers only
    std::vector<double> slot_x, slot_y;  // followers: the slot's point in W
    long leader = -1;                    // followers: the robot it follows
    // Envelopes (with `envelopes`): measured v, w of every robot; for the
    // followers x_e, y_e, |e|, theta_e and the commanded v, w.
    Envelope ev, ew, ex_e, ey_e, eerror, etheta_e, ecmd_v, ecmd_w;
  };
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<Series>& series() const { return series_; }
  /// With `scans`: per sample of series()[0], the hit points (W) of the
  /// leader's latest laser scan by then (empty before its first).
  const std::vector<std::vector<Point2>>& scans() const { return scans_; }

 private:
  std::vector<std::string> names_;
  std::vector<Series> series_;
  std::vector<double> offset_m_;  // per robot: the slot's control point
  std::vector<std::vector<Point2>> scans_;
  std::vector<Point2> last_scan_;
  sensors::LaserParams laser_;
  std::size_t stride_ = 1, k_ = 0;
  bool envelopes_ = false, record_scans_ = false;
};

/// The figures' CPU time per figure (or group of frames), thread
/// CPU seconds in drawing order (formsim --profile).
using PlotCpu = std::vector<std::pair<std::string, double>>;

/// What the plots show of a run besides the recorder's series.
struct PlotContext {
  /// The run's figures (settle threshold and time per follower, from the
  /// same metrics as summary.json), or null.
  const sim::Result* result = nullptr;
  const sim::Scenario* scenario = nullptr;  ///< limits, footprint; or null
  bool quiet = false;  ///< no notes on stderr (warnings still)
  /// Where the warnings and notes go; null: std::cerr.
  std::ostream* log = nullptr;
  /// Filled with the figures' CPU time per figure, if set.
  PlotCpu* cpu = nullptr;
};

/// Makes ready, beside the simulation, what the figures' first
/// pages would load on the way (fontconfig, the font at the look's sizes).
void warmUpPlots(const OutputParams& out);

/// Makes the figures in out_dir/plots.part/ (drawn in process by cairo)
/// and moves each into out_dir once all are complete. Returns false, with
/// a warning on the log, if they cannot be drawn (the run's other outputs
/// stand). Throws OutputError if a file cannot be written.
/// Figures: trajectories, tracking_errors, linear_velocity and
/// angular_velocity in each of [plots] formats; overview.png (every
/// trajectory over the world map, start and end poses) and, if enabled,
/// formation.gif (the formation moving; formation.mp4 beside it when ffmpeg
/// is on PATH).
bool writePlots(const std::string& out_dir, const OutputParams& out,
                const PlotRecorder& rec, const world::OccupancyWorld* world,
                const PlotContext& ctx = {});

}  // namespace formsim::io
