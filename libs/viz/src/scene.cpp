#include "formsim/viz/scene.h"

#include <mrpt/opengl/CBox.h>
#include <mrpt/opengl/CGridPlaneXY.h>
#include <mrpt/opengl/COpenGLScene.h>
#include <mrpt/opengl/CPointCloud.h>
#include <mrpt/opengl/CSetOfLines.h>
#include <mrpt/opengl/CSetOfObjects.h>
#include <mrpt/opengl/CSetOfTriangles.h>
#include <mrpt/opengl/CText.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "formsim/world/world.h"
#include "palette.h"  // formsim io's private palette: the plots' colours

namespace formsim::viz {

namespace gl = mrpt::opengl;
using mrpt::img::TColor;
using mrpt::img::TColorf;

Rgb robotColour(std::size_t i) {
  const unsigned long v =
      std::strtoul(io::detail::robotColourHex(i) + 1, nullptr, 16);
  return {static_cast<unsigned char>(v >> 16),
          static_cast<unsigned char>(v >> 8), static_cast<unsigned char>(v)};
}

namespace {
TColor tc(const Rgb& c) { return TColor(c.r, c.g, c.b); }
TColorf tcf(const Rgb& c) {
  return TColorf(c.r / 255.f, c.g / 255.f, c.b / 255.f);
}
/// c mixed with white: s = 0 is c, 1 is white.
Rgb lighter(const Rgb& c, double s) {
  const auto mix = [s](unsigned char u) {
    return static_cast<unsigned char>(std::lround(u + s * (255.0 - u)));
  };
  return {mix(c.r), mix(c.g), mix(c.b)};
}

const TColor kWall(72, 80, 96);
const TColor kLinkOk(110, 110, 110), kLinkLate(255, 140, 0),
    kLinkLost(200, 0, 200);
constexpr float kLineZ = 0.02f;  ///< lines just above the floor [m]

/// The merged wall boxes as one mesh (top and sides; the floor hides the
/// bottoms).
gl::CSetOfTriangles::Ptr wallMesh(const world::OccupancyWorld& w) {
  auto mesh = gl::CSetOfTriangles::Create();
  const auto& boxes = w.wallBoxes();
  mesh->reserve(10 * boxes.size());
  const float h = static_cast<float>(w.wallHeight());
  const auto quad =
      [&mesh](const mrpt::math::TPoint3Df& a, const mrpt::math::TPoint3Df& b,
              const mrpt::math::TPoint3Df& c, const mrpt::math::TPoint3Df& d) {
        gl::TTriangle t1(a, b, c), t2(a, c, d);
        t1.setColor(kWall);
        t2.setColor(kWall);
        mesh->insertTriangle(t1);
        mesh->insertTriangle(t2);
      };
  for (const world::Box& b : boxes) {
    const float x0 = static_cast<float>(b.x_min),
                x1 = static_cast<float>(b.x_max);
    const float y0 = static_cast<float>(b.y_min),
                y1 = static_cast<float>(b.y_max);
    using P = mrpt::math::TPoint3Df;
    quad(P(x0, y0, h), P(x1, y0, h), P(x1, y1, h), P(x0, y1, h));  // top
    quad(P(x0, y0, 0), P(x1, y0, 0), P(x1, y0, h), P(x0, y0, h));  // -y
    quad(P(x1, y0, 0), P(x1, y1, 0), P(x1, y1, h), P(x1, y0, h));  // +x
    quad(P(x1, y1, 0), P(x0, y1, 0), P(x0, y1, h), P(x1, y1, h));  // +y
    quad(P(x0, y1, 0), P(x0, y0, 0), P(x0, y0, h), P(x0, y1, h));  // -x
  }
  return mesh;
}

/// The footprint outline (rectangle plus a nose line to the front) of a
/// robot at `X` into `lines`.
void outline(gl::CSetOfLines& lines, const Pose2& X, const SceneInfo& in) {
  const double c = std::cos(X.theta), s = std::sin(X.theta);
  const double hl = 0.5 * in.length_m, hw = 0.5 * in.width_m;
  const double xs[] = {-hl, hl, hl, -hl}, ys[] = {-hw, -hw, hw, hw};
  double px[4], py[4];
  for (int k = 0; k < 4; ++k) {
    const double bx = in.chassis_x_m + xs[k];
    px[k] = X.x + c * bx - s * ys[k];
    py[k] = X.y + s * bx + c * ys[k];
  }
  for (int k = 0; k < 4; ++k)
    lines.appendLine(px[k], py[k], kLineZ, px[(k + 1) % 4], py[(k + 1) % 4],
                     kLineZ);
  lines.appendLine(X.x, X.y, kLineZ, X.x + c * (in.chassis_x_m + hl + 0.04),
                   X.y + s * (in.chassis_x_m + hl + 0.04), kLineZ);
}
}  // namespace

struct FormationScene::Impl {
  struct Robot {
    gl::CSetOfObjects::Ptr body;
    gl::CText::Ptr label;
    gl::CSetOfLines::Ptr trail;
  };
  std::vector<Robot> robots;
  /// Per follower: slot cross, error segment, estimate outline.
  std::vector<gl::CSetOfLines::Ptr> marks;
  /// Every robot's estimate of its own pose: outline and error segment.
  gl::CSetOfLines::Ptr beliefs;
  gl::CSetOfLines::Ptr links_ok, links_late, links_lost;
  std::vector<gl::CPointCloud::Ptr> scans;  ///< per robot (carriers only)
  gl::COpenGLScene* scene = nullptr;
  std::size_t text_lines = 0;  ///< text messages set by the last update
};

FormationScene::FormationScene(SceneInfo info)
    : info_(std::move(info)), impl_(std::make_unique<Impl>()) {}
FormationScene::~FormationScene() = default;

Point2 FormationScene::centroid(const Frame& f) {
  Point2 c{0.0, 0.0};
  if (f.poses.empty()) return c;
  for (const Pose2& p : f.poses) {
    c.x += p.x;
    c.y += p.y;
  }
  c.x /= static_cast<double>(f.poses.size());
  c.y /= static_cast<double>(f.poses.size());
  return c;
}

void FormationScene::build(gl::COpenGLScene& scene) {
  Impl& m = *impl_;
  scene.clear();
  m.scene = &scene;
  auto view = scene.getViewport();
  view->setCustomBackgroundColor(TColorf(0.97f, 0.97f, 0.96f));
  // Depth resolution at the snapshots' ~40 m: ~1 mm with a 0.1 m near plane.
  view->setViewportClipDistances(0.1f, 5000.0f);
  // The floor grid: over the map, or 40 m around the origin.
  double x0 = -20, x1 = 20, y0 = -20, y1 = 20;
  if (info_.world) {
    const world::Box b = info_.world->bounds();
    x0 = b.x_min;
    x1 = b.x_max;
    y0 = b.y_min;
    y1 = b.y_max;
  }
  auto grid = gl::CGridPlaneXY::Create(
      static_cast<float>(std::floor(x0)), static_cast<float>(std::ceil(x1)),
      static_cast<float>(std::floor(y0)), static_cast<float>(std::ceil(y1)),
      0.0f, 1.0f, 1.0f);
  grid->setColor_u8(TColor(205, 205, 205));
  scene.insert(grid);
  if (info_.world && !info_.world->wallBoxes().empty())
    scene.insert(wallMesh(*info_.world));

  m.links_ok = gl::CSetOfLines::Create();
  m.links_ok->setColor_u8(kLinkOk);
  m.links_ok->setLineWidth(1.5f);
  m.links_late = gl::CSetOfLines::Create();
  m.links_late->setColor_u8(kLinkLate);
  m.links_late->setLineWidth(3.0f);
  m.links_lost = gl::CSetOfLines::Create();
  m.links_lost->setColor_u8(kLinkLost);
  m.links_lost->setLineWidth(3.0f);
  scene.insert(m.links_ok);
  scene.insert(m.links_late);
  scene.insert(m.links_lost);

  const std::size_t n = info_.names.size();
  m.robots.assign(n, {});
  m.scans.assign(n, nullptr);
  for (std::size_t i = 0; i < n; ++i) {
    const Rgb c = robotColour(i);
    Impl::Robot& r = m.robots[i];
    r.trail = gl::CSetOfLines::Create();
    r.trail->setColor_u8(tc(lighter(c, 0.35)));
    r.trail->setLineWidth(2.0f);
    scene.insert(r.trail);
    r.body = gl::CSetOfObjects::Create();
    const double hl = 0.5 * info_.length_m, hw = 0.5 * info_.width_m;
    auto box = gl::CBox::Create(
        mrpt::math::TPoint3D(info_.chassis_x_m - hl, -hw, 0.0),
        mrpt::math::TPoint3D(info_.chassis_x_m + hl, hw, info_.height_m));
    box->setColor_u8(tc(c));
    r.body->insert(box);
    // The heading: a white arrow on the top face, from behind the axle to
    // the front edge.
    auto arrow = gl::CSetOfLines::Create();
    const double z = info_.height_m + 0.01;
    const double tip = info_.chassis_x_m + hl - 0.012;
    const double back = info_.chassis_x_m - hl + 0.02;
    const double head = 0.045, half = 0.5 * hw;
    arrow->appendLine(back, 0, z, tip, 0, z);
    arrow->appendLine(tip, 0, z, tip - head, half, z);
    arrow->appendLine(tip, 0, z, tip - head, -half, z);
    arrow->setColor_u8(TColor(255, 255, 255));
    arrow->setLineWidth(2.5f);
    r.body->insert(arrow);
    scene.insert(r.body);
    r.label = gl::CText::Create(info_.names[i]);
    r.label->setColor_u8(tc(c));
    scene.insert(r.label);
  }
  m.marks.clear();
  // The text panel (update() sizes it): opaque, over the bottom rows.
  auto hud = scene.createViewport("hud");
  hud->setCustomBackgroundColor(TColorf(1.0f, 1.0f, 1.0f));
  hud->setTransparent(false);
  hud->setViewportPosition(0.0, 0.0, 1.0, 10.0);
  m.text_lines = 0;
}

void FormationScene::update(const Frame& f,
                            const std::vector<std::vector<Point2>>& trails,
                            const std::vector<std::string>& status) {
  Impl& m = *impl_;
  if (!m.scene) return;
  const std::size_t n = std::min(m.robots.size(), f.poses.size());
  for (std::size_t i = 0; i < n; ++i) {
    const Pose2& p = f.poses[i];
    Impl::Robot& r = m.robots[i];
    r.body->setPose(mrpt::poses::CPose3D(p.x, p.y, 0.0, p.theta, 0.0, 0.0));
    r.label->setLocation(p.x + 0.12, p.y + 0.12, info_.height_m + 0.05);
    r.trail->clear();
    if (i < trails.size())
      for (std::size_t k = 1; k < trails[i].size(); ++k)
        r.trail->appendLine(trails[i][k - 1].x, trails[i][k - 1].y, kLineZ,
                            trails[i][k].x, trails[i][k].y, kLineZ);
  }
  // Follower marks: slot cross, error segment, the estimate of its leader.
  while (m.marks.size() < f.followers.size()) {
    auto l = gl::CSetOfLines::Create();
    l->setLineWidth(2.0f);
    m.scene->insert(l);
    m.marks.push_back(l);
  }
  m.links_ok->clear();
  m.links_late->clear();
  m.links_lost->clear();
  for (std::size_t k = 0; k < f.followers.size(); ++k) {
    const FollowerView& fv = f.followers[k];
    gl::CSetOfLines& l = *m.marks[k];
    l.clear();
    l.setColor_u8(tc(robotColour(fv.robot)));
    const double a = 0.07;
    const Point2& s = fv.slot_W;
    l.appendLine(s.x - a, s.y - a, kLineZ, s.x + a, s.y + a, kLineZ);
    l.appendLine(s.x - a, s.y + a, kLineZ, s.x + a, s.y - a, kLineZ);
    l.appendLine(fv.control_W.x, fv.control_W.y, kLineZ, s.x, s.y, kLineZ);
    if (fv.estimate_valid) outline(l, fv.estimate_W, info_);
    if (fv.robot >= f.poses.size() || fv.leader >= f.poses.size()) continue;
    gl::CSetOfLines* link = m.links_ok.get();
    if (fv.link_known) {
      if (fv.link_lost_now)
        link = m.links_lost.get();
      else if (fv.link_age_s > info_.link_late_s)
        link = m.links_late.get();
    }
    const Pose2 &L = f.poses[fv.leader], &F = f.poses[fv.robot];
    link->appendLine(L.x, L.y, 2 * kLineZ, F.x, F.y, 2 * kLineZ);
  }
  // Each robot's estimate of its own pose beside the truth.
  if (!m.beliefs) {
    m.beliefs = gl::CSetOfLines::Create();
    m.beliefs->setColor_u8(40, 40, 40);
    m.beliefs->setLineWidth(1.5f);
    m.scene->insert(m.beliefs);
  }
  m.beliefs->clear();
  for (std::size_t i = 0; i < f.estimates.size() && i < f.poses.size(); ++i) {
    const Pose2 &E = f.estimates[i], &X = f.poses[i];
    outline(*m.beliefs, E, info_);
    m.beliefs->appendLine(X.x, X.y, kLineZ, E.x, E.y, kLineZ);
  }
  // Scans: the newest of each carrier.
  for (auto& pc : m.scans)
    if (pc) pc->clear();
  for (const ScanView& sv : f.scans) {
    if (sv.robot >= m.scans.size()) continue;
    auto& pc = m.scans[sv.robot];
    if (!pc) {
      pc = gl::CPointCloud::Create();
      pc->setPointSize(3.0f);
      const Rgb c = robotColour(sv.robot);
      pc->setColor_u8(tc(sv.robot == 0 ? Rgb{40, 90, 220} : lighter(c, 0.2)));
      m.scene->insert(pc);
    }
    const float z = static_cast<float>(info_.scan_height_m);
    for (const Point2& q : sv.hits_W)
      pc->insertPoint(static_cast<float>(q.x), static_cast<float>(q.y), z);
  }
  // Text, in a panel along the bottom: the status lines, then a legend
  // line per robot in its colour.
  std::vector<std::pair<std::string, TColorf>> lines;
  for (const std::string& s : status)
    lines.emplace_back(s, TColorf(0.05f, 0.05f, 0.05f));
  for (std::size_t i = 0; i < info_.names.size(); ++i) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%-8s", info_.names[i].c_str());
    std::string line = buf;
    for (const FollowerView& fv : f.followers) {
      if (fv.robot != i) continue;
      std::snprintf(buf, sizeof buf, "  |e| %6.3f m", fv.error_m);
      line += buf;
      if (!fv.link_known) continue;
      if (std::isinf(fv.link_age_s))
        std::snprintf(buf, sizeof buf, "   link: nothing received yet");
      else
        std::snprintf(buf, sizeof buf,
                      "   link: newest %.2f s old, %zu of %zu lost",
                      fv.link_age_s, fv.link_lost, fv.link_sent);
      line += buf;
    }
    lines.emplace_back(line, tcf(robotColour(i)));
  }
  constexpr double kLine_px = 16.0;
  const double hud_px = 8.0 + kLine_px * static_cast<double>(lines.size());
  auto hud = m.scene->getViewport("hud");
  hud->setViewportPosition(0.0, 0.0, 1.0, hud_px);
  gl::TFontParams fp;
  fp.vfont_name = "mono";
  fp.vfont_scale = 12;
  fp.draw_shadow = false;
  std::size_t id = 0;
  for (const auto& [text, colour] : lines) {
    fp.color = colour;
    hud->addTextMessage(8.0, hud_px - kLine_px * static_cast<double>(id + 1),
                        text, id, fp);
    ++id;
  }
  for (std::size_t k = id; k < m.text_lines; ++k) hud->updateTextMessage(k, "");
  m.text_lines = std::max(m.text_lines, id);
}

void Trails::add(double t_s, const std::vector<Pose2>& poses) {
  if (paths_.size() < poses.size()) {
    paths_.resize(poses.size());
    times_.resize(poses.size());
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    auto& p = paths_[i];
    auto& t = times_[i];
    const Point2 q{poses[i].x, poses[i].y};
    if (!p.empty() &&
        std::hypot(q.x - p.back().x, q.y - p.back().y) < min_step_m_)
      continue;
    p.push_back(q);
    t.push_back(t_s);
    // Drop the oldest in one go once a quarter of the points are stale.
    std::size_t stale = 0;
    while (stale < t.size() && t[stale] < t_s - kept_s_) ++stale;
    if (stale > 0 && stale * 4 >= t.size()) {
      p.erase(p.begin(), p.begin() + static_cast<long>(stale));
      t.erase(t.begin(), t.begin() + static_cast<long>(stale));
    }
  }
}

}  // namespace formsim::viz
