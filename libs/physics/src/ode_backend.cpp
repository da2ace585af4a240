#include "formsim/physics/ode_backend.h"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "formsim/core/angles.h"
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
  v.choice("free_rolling", free_rolling, {"closed_form", "ode"},
           "model = lean: a robot with nothing near that rolls within its "
           "grip moves in closed form, out of ODE (closed_form; the same "
           "motion as ODE's step, docs/benchmarks.md), or ODE steps every "
           "robot (ode)");
  v.real("handover_margin_m", handover_margin_m, "m",
         "free_rolling = closed_form: ODE steps a robot while a wall or "
         "robot is within this gap of its circumscribed circle (it leaves "
         "ODE beyond twice this gap)",
         params::Range::positive());
  v.real("grip_use_max", grip_use_max, "-",
         "free_rolling = closed_form: ODE steps a robot whose servo needs "
         "more than this fraction of a wheel's traction cap or lateral grip",
         params::Range::open(0.0, 1.0));
  v.real("release_slip_mps", release_slip_mps, "m/s",
         "free_rolling = closed_form: a robot leaves ODE only when no wheel "
         "or caster contact point moves off its rolling velocity by more "
         "than this",
         params::Range::positive());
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
  // Free rolling in closed form (lean model): while `free`, the body is
  // disabled in ODE and the robot's state is (x, y, th) of frame B, its
  // velocity the servo's; tilt (the body's rotation relative to its
  // heading) and com_z are what the body had when it left ODE, and it
  // gets them back when handed to ODE.
  bool free = false;
  double x = 0.0, y = 0.0, th = 0.0;
  double c = 1.0, s = 0.0;    // while free: cos, sin of th
  double cx = 0.0, cy = 0.0;  // while free: the box centre (the COM's x, y)
  Twist2 vel;                 // while free: the velocity of the last step
  double tilt[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  double com_z = 0.0;
  double gap = 0.0;  // smallest gap to a wall or robot this step [m]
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
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  // touching boxes
  std::vector<std::size_t> rank;    // place of each robot in `sweep`
  std::vector<std::uint64_t> cell;  // grid cell (row, column) of each
  std::vector<std::size_t> grid;    // robot indices sorted by cell
  double robot_radius = 0.0;        // circumscribed radius of the box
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
  bool closed_form = false;  // free_rolling = closed_form, lean model
  double izz = 0.0;          // chassis yaw inertia about its COM [kg m^2]
  std::uint64_t ode_robot_steps = 0, robot_steps = 0;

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

  /// Centre of robot i's contact box in W (the COM's x, y).
  void boxCentre(const Robot& rb, double& x, double& y) const {
    if (rb.free) {
      x = rb.cx;
      y = rb.cy;
      return;
    }
    const dReal* p = dGeomGetPosition(rb.box);
    x = p[0];
    y = p[1];
  }

  /// Box centres of every robot (read once per step: a geom's position is
  /// recomputed from its body on each read after the body moved), and the
  /// robots sorted by x.
  void sortRobots() {
    const std::size_t n = r.size();
    xs.resize(n);
    ys.resize(n);
    for (std::size_t i = 0; i < n; ++i) boxCentre(r[i], xs[i], ys[i]);
    insertionSortBy(sweep, [this](std::size_t i) { return xs[i]; });
  }

  /// With closed-form rolling: each robot's gap to its nearest other robot
  /// (their circumscribed circles), if below twice the hand-over margin,
  /// and the pairs whose boxes' bounding squares overlap (the contact
  /// candidates), in the order of the sweep along x (so that ODE gets its
  /// contacts in the same order as with free_rolling = ode). The pairs come
  /// from a uniform grid of cells as wide as the gap looked for, kept sorted
  /// by row then column: each robot is tested against the rest of its cell,
  /// the next cell of its row and the three cells of the next row, so the
  /// work is linear in the robots whatever their layout (a sweep along x
  /// alone scans every robot of a formation's row).
  void robotGaps() {
    pairs.clear();
    const std::size_t n = r.size();
    if (n < 2) return;
    sortRobots();
    rank.resize(n);
    for (std::size_t a = 0; a < n; ++a) rank[sweep[a]] = a;
    const double reach = 2.0 * robot_radius;
    const double look = reach + 2.0 * o.handover_margin_m;
    cell.resize(n);
    constexpr std::int64_t kOffset = std::int64_t{1} << 31;
    for (std::size_t i = 0; i < n; ++i) {
      const auto cx = static_cast<std::int64_t>(std::floor(xs[i] / look));
      const auto cy = static_cast<std::int64_t>(std::floor(ys[i] / look));
      cell[i] =
          (static_cast<std::uint64_t>(static_cast<std::uint32_t>(cy + kOffset))
           << 32) |
          static_cast<std::uint32_t>(cx + kOffset);
    }
    if (grid.size() != n) {
      grid.resize(n);
      for (std::size_t i = 0; i < n; ++i) grid[i] = i;
    }
    insertionSortBy(grid, [this](std::size_t i) { return cell[i]; });
    const auto test = [&](std::size_t i, std::size_t j) {
      const double dx = xs[j] - xs[i], dy = ys[j] - ys[i];
      if (std::abs(dx) > look || std::abs(dy) > look) return;
      const double g = std::hypot(dx, dy) - reach;
      r[i].gap = std::min(r[i].gap, g);
      r[j].gap = std::min(r[j].gap, g);
      if (std::abs(dx) <= reach && std::abs(dy) <= reach) {
        if (rank[i] < rank[j])
          pairs.emplace_back(i, j);
        else
          pairs.emplace_back(j, i);
      }
    };
    const std::uint64_t row = std::uint64_t{1} << 32;
    std::size_t next = 0;  // first robot at or past the next row's cells
    for (std::size_t a = 0; a < n; ++a) {
      const std::size_t i = grid[a];
      const std::uint64_t k = cell[i];
      for (std::size_t b2 = a + 1; b2 < n && cell[grid[b2]] <= k + 1; ++b2)
        test(i, grid[b2]);
      const std::uint64_t lo = k + row - 1, hi = k + row + 1;
      while (next < n && cell[grid[next]] < lo) ++next;
      for (std::size_t b2 = next; b2 < n && cell[grid[b2]] <= hi; ++b2)
        test(i, grid[b2]);
    }
    std::sort(pairs.begin(), pairs.end(), [this](const auto& p, const auto& q) {
      return rank[p.first] != rank[q.first] ? rank[p.first] < rank[q.first]
                                            : rank[p.second] < rank[q.second];
    });
  }

  /// Chassis contacts between the robots ODE steps: pairs whose boxes'
  /// bounding squares overlap (with closed-form rolling, the pairs
  /// robotGaps() found in which ODE steps both robots).
  void collideRobots() {
    if (closed_form) {
      // A free robot's body sits where it left ODE: never collide it (a
      // pair with a free robot is at least the margin apart).
      for (const auto& [i, j] : pairs)
        if (!r[i].free && !r[j].free) nearCallback(this, r[i].box, r[j].box);
      return;
    }
    const std::size_t n = r.size();
    if (n < 2) return;
    sortRobots();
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

  /// Calls f(wall index) for each wall whose box overlaps the square of
  /// half-side `half` round (x, y), once each.
  template <class F>
  void forWallsNear(double x, double y, double half, F&& f) {
    const double x0 = x - half, x1 = x + half;
    const double y0 = y - half, y1 = y + half;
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
          f(w);
        }
      }
  }

  /// With closed-form rolling: each robot's gap to its nearest wall.
  void wallGaps() {
    if (walls.empty()) return;
    const double look = robot_radius + 2.0 * o.handover_margin_m;
    for (Robot& rb : r) {
      double x, y;
      boxCentre(rb, x, y);
      forWallsNear(x, y, look, [&](std::uint32_t w) {
        const Wall& wl = walls[w];
        const double dx = std::max({wl.x0 - x, 0.0, x - wl.x1});
        const double dy = std::max({wl.y0 - y, 0.0, y - wl.y1});
        rb.gap = std::min(rb.gap, std::hypot(dx, dy) - robot_radius);
      });
    }
  }

  void collideWalls() {
    if (walls.empty()) return;
    for (Robot& rb : r) {
      if (rb.free) continue;  // no wall within the margin
      double x, y;
      boxCentre(rb, x, y);
      forWallsNear(x, y, robot_radius, [&](std::uint32_t w) {
        nearCallback(this, rb.box, walls[w].geom);
      });
    }
  }

  /// Whether robot rb's servo, going from wheel speeds `before` to its
  /// setpoint in one step, stays within grip_use_max of each wheel's
  /// traction cap and lateral grip, rolling without slip: the planar
  /// rigid body's wheel forces for the servo's accelerations (the caster
  /// is frictionless), against the traction cap and against wheel friction
  /// times each wheel's load (the load moved between wheels and caster,
  /// and between the wheels, by the accelerations).
  bool gripHolds(const Robot& rb, const WheelSpeeds& before) const {
    const double dt = o.step_s, rad = b.wheel_radius_m;
    const double sep = b.wheel_separation_m;
    const double a_l = rad * (rb.servo.left_radps - before.left_radps) / dt;
    const double a_r = rad * (rb.servo.right_radps - before.right_radps) / dt;
    const Twist2 u = wheelsToTwist(before, rad, sep);
    const double acc = 0.5 * (a_l + a_r), wdot = (a_r - a_l) / sep;
    const double d = com_x(), m = b.mass_kg;
    const double fx = m * (acc - u.w * u.w * d);            // along the heading
    const double fy = m * (u.v * u.w + wdot * d);           // sideways
    const double diff = 2.0 / sep * (izz * wdot + d * fy);  // F_r - F_l
    const double cap = o.grip_use_max * rb.traction_cap;
    if (std::abs(0.5 * (fx - diff)) > cap || std::abs(0.5 * (fx + diff)) > cap)
      return false;
    // Wheel loads: pitch balance between the axle and the caster, then
    // roll balance between the wheels.
    const double span = -b.caster_x_m;
    if (span <= 0.0) return false;
    const double wheels =
        m * (9.81 * (d - b.caster_x_m) - (fx / m) * b.com_height_m) / span;
    const double shift = std::abs(fy) * b.com_height_m / sep;
    const double load = 0.5 * wheels - shift;
    return load > 0.0 &&
           0.5 * std::abs(fy) <= o.grip_use_max * rb.wheel_mu * load;
  }

  /// Whether robot rb's body rolls on the ground as the free-rolling
  /// model would: each wheel contact point moving at its rim speed along
  /// the heading, nothing sideways or vertical, the caster on the ground.
  bool rolls(const Robot& rb) const {
    const dReal* R = dBodyGetRotation(rb.chassis);
    const double hx = R[0], hy = R[4], n = std::hypot(hx, hy);
    const double tol = o.release_slip_mps;
    for (int k = 0; k < 2; ++k) {
      dVector3 p, v;
      dBodyGetRelPointPos(rb.chassis, -com_x(),
                          (k == 0 ? 0.5 : -0.5) * b.wheel_separation_m,
                          -b.com_height_m, p);
      dBodyGetPointVel(rb.chassis, p[0], p[1], p[2], v);
      const double rim = b.wheel_radius_m *
                         (k == 0 ? rb.servo.left_radps : rb.servo.right_radps);
      const double ex = v[0] - rim * hx / n, ey = v[1] - rim * hy / n;
      if (std::sqrt(ex * ex + ey * ey + v[2] * v[2]) > tol) return false;
    }
    dVector3 p, v;
    dBodyGetRelPointPos(rb.chassis, b.caster_x_m - com_x(), 0.0,
                        -b.com_height_m, p);
    dBodyGetPointVel(rb.chassis, p[0], p[1], p[2], v);
    return std::abs(v[2]) <= tol;
  }

  /// Takes robot rb out of ODE: its state from the body, the body off.
  void release(Robot& rb, std::size_t i) {
    const Pose2 X = poseOf(i);
    rb.x = X.x;
    rb.y = X.y;
    rb.th = X.theta;
    const dReal* R = dBodyGetRotation(rb.chassis);
    const double c = std::cos(X.theta), s = std::sin(X.theta);
    rb.c = c;
    rb.s = s;
    rb.cx = X.x + c * com_x();
    rb.cy = X.y + s * com_x();
    for (int col = 0; col < 3; ++col) {  // tilt = Rz(-th) R
      rb.tilt[col] = c * R[col] + s * R[4 + col];
      rb.tilt[4 + col] = -s * R[col] + c * R[4 + col];
      rb.tilt[8 + col] = R[8 + col];
    }
    rb.com_z = dBodyGetPosition(rb.chassis)[2];
    dBodyDisable(rb.chassis);
    rb.free = true;
  }

  /// Hands robot rb to ODE: the body at its pose, tilt and height, moving
  /// with the servo's velocity, on.
  void handOver(Robot& rb) {
    const double c = rb.c, s = rb.s;
    dMatrix3 R;
    for (int col = 0; col < 3; ++col) {  // R = Rz(th) tilt
      R[col] = c * rb.tilt[col] - s * rb.tilt[4 + col];
      R[4 + col] = s * rb.tilt[col] + c * rb.tilt[4 + col];
      R[8 + col] = rb.tilt[8 + col];
    }
    R[3] = R[7] = R[11] = 0.0;
    const double ox = R[0] * com_x() + R[2] * b.com_height_m;
    const double oy = R[4] * com_x() + R[6] * b.com_height_m;
    dBodySetRotation(rb.chassis, R);
    dBodySetPosition(rb.chassis, rb.x + ox, rb.y + oy, rb.com_z);
    const Twist2 u = rb.vel;
    dBodySetLinearVel(rb.chassis, u.v * c - u.w * oy, u.v * s + u.w * ox, 0.0);
    dBodySetAngularVel(rb.chassis, 0.0, 0.0, u.w);
    dBodyEnable(rb.chassis);
    rb.free = false;
  }

  /// One step of a free robot, as ODE steps a body rolling without slip:
  /// velocity from the servo, the centre of mass moved by it, the heading
  /// by ODE's (normalised, first-order) quaternion update.
  void roll(Robot& rb) const {
    const double dt = o.step_s, d = com_x();
    const Twist2 u =
        wheelsToTwist(rb.servo, b.wheel_radius_m, b.wheel_separation_m);
    rb.vel = u;
    const double c = rb.c, s = rb.s;
    const double cx = rb.cx + (u.v * c - u.w * s * d) * dt;
    const double cy = rb.cy + (u.v * s + u.w * c * d) * dt;
    rb.th = wrapToPi(rb.th + 2.0 * std::atan(0.5 * u.w * dt));
    rb.c = std::cos(rb.th);
    rb.s = std::sin(rb.th);
    rb.cx = cx;
    rb.cy = cy;
    rb.x = cx - rb.c * d;
    rb.y = cy - rb.s * d;
  }

  Pose2 poseOf(std::size_t i) const {
    const Robot& rb = r[i];
    if (rb.free) return {rb.x, rb.y, rb.th};
    const dReal* p = dBodyGetPosition(rb.chassis);
    const dReal* R = dBodyGetRotation(rb.chassis);
    // B = COM - R (chassis_x, 0, com_height).
    const double bx = p[0] - (R[0] * b.chassis_x_m + R[2] * b.com_height_m);
    const double by = p[1] - (R[4] * b.chassis_x_m + R[6] * b.com_height_m);
    return {bx, by, std::atan2(R[4], R[0])};
  }

  void step() {
    const double dt = o.step_s;
    // Ground: wheels and caster as spheres on the plane z = 0.
    const double caster_rel[3] = {b.caster_x_m - com_x(), 0.0,
                                  b.caster_radius_m - b.com_height_m};
    const double max_dw = b.max_wheel_accel_radps2 * dt;
    if (closed_form)
      for (Robot& rb : r) rb.gap = 2.0 * o.handover_margin_m;
    for (Robot& rb : r) {
      const WheelSpeeds before = rb.servo;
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
      // A servo beyond the grip counts as a gap below any margin.
      if (closed_form && !gripHolds(rb, before)) rb.gap = -1.0;
    }
    if (closed_form) {
      // Who ODE steps: a free robot near something, or beyond its grip,
      // is handed over; a robot in ODE is released when clear by twice
      // the margin, rolling and within its grip.
      robotGaps();
      wallGaps();
      for (std::size_t i = 0; i < r.size(); ++i) {
        Robot& rb = r[i];
        if (rb.free) {
          if (rb.gap < o.handover_margin_m) handOver(rb);
        } else if (rb.gap >= 2.0 * o.handover_margin_m && rolls(rb)) {
          release(rb, i);
        }
      }
    }
    bool any_ode = false;
    for (Robot& rb : r) {
      if (rb.free) continue;
      any_ode = true;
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
    if (any_ode) {
      if (o.stepper == "quickstep")
        dWorldQuickStep(world, dt);
      else
        dWorldStep(world, dt);
      dJointGroupEmpty(contacts);
    }
    for (Robot& rb : r) {
      ++robot_steps;
      if (rb.free)
        roll(rb);
      else
        ++ode_robot_steps;
    }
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
  m.robot_radius = burger.footprintRadius();
  m.contacts = dJointGroupCreate(0);
  m.closed_form = m.lean() && ode.free_rolling == "closed_form";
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
  m.izz = mass.I[10];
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
  if (m.closed_form) {
    // Starts at rest on its wheels, out of ODE until something is near.
    rb.x = X_W0.x;
    rb.y = X_W0.y;
    rb.th = wrapToPi(X_W0.theta);
    rb.c = std::cos(rb.th);
    rb.s = std::sin(rb.th);
    rb.cx = rb.x + rb.c * b.chassis_x_m;
    rb.cy = rb.y + rb.s * b.chassis_x_m;
    rb.com_z = b.com_height_m;
    rb.free = true;
    dBodyDisable(rb.chassis);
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

Pose2 OdeBackend::pose(std::size_t i) const { return impl_->poseOf(i); }

double OdeBackend::height(std::size_t i) const {
  const Impl& m = *impl_;
  const Robot& rb = m.r[i];
  const double b_x = m.b.chassis_x_m, b_z = m.b.com_height_m;
  if (rb.free) return rb.com_z - (rb.tilt[8] * b_x + rb.tilt[10] * b_z);
  const dReal* p = dBodyGetPosition(rb.chassis);
  const dReal* R = dBodyGetRotation(rb.chassis);
  return p[2] - (R[8] * b_x + R[10] * b_z);
}

Twist2 OdeBackend::twist(std::size_t i) const {
  const Impl& m = *impl_;
  const Robot& rb = m.r[i];
  if (rb.free) return rb.vel;
  dVector3 vel;
  const Pose2 X = pose(i);
  dBodyGetPointVel(rb.chassis, X.x, X.y, 0.0, vel);  // at B's origin
  const dReal* w = dBodyGetAngularVel(rb.chassis);
  return {vel[0] * std::cos(X.theta) + vel[1] * std::sin(X.theta), w[2]};
}

bool OdeBackend::steppedByOde(std::size_t i) const { return !impl_->r[i].free; }

double OdeBackend::odeShare() const {
  const Impl& m = *impl_;
  return m.robot_steps == 0 ? 1.0
                            : static_cast<double>(m.ode_robot_steps) /
                                  static_cast<double>(m.robot_steps);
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
