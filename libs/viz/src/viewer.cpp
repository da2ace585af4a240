#include "formsim/viz/viewer.h"

#include <mrpt/gui/CDisplayWindow3D.h>
#include <mrpt/gui/keycodes.h>
#include <mrpt/img/CImage.h>
#include <mrpt/opengl/CFBORender.h>
#include <mrpt/opengl/COpenGLScene.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "formsim/core/error.h"

namespace formsim::viz {

namespace {
double wallNow() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

Action actionOfKey(int k) {
  switch (k) {
    case 'q':
    case 'Q':
    case mrpt::gui::MRPTK_ESCAPE:
      return Action::quit;
    case ' ':
      return Action::pause;
    case 's':
    case 'S':
    case '.':
    case mrpt::gui::MRPTK_RIGHT:
      return Action::step;
    case ',':
    case mrpt::gui::MRPTK_LEFT:
      return Action::step_back;
    case '+':
    case '=':
    case mrpt::gui::MRPTK_NUMPAD_ADD:
      return Action::faster;
    case '-':
    case '_':
    case mrpt::gui::MRPTK_NUMPAD_SUBTRACT:
      return Action::slower;
    case mrpt::gui::MRPTK_PAGEDOWN:
    case mrpt::gui::MRPTK_UP:
      return Action::jump_forward;
    case mrpt::gui::MRPTK_PAGEUP:
    case mrpt::gui::MRPTK_DOWN:
      return Action::jump_back;
    case mrpt::gui::MRPTK_HOME:
      return Action::to_start;
    case mrpt::gui::MRPTK_END:
      return Action::to_end;
    case 'c':
    case 'C':
      return Action::follow;
    case 't':
    case 'T':
      return Action::top_view;
    default:
      return Action::none;
  }
}

void Playback::setPaused(bool p) {
  paused_ = p;
  anchored_ = false;
}
void Playback::faster() {
  speed_ = speed_ <= 0.0 ? 0.0 : std::min(speed_ * 2.0, 1024.0);
  anchored_ = false;
}
void Playback::slower() {
  speed_ = speed_ <= 0.0 ? 64.0 : std::max(speed_ / 2.0, 1.0 / 64.0);
  anchored_ = false;
}

void Playback::waitUntil(double t_s) {
  const double now = wallNow();
  // Real-time factor over windows of about a second.
  if (rtf_wall_ == 0.0) {
    rtf_wall_ = now;
    rtf_sim_ = t_s;
  } else if (now - rtf_wall_ >= 1.0) {
    rtf_ = (t_s - rtf_sim_) / (now - rtf_wall_);
    rtf_wall_ = now;
    rtf_sim_ = t_s;
  }
  if (paused_ || speed_ <= 0.0) return;
  if (!anchored_) {
    anchored_ = true;
    t0_sim_ = t_s;
    t0_wall_ = now;
    return;
  }
  const double due = t0_wall_ + (t_s - t0_sim_) / speed_;
  if (due > now)
    std::this_thread::sleep_for(std::chrono::duration<double>(due - now));
  else if (now - due > 0.5)
    anchored_ = false;  // fell behind (slow machine): do not race to catch up
}

struct Viewer::Impl {
  Options opt;
  FormationScene scene;
  mrpt::gui::CDisplayWindow3D::Ptr win;
  bool follow = true, top = false;
  bool was_open = false;  ///< the window has been seen open
  explicit Impl(SceneInfo info, Options o)
      : opt(std::move(o)), scene(std::move(info)) {}
};

Viewer::Viewer(SceneInfo info, Options opt)
    : impl_(std::make_unique<Impl>(std::move(info), std::move(opt))) {
  Impl& m = *impl_;
  m.win = mrpt::gui::CDisplayWindow3D::Create(m.opt.title, m.opt.width_px,
                                              m.opt.height_px);
  m.scene.build(*m.win->get3DSceneAndLock());
  m.win->unlockAccess3DScene();
  // The window is created by MRPT's GUI thread: wait for it (up to 10 s),
  // else "not open" would read as "closed by the user".
  for (int i = 0; i < 1000 && !m.win->isOpen(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  m.win->wait_for_GL_context(10.0);
  m.was_open = m.win->isOpen();
  m.win->setCameraElevationDeg(55.0f);
  m.win->setCameraAzimuthDeg(-90.0f);
  m.win->setCameraZoom(9.0f);
}

Viewer::~Viewer() = default;

bool Viewer::isOpen() const { return impl_->win->isOpen(); }

void Viewer::show(const Frame& f,
                  const std::vector<std::vector<Point2>>& trails,
                  const std::vector<std::string>& status) {
  Impl& m = *impl_;
  {
    mrpt::opengl::COpenGLScene::Ptr scene;
    mrpt::gui::CDisplayWindow3DLocker lock(*m.win, scene);
    m.scene.update(f, trails, status);
  }
  if (m.follow) {
    const Point2 c = FormationScene::centroid(f);
    m.win->setCameraPointingToPoint(static_cast<float>(c.x),
                                    static_cast<float>(c.y), 0.0f);
  }
  m.win->repaint();
}

std::vector<Action> Viewer::poll() {
  std::vector<Action> out;
  Impl& m = *impl_;
  if (!m.win->isOpen()) {
    if (m.was_open) out.push_back(Action::quit);  // closed by the user
    return out;
  }
  m.was_open = true;
  while (m.win->keyHit()) {
    const Action a = actionOfKey(m.win->getPushedKey());
    if (a != Action::none) out.push_back(a);
  }
  return out;
}

void Viewer::apply(Action a) {
  Impl& m = *impl_;
  if (a == Action::follow) m.follow = !m.follow;
  if (a == Action::top_view) {
    m.top = !m.top;
    m.win->setCameraElevationDeg(m.top ? 90.0f : 55.0f);
    m.win->setCameraAzimuthDeg(-90.0f);
  }
}

void Viewer::snapshot(const std::string& path, const Frame& f,
                      const std::vector<std::vector<Point2>>& trails,
                      const std::vector<std::string>& status) {
  Impl& m = *impl_;
  const unsigned W = m.opt.width_px, H = m.opt.height_px;
  // A scene of its own (same drawing code, same frame): GPU buffers belong
  // to one GL context, the window's is another thread's.
  FormationScene shot(m.scene.info());
  mrpt::opengl::COpenGLScene scene;
  shot.build(scene);
  shot.update(f, trails, status);
  const Point2 c = FormationScene::centroid(f);
  double x0 = c.x, x1 = c.x, y0 = c.y, y1 = c.y;
  for (const Pose2& p : f.poses) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  const double margin = 1.5;
  const double half_x = std::max(c.x - x0, x1 - c.x) + margin;
  const double half_y = std::max(c.y - y0, y1 - c.y) + margin;
  const double scale =
      std::clamp(std::min(0.5 * W / half_x, 0.5 * H / half_y), 20.0, 400.0);
  // Straight down with a narrow perspective (MRPT 2.5's orthographic
  // camera loses the depth test off-screen: boxes then hide what lies on
  // them). The ground (z = 0) is seen at `scale`: its visible height is
  // 2 D tan(fov / 2) at distance D; a robot's top face (0.19 m up, D ~ 40 m)
  // is 0.5 % larger.
  constexpr float kFov_deg = 10.0f;
  const double D =
      H / (2.0 * scale * std::tan(0.5 * kFov_deg * 3.14159265358979 / 180.0));
  mrpt::opengl::CCamera cam;
  cam.setProjectiveModel(true);
  cam.setProjectiveFOVdeg(kFov_deg);
  cam.setElevationDegrees(90.0f);
  cam.setAzimuthDegrees(-90.0f);
  cam.setPointingAt(static_cast<float>(c.x), static_cast<float>(c.y), 0.0f);
  cam.setZoomDistance(static_cast<float>(D));
  mrpt::opengl::CFBORender::Parameters rp;
  rp.width = W;
  rp.height = H;
  mrpt::opengl::CFBORender render(rp);
  render.setCamera(scene, cam);
  mrpt::img::CImage img;
  render.render_RGB(scene, img);

  namespace fs = std::filesystem;
  const fs::path out(path);
  if (out.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(out.parent_path(), ec);
  }
  const std::string part = path + ".part.png";
  if (!img.saveToFile(part))
    throw OutputError(path, "the PNG could not be written");
  nlohmann::json j;
  j["t_s"] = f.t_s;
  j["width_px"] = W;
  j["height_px"] = H;
  j["centre_x_m"] = c.x;
  j["centre_y_m"] = c.y;
  j["px_per_m"] = scale;
  j["robots"] = nlohmann::json::array();
  const auto& names = m.scene.info().names;
  for (std::size_t i = 0; i < f.poses.size(); ++i) {
    const Pose2& p = f.poses[i];
    j["robots"].push_back(
        {{"name", i < names.size() ? names[i] : std::to_string(i)},
         {"x_m", p.x},
         {"y_m", p.y},
         {"theta_rad", p.theta},
         {"px", 0.5 * W + (p.x - c.x) * scale},
         {"py", 0.5 * H - (p.y - c.y) * scale}});
  }
  {
    std::ofstream js(path + ".json.part", std::ios::binary);
    js << j.dump(2) << "\n";
    if (!js) throw OutputError(path + ".json", "cannot write");
  }
  std::error_code ec;
  fs::rename(part, path, ec);
  if (!ec) fs::rename(path + ".json.part", path + ".json", ec);
  if (ec) throw OutputError(path, ec.message(), "rename into");
}

}  // namespace formsim::viz
