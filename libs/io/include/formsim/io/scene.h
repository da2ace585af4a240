// formsim io: the run as an MRPT 3-D scene (run.3Dscene) for SceneViewer3D:
// the world's walls as boxes, a floor grid, every robot's trajectory as a
// line strip in its plot colour and its final footprint as a box.
#pragma once

#include <string>

namespace formsim::world {
class OccupancyWorld;
}

namespace formsim::io {

class PlotRecorder;

/// Writes the scene (as path.part, renamed when complete); `world` may be
/// null. Throws OutputError if it cannot be written.
void write3DScene(const std::string& path, const PlotRecorder& rec,
                  const world::OccupancyWorld* world, double footprint_length_m,
                  double footprint_width_m, double height_m);

}  // namespace formsim::io
