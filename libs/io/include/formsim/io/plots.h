// formsim io: the run's plots (gnuplot) and the data they are drawn from.
#pragma once

#include <string>
#include <vector>

#include "formsim/sim/scenario.h"
#include "formsim/sim/simulation.h"

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::io {

struct OutputParams;

/// The temporary directory (in the output directory) the plots are made in.
inline constexpr const char* kPlotsStagingDir = "plots.part";

/// Decimated time series of every robot, kept for the plots and the 3-D
/// scene (at most about `max_points` samples per robot whatever the run
/// length).
class PlotRecorder final : public sim::Observer {
 public:
  PlotRecorder(const sim::Scenario& sc, std::vector<std::string> robot_names,
               std::size_t max_points = 4000);
  void onTick(const sim::TickView& tick) override;

  struct Series {
    std::vector<double> t, x, y, v, w;             // every robot
    std::vector<double> x_e, y_e, error, theta_e;  // followers only
  };
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<Series>& series() const { return series_; }

 private:
  std::vector<std::string> names_;
  std::vector<Series> series_;
  std::size_t stride_ = 1, k_ = 0;
};

/// Writes plots.gp (self-contained: the data is inlined) and runs gnuplot on
/// it to make the four PNGs, all in out_dir/plots.part/; each file is moved
/// into out_dir once complete. Returns false, with a message on stderr, if
/// gnuplot is missing or fails; the script stays in out_dir either way.
/// Throws OutputError if a file cannot be written (a gnuplot image cut
/// short on a full disk included).
/// Also writes overview.png (every trajectory over the world map, start and
/// end poses) and, if enabled, formation.gif (the formation moving); the
/// world map goes to world_map.png when there is a world.
bool writePlots(const std::string& out_dir, const OutputParams& out,
                const PlotRecorder& rec, const world::OccupancyWorld* world);

}  // namespace formsim::io
