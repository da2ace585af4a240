#include "formsim/physics/ode_backend.h"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "formsim/core/error.h"
#include "formsim/core/sort.h"

namespace formsim::physics {

void OdeParams::visit(params::Visitor& v) {
  v.integer("iterations", iterations, "-", "QuickStep solver iterations",
            params::Range::closed(1, 1000));
  v.real("erp", erp, "-", "joint error reduction parameter",
         params::Range::closed(0.0, 1.0));
  v.real("cfm", cfm, "-", "joint constraint force mixing",
         params::Range::nonNegative());
  v.real("contact_erp", contact_erp, "-", "contact error reduction",
         params::Range::closed(0.0, 1.0));
  v.real("contact_cfm", contact_cfm, "-",
         "contact constraint force mixing (softness)",
         params::Range::nonNegative());
  v.choice("stepper", stepper, {"exact", "quickstep"},
           "ODE stepper: exact (dWorldStep, Dantzig LCP) or quickstep "
           "(iterative; needs many iterations for the hinged model)");
  v.real("collision_debounce_s", collision_debounce_s, "s",
         "a contact counts as a new collision only after this long apart",
         params::Range::nonNegative());
  v.real("hinged_max_step_s", hinged_max_step_s, "s",
         "model = hinged: a longer [scenario] physics_dt_s is split into "
         "equal sub-steps no longer than this (0: never)",
         params::Range::nonNegative());
}

namespace {

void initOdeOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    dInitODE2(0);
    FORMSIM_CHECK(dCheckConfiguration("ODE_double_precision") == 1,
                  "formsim needs ODE built in double precision");
  });
  dAllocateODEDataForThread(dAllocateMaskAll);
}

struct Robot {
  WheelSpeeds cmd;    // clamped commanded wheel speeds
  WheelSpeeds servo;  // the servo's setpoint: cmd, rate-limited
  dBodyID chassis = nullptr;
  dBodyID wheel[2] = {nullptr, nullptr};  // left, right
  dJointID hinge[2] = {nullptr, nullptr};
  dGeomID box = nullptr;
  double angle[2] = {0.0, 0.0};       // unwrapped wheel angles
  double last_hinge[2] = {0.0, 0.0};  // last raw hinge angles
  double wheel_mu = 0.0;              // wheel-ground friction (slip faults)
  double traction_cap = 0.0;          // lean model [N], from wheel_mu
  bool contact = false;
};

constexpr std::intptr_t kWall = -1;

}  // namespace

struct OdeBackend::Impl {
  BurgerParams b;
  OdeParams o;
  dWorldID world = nullptr;
  // Broad phase of our own (measured: ODE's hash spaces cost more than the
  // rest of the collision work here). Walls: a uniform grid of cell size
  // kWallCell over the static boxes; robots: sweep and prune along x.
  struct Wall {
    dGeomID geom;
    double x0, y0, x1, y1;
  };
  static constexpr double kWallCell = 1.0;  // [m]
  std::vector<Wall> walls;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> wall_grid;
  std::vector<std::uint32_t> wall_stamp;
  std::uint32_t stamp = 0;
  std::vector<std::size_t> sweep;  // robot indices sorted by x
  std::vector<double> xs, ys;      // box centres this step
  double robot_radius = 0.0;       // circumscribed radius of the box
  dJointGroupID contacts = nullptr;
  std::vector<Robot> r;
  std::uint64_t steps = 0;
  std::size_t collisions = 0;
  double max_depth = 0.0;  // deepest chassis contact so far [m]
  // Last contact time per pair (robot, other robot or kWall), and the
  // pair's current collision in the log.
  struct Touch {
    double t = 0.0;
    std::size_t log = 0;
  };
  std::map<std::pair<std::intptr_t, std::intptr_t>, Touch> last_touch;
  std::vector<Collision> log;
  std::vector<std::pair<std::intptr_t, std::intptr_t>> touching;

  // Chassis centre of mass in frame B, and the caster ball centre.
  double com_x() const { return b.chassis_x_m; }
  double time() const { return static_cast<double>(steps) * o.step_s; }

