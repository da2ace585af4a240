#include "formsim/io/scene.h"

#include <mrpt/opengl/CBox.h>
#include <mrpt/opengl/CGridPlaneXY.h>
#include <mrpt/opengl/COpenGLScene.h>
#include <mrpt/opengl/CSetOfLines.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "formsim/io/plots.h"
#include "formsim/world/world.h"
#include "gz_file.h"
#include "palette.h"

namespace formsim::io {

namespace {
mrpt::img::TColor colourOf(std::size_t i) {
  // The plots' colour, "#rrggbb".
  const unsigned long v =
      std::strtoul(detail::robotColourHex(i) + 1, nullptr, 16);
  return {static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 8),
          static_cast<std::uint8_t>(v)};
}
}  // namespace

void write3DScene(const std::string& path, const PlotRecorder& rec,
                  const world::OccupancyWorld* world, double length_m,
                  double width_m, double height_m) {
  mrpt::opengl::COpenGLScene scene;
  double x0 = -5, x1 = 5, y0 = -5, y1 = 5;
  const auto& series = rec.series();
  for (const auto& s : series)
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      x0 = std::min(x0, s.x[k] - 1.0);
      x1 = std::max(x1, s.x[k] + 1.0);
      y0 = std::min(y0, s.y[k] - 1.0);
      y1 = std::max(y1, s.y[k] + 1.0);
    }
  if (world) {
    for (const world::Box& b : world->wallBoxes()) {
      // Border boxes of a big arena would hide the view: draw only the
      // walls near the run.
      if (b.x_max < x0 - 5 || b.x_min > x1 + 5 || b.y_max < y0 - 5 ||
          b.y_min > y1 + 5)
        continue;
      auto box = std::make_shared<mrpt::opengl::CBox>(
          mrpt::math::TPoint3D(b.x_min, b.y_min, 0.0),
          mrpt::math::TPoint3D(b.x_max, b.y_max, world->wallHeight()));
      box->setColor_u8(mrpt::img::TColor(120, 120, 130));
      scene.insert(box);
    }
  }
  scene.insert(std::make_shared<mrpt::opengl::CGridPlaneXY>(
      static_cast<float>(std::floor(x0)), static_cast<float>(std::ceil(x1)),
      static_cast<float>(std::floor(y0)), static_cast<float>(std::ceil(y1)),
      0.0f, 1.0f));
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& s = series[i];
    if (s.x.size() < 2) continue;
    auto lines = std::make_shared<mrpt::opengl::CSetOfLines>();
    lines->setName(rec.names()[i]);
    for (std::size_t k = 0; k + 1 < s.x.size(); ++k)
      lines->appendLine(s.x[k], s.y[k], 0.01, s.x[k + 1], s.y[k + 1], 0.01);
    lines->setColor_u8(colourOf(i));
    lines->setLineWidth(2.0f);
    scene.insert(lines);
    // The final footprint, oriented along the last motion.
    const std::size_t n = s.x.size();
    const double th =
        std::atan2(s.y[n - 1] - s.y[n - 2], s.x[n - 1] - s.x[n - 2]);
    auto robot = std::make_shared<mrpt::opengl::CBox>(
        mrpt::math::TPoint3D(-0.5 * length_m, -0.5 * width_m, 0.0),
        mrpt::math::TPoint3D(0.5 * length_m, 0.5 * width_m, height_m));
    robot->setPose(
        mrpt::poses::CPose3D(s.x[n - 1], s.y[n - 1], 0.0, th, 0.0, 0.0));
    robot->setColor_u8(colourOf(i));
    robot->setName(rec.names()[i] + "_final");
    scene.insert(robot);
  }
  // As COpenGLScene::saveToFile writes it (gzip), through formsim's checked
  // writer.
  detail::GzFile f(path);
  auto arch = mrpt::serialization::archiveFrom(f);
  arch << scene;
  f.commit();
}

}  // namespace formsim::io
