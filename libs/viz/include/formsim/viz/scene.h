// formsim viz: the formation as an MRPT 3-D scene, shared by the live
// window (formsim --gui) and formsim-replay.
//
// Drawn: the world's occupied cells extruded as walls (one triangle mesh
// of the merged wall boxes, so a big map is one object), a 1 m floor grid,
// each Burger to scale (its footprint box, chassis_x_m behind the axle)
// with a heading arrow and its name, trails, each follower's slot (a cross
// in its colour) and error segment (control point to slot), the formation
// links (leader to follower; coloured by the link's state when known),
// each follower's estimate of its leader (an outline in the follower's
// colour), every carrier's newest scan (points), and text overlays
// (status line, legend).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "formsim/viz/frame.h"

namespace mrpt::opengl {
class COpenGLScene;
}

namespace formsim::viz {

/// RGB of robot i, 0-255: the plots' palette (black leader, tab10).
struct Rgb {
  unsigned char r = 0, g = 0, b = 0;
};
Rgb robotColour(std::size_t i);

class FormationScene {
 public:
  explicit FormationScene(SceneInfo info);
  ~FormationScene();
  FormationScene(const FormationScene&) = delete;
  FormationScene& operator=(const FormationScene&) = delete;

  /// Fills `scene` (cleared first) with the static world and the objects
  /// update() moves.
  void build(mrpt::opengl::COpenGLScene& scene);
  /// Moves everything to `f`; `trails` per robot (may be empty). The
  /// status lines go top left, the legend below them.
  void update(const Frame& f, const std::vector<std::vector<Point2>>& trails,
              const std::vector<std::string>& status);

  /// The robots' centroid in `f` (the camera's target).
  static Point2 centroid(const Frame& f);
  const SceneInfo& info() const { return info_; }

 private:
  struct Impl;
  SceneInfo info_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formsim::viz