  bool is_lean = true;  // b.model == "lean", kept (step() asks per robot)
  bool lean() const { return is_lean; }

  /// Traction limit of one lean-model wheel [N]: the motor torque over the
  /// wheel radius, or friction times the static load on the wheel (the
  /// centre of mass sits between the axle and the caster), the lower one.
  double leanTractionCap(double wheel_mu) const {
    const double span = -b.caster_x_m;
    double share = span > 0.0 ? (b.chassis_x_m - b.caster_x_m) / span : 1.0;
    share = std::clamp(share, 0.0, 1.0);
    const double load = 0.5 * b.mass_kg * 9.81 * share;
    return std::min(b.max_wheel_torque_Nm / b.wheel_radius_m, wheel_mu * load);
  }

  void groundContact(dBodyID body, const dVector3 p, double radius, double mu,
                     const Robot* servo = nullptr, double wheel_radps = 0.0) {
    const double depth = radius - p[2];
    if (depth <= 0.0) return;
    dContact c{};
    c.surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
    c.surface.mu = mu;
    if (servo) {
      // Lean wheel: friction direction 1 along the heading, its surface
      // moving at the wheel's rim speed, traction capped at a force (no
      // Approx1_1); lateral grip mu2 scales with the normal force.
      const dReal* R = dBodyGetRotation(body);
      const double hx = R[0], hy = R[4], n = std::hypot(hx, hy);
      c.surface.mode = dContactSoftERP | dContactSoftCFM | dContactMu2 |
                       dContactFDir1 | dContactMotion1 | dContactApprox1_2;
      c.surface.mu = servo->traction_cap;
      c.surface.mu2 = servo->wheel_mu;
      c.surface.motion1 = wheel_radps * b.wheel_radius_m;
      c.fdir1[0] = hx / n;
      c.fdir1[1] = hy / n;
      c.fdir1[2] = 0.0;
    }
    c.surface.soft_erp = o.contact_erp;
    c.surface.soft_cfm = o.contact_cfm;
    c.geom.pos[0] = p[0];
    c.geom.pos[1] = p[1];
    c.geom.pos[2] = 0.0;
    c.geom.normal[0] = 0.0;
    c.geom.normal[1] = 0.0;
    c.geom.normal[2] = 1.0;
    c.geom.depth = depth;
    dJointAttach(dJointCreateContact(world, contacts, &c), body, nullptr);
  }

  static void nearCallback(void* data, dGeomID g1, dGeomID g2) {
    auto* m = static_cast<Impl*>(data);
    dContact c[4];
    const int n = dCollide(g1, g2, 4, &c[0].geom, sizeof(dContact));
    if (n <= 0) return;
    const auto id = [](dGeomID g) {
      return reinterpret_cast<std::intptr_t>(dGeomGetData(g)) - 1;
    };
    const std::intptr_t a = id(g1), bb = id(g2);
    if (a >= 0) m->r[static_cast<std::size_t>(a)].contact = true;
    if (bb >= 0) m->r[static_cast<std::size_t>(bb)].contact = true;
    m->touching.emplace_back(std::max(a, bb), std::min(a, bb));
    for (int k = 0; k < n; ++k) {
      m->max_depth = std::max(m->max_depth, c[k].geom.depth);
      c[k].surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
      c[k].surface.mu = m->b.body_friction;
      c[k].surface.soft_erp = m->o.contact_erp;
      c[k].surface.soft_cfm = m->o.contact_cfm;
      dJointAttach(dJointCreateContact(m->world, m->contacts, &c[k]),
                   dGeomGetBody(g1), dGeomGetBody(g2));
    }
  }

  static std::uint64_t cellKey(std::int64_t cx, std::int64_t cy) {
    // Unsigned: shifting a negative cell index would be undefined.
    return (static_cast<std::uint64_t>(cx) << 32) ^
           static_cast<std::uint32_t>(cy);
  }

  /// Centre of robot i's contact box in W.
  void boxCentre(const Robot& rb, double& x, double& y) const {
    const dReal* p = dGeomGetPosition(rb.box);
    x = p[0];
    y = p[1];
  }

  void collideRobots() {
    const std::size_t n = r.size();
    if (n < 2) return;
    // Box centres read once per step (a geom's position is recomputed
    // from its body on each read after the body moved).
    xs.resize(n);
    ys.resize(n);
    for (std::size_t i = 0; i < n; ++i) boxCentre(r[i], xs[i], ys[i]);
    insertionSortBy(sweep, [this](std::size_t i) { return xs[i]; });
    const double reach = 2.0 * robot_radius;
    for (std::size_t a = 0; a < n; ++a) {
      const std::size_t i = sweep[a];
      for (std::size_t bi = a + 1; bi < n; ++bi) {
        const std::size_t j = sweep[bi];
        if (xs[j] - xs[i] > reach) break;
        if (std::abs(ys[j] - ys[i]) > reach) continue;
        nearCallback(this, r[i].box, r[j].box);
      }
    }
  }

  void collideWalls() {
    if (walls.empty()) return;
    for (Robot& rb : r) {
      double x, y;
      boxCentre(rb, x, y);
      const double x0 = x - robot_radius, x1 = x + robot_radius;
      const double y0 = y - robot_radius, y1 = y + robot_radius;
      ++stamp;
      const auto c0 = static_cast<std::int64_t>(std::floor(x0 / kWallCell));
      const auto c1 = static_cast<std::int64_t>(std::floor(x1 / kWallCell));
      const auto d0 = static_cast<std::int64_t>(std::floor(y0 / kWallCell));
      const auto d1 = static_cast<std::int64_t>(std::floor(y1 / kWallCell));
      for (auto cx = c0; cx <= c1; ++cx)
        for (auto cy = d0; cy <= d1; ++cy) {
          const auto it = wall_grid.find(cellKey(cx, cy));
          if (it == wall_grid.end()) continue;
          for (std::uint32_t w : it->second) {
            if (wall_stamp[w] == stamp) continue;
            wall_stamp[w] = stamp;
            const Wall& wl = walls[w];
            if (wl.x1 < x0 || wl.x0 > x1 || wl.y1 < y0 || wl.y0 > y1) continue;
            nearCallback(this, rb.box, wl.geom);
          }
        }
    }
  }

  void step() {
    const double dt = o.step_s;
    // Ground: wheels and caster as spheres on the plane z = 0.
    const double caster_rel[3] = {b.caster_x_m - com_x(), 0.0,
                                  b.caster_radius_m - b.com_height_m};
    const double max_dw = b.max_wheel_accel_radps2 * dt;
    for (Robot& rb : r) {
      if (max_dw > 0.0) {
        const auto toward = [max_dw](double& s, double target) {
          s += std::clamp(target - s, -max_dw, max_dw);
        };
        toward(rb.servo.left_radps, rb.cmd.left_radps);
        toward(rb.servo.right_radps, rb.cmd.right_radps);
        if (!lean()) {
          dJointSetHingeParam(rb.hinge[0], dParamVel, rb.servo.left_radps);
          dJointSetHingeParam(rb.hinge[1], dParamVel, rb.servo.right_radps);
        }
      } else {
        rb.servo = rb.cmd;
      }
      if (lean()) {
        for (int k = 0; k < 2; ++k) {
          dVector3 wp;
          dBodyGetRelPointPos(rb.chassis, -com_x(),
                              (k == 0 ? 0.5 : -0.5) * b.wheel_separation_m,
                              b.wheel_radius_m - b.com_height_m, wp);
          groundContact(rb.chassis, wp, b.wheel_radius_m, 0.0, &rb,
                        k == 0 ? rb.servo.left_radps : rb.servo.right_radps);
        }
      } else {
        for (dBodyID w : rb.wheel)
          groundContact(w, dBodyGetPosition(w), b.wheel_radius_m, rb.wheel_mu);
      }
      dVector3 cp;
      dBodyGetRelPointPos(rb.chassis, caster_rel[0], caster_rel[1],
                          caster_rel[2], cp);
      groundContact(rb.chassis, cp, b.caster_radius_m, b.caster_friction);
    }
    // Chassis against chassis, and against walls.
    touching.clear();
    collideRobots();
    collideWalls();
    if (o.stepper == "quickstep")
      dWorldQuickStep(world, dt);
    else
      dWorldStep(world, dt);
    dJointGroupEmpty(contacts);
    ++steps;

    const double t = time();
    std::sort(touching.begin(), touching.end());
    touching.erase(std::unique(touching.begin(), touching.end()),
                   touching.end());
    const auto onset =
        [this, t](const std::pair<std::intptr_t, std::intptr_t>& pair) {
          ++collisions;
          log.push_back({t, static_cast<std::size_t>(pair.first),
                         static_cast<long>(pair.second), 0.0});
          return log.size() - 1;
        };
    for (const auto& pair : touching) {
      auto it = last_touch.find(pair);
      if (it == last_touch.end()) {
        last_touch.emplace(pair, Touch{t, onset(pair)});
      } else {
        if (t - it->second.t > o.collision_debounce_s + 0.5 * dt)
          it->second.log = onset(pair);
        it->second.t = t;
        log[it->second.log].duration_s = t - log[it->second.log].t_s;
      }
    }
    // Encoders: the lean servo turns the wheel at its commanded speed; the
    // hinged wheels' angles are unwrapped (they move << pi per step).
    for (Robot& rb : r) {
      if (lean()) {
        rb.angle[0] += rb.servo.left_radps * dt;
        rb.angle[1] += rb.servo.right_radps * dt;
        continue;
      }
      for (int k = 0; k < 2; ++k) {
        const double a = dJointGetHingeAngle(rb.hinge[k]);
        double d = a - rb.last_hinge[k];
        if (d > M_PI) d -= 2.0 * M_PI;
        if (d < -M_PI) d += 2.0 * M_PI;
        rb.angle[k] += d;
        rb.last_hinge[k] = a;
      }
    }
  }
};

OdeBackend::OdeBackend(const BurgerParams& burger, const OdeParams& ode)
    : impl_(std::make_unique<Impl>()) {
  initOdeOnce();
  Impl& m = *impl_;
  m.b = burger;
  m.o = ode;
  m.is_lean = burger.model == "lean";
  FORMSIM_CHECK(ode.step_s > 0.0, "physics step must be > 0");
  if (!m.lean() && ode.hinged_max_step_s > 0.0 &&
      ode.step_s > ode.hinged_max_step_s) {
    const double sub = std::ceil(ode.step_s / ode.hinged_max_step_s - 1e-9);
    m.o.step_s = ode.step_s / sub;
  }
  m.world = dWorldCreate();
  dWorldSetGravity(m.world, 0.0, 0.0, -9.81);
  dWorldSetERP(m.world, ode.erp);
  dWorldSetCFM(m.world, ode.cfm);
  dWorldSetQuickStepNumIterations(m.world, static_cast<int>(ode.iterations));
  dWorldSetAutoDisableFlag(m.world, 0);
  dWorldSetContactSurfaceLayer(m.world, 0.0);
  m.robot_radius = std::hypot(0.5 * burger.length_m, 0.5 * burger.width_m);
  m.contacts = dJointGroupCreate(0);
}

OdeBackend::~OdeBackend() {
  Impl& m = *impl_;
  dJointGroupDestroy(m.contacts);
  for (Robot& rb : m.r) dGeomDestroy(rb.box);
  for (auto& w : m.walls) dGeomDestroy(w.geom);
  dWorldDestroy(m.world);
}

std::size_t OdeBackend::robotCount() const { return impl_->r.size(); }

std::size_t OdeBackend::addRobot(const Pose2& X_W0) {
  Impl& m = *impl_;
  const BurgerParams& b = m.b;
  const double c = std::cos(X_W0.theta), s = std::sin(X_W0.theta);
  const auto toW = [&](double x, double y, double z, double out[3]) {
    out[0] = X_W0.x + c * x - s * y;
    out[1] = X_W0.y + s * x + c * y;
    out[2] = z;
  };
  dMatrix3 R;
  dRFromAxisAndAngle(R, 0.0, 0.0, 1.0, X_W0.theta);

  Robot rb;
  rb.wheel_mu = b.wheel_friction;
  rb.traction_cap = m.leanTractionCap(rb.wheel_mu);
  const double chassis_mass =
      m.lean() ? b.mass_kg : b.mass_kg - 2.0 * b.wheel_mass_kg;
  FORMSIM_CHECK(chassis_mass > 0.0, "wheels heavier than the robot");
  rb.chassis = dBodyCreate(m.world);
  dMass mass;
  dMassSetBoxTotal(&mass, chassis_mass, b.length_m,
                   b.width_m - 2.0 * b.wheel_width_m, b.height_m);
  dBodySetMass(rb.chassis, &mass);
  double p[3];
  toW(b.chassis_x_m, 0.0, b.com_height_m, p);
  dBodySetPosition(rb.chassis, p[0], p[1], p[2]);
  dBodySetRotation(rb.chassis, R);

  // Contact box: the whole footprint, from 1 cm above ground to the top.
  const double clearance = 0.01;
  rb.box = dCreateBox(nullptr, b.length_m, b.width_m, b.height_m - clearance);
  dGeomSetBody(rb.box, rb.chassis);
  dGeomSetOffsetPosition(
      rb.box, 0.0, 0.0,
      clearance + 0.5 * (b.height_m - clearance) - b.com_height_m);
  dGeomSetData(rb.box, reinterpret_cast<void*>(
                           static_cast<std::intptr_t>(m.r.size()) + 1));

  for (int k = 0; k < 2 && !m.lean(); ++k) {
    const double side = k == 0 ? 1.0 : -1.0;  // left is +y
    rb.wheel[k] = dBodyCreate(m.world);
    dMass wm;
    dMassSetCylinderTotal(&wm, b.wheel_mass_kg, 2, b.wheel_radius_m,
                          b.wheel_width_m);
    dBodySetMass(rb.wheel[k], &wm);
    toW(0.0, side * 0.5 * b.wheel_separation_m, b.wheel_radius_m, p);
    dBodySetPosition(rb.wheel[k], p[0], p[1], p[2]);
    dBodySetRotation(rb.wheel[k], R);
    rb.hinge[k] = dJointCreateHinge(m.world, nullptr);
    // Body 1 is the wheel: ODE measures hinge angle and motor speed as
    // axis . (w_body1 - w_body2), so a positive speed rolls forward.
    dJointAttach(rb.hinge[k], rb.wheel[k], rb.chassis);
    dJointSetHingeAnchor(rb.hinge[k], p[0], p[1], p[2]);
    dJointSetHingeAxis(rb.hinge[k], -s, c, 0.0);  // +y of B
    dJointSetHingeParam(rb.hinge[k], dParamFMax, b.max_wheel_torque_Nm);
    dJointSetHingeParam(rb.hinge[k], dParamVel, 0.0);
    rb.last_hinge[k] = dJointGetHingeAngle(rb.hinge[k]);
  }
  m.r.push_back(rb);
  m.sweep.push_back(m.r.size() - 1);
  return m.r.size() - 1;
}

void OdeBackend::addStaticBox(double x_min, double y_min, double x_max,
                              double y_max, double height) {
  Impl& m = *impl_;
  FORMSIM_CHECK(x_max > x_min && y_max > y_min && height > 0.0,
                "degenerate wall box");
  dGeomID g = dCreateBox(nullptr, x_max - x_min, y_max - y_min, height);
  dGeomSetPosition(g, 0.5 * (x_min + x_max), 0.5 * (y_min + y_max),
                   0.5 * height);
  dGeomSetData(g, reinterpret_cast<void*>(kWall + 1));
  const auto w = static_cast<std::uint32_t>(m.walls.size());
  m.walls.push_back({g, x_min, y_min, x_max, y_max});
  m.wall_stamp.push_back(0);
  const double cell = Impl::kWallCell;
  for (auto cx = static_cast<std::int64_t>(std::floor(x_min / cell));
       cx <= static_cast<std::int64_t>(std::floor(x_max / cell)); ++cx)
    for (auto cy = static_cast<std::int64_t>(std::floor(y_min / cell));
         cy <= static_cast<std::int64_t>(std::floor(y_max / cell)); ++cy)
      m.wall_grid[Impl::cellKey(cx, cy)].push_back(w);
}

void OdeBackend::setCommand(std::size_t i, const Twist2& u) {
  Impl& m = *impl_;
  FORMSIM_CHECK(i < m.r.size(), "robot index out of range");
  const WheelSpeeds ws =
      clampWheels(twistToWheels(u, m.b.wheel_radius_m, m.b.wheel_separation_m),
                  m.b.max_wheel_radps);
  m.r[i].cmd = ws;
  if (m.lean() || m.b.max_wheel_accel_radps2 > 0.0) return;  // step() sets it
  dJointSetHingeParam(m.r[i].hinge[0], dParamVel, ws.left_radps);
  dJointSetHingeParam(m.r[i].hinge[1], dParamVel, ws.right_radps);
}

void OdeBackend::advance(double dt_s) {
  Impl& m = *impl_;
  const double n_real = dt_s / m.o.step_s;
  const auto n = static_cast<std::uint64_t>(std::llround(n_real));
  FORMSIM_CHECK(n >= 1 && std::abs(n_real - static_cast<double>(n)) < 1e-6,
                "advance() needs a whole number of physics steps");
  for (Robot& rb : m.r) rb.contact = false;
  for (std::uint64_t k = 0; k < n; ++k) m.step();
}

Pose2 OdeBackend::pose(std::size_t i) const {
  const Impl& m = *impl_;
  const dReal* p = dBodyGetPosition(m.r[i].chassis);
  const dReal* R = dBodyGetRotation(m.r[i].chassis);
  // B = COM - R (chassis_x, 0, com_height).
  const double bx = p[0] - (R[0] * m.b.chassis_x_m + R[2] * m.b.com_height_m);
  const double by = p[1] - (R[4] * m.b.chassis_x_m + R[6] * m.b.com_height_m);
  return {bx, by, std::atan2(R[4], R[0])};
}

double OdeBackend::height(std::size_t i) const {
  const Impl& m = *impl_;
  const dReal* p = dBodyGetPosition(m.r[i].chassis);
  const dReal* R = dBodyGetRotation(m.r[i].chassis);
  return p[2] - (R[8] * m.b.chassis_x_m + R[10] * m.b.com_height_m);
}

Twist2 OdeBackend::twist(std::size_t i) const {
  const Impl& m = *impl_;
  dVector3 vel;
  const Pose2 X = pose(i);
  dBodyGetPointVel(m.r[i].chassis, X.x, X.y, 0.0, vel);  // at B's origin
  const dReal* w = dBodyGetAngularVel(m.r[i].chassis);
  return {vel[0] * std::cos(X.theta) + vel[1] * std::sin(X.theta), w[2]};
}

WheelAngles OdeBackend::wheelAngles(std::size_t i) const {
  return {impl_->r[i].angle[0], impl_->r[i].angle[1]};
}

bool OdeBackend::setWheelFriction(std::size_t i, double mu) {
  Impl& m = *impl_;
  FORMSIM_CHECK(i < m.r.size(), "robot index out of range");
  FORMSIM_CHECK(mu >= 0.0 && std::isfinite(mu), "friction must be >= 0");
  m.r[i].wheel_mu = mu;
  m.r[i].traction_cap = m.leanTractionCap(mu);
  return true;
}

std::size_t OdeBackend::collisions() const { return impl_->collisions; }

const std::vector<Collision>& OdeBackend::collisionLog() const {
  return impl_->log;
}

bool OdeBackend::inContact(std::size_t i) const { return impl_->r[i].contact; }

double OdeBackend::maxPenetration() const { return impl_->max_depth; }

double OdeBackend::time() const { return impl_->time(); }

double OdeBackend::physicsStep() const { return impl_->o.step_s; }

}  // namespace formsim::physics
