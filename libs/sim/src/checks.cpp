#include "formsim/sim/checks.h"

#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "formsim/config/ini.h"
#include "formsim/core/error.h"
#include "formsim/core/params.h"
#include "formsim/formation/registry.h"
#include "formsim/sim/scenario.h"

namespace formsim::sim {

namespace {

using config::formatReal;

struct Bound {
  double lo, hi;
  const char* why;
};

/// Bounds tighter than kMaxScenarioMagnitude, by key (any section with
/// that key) or by "section.key".
const std::map<std::string, Bound>& bounds() {
  constexpr double P = kMaxPosition_m;
  static const std::map<std::string, Bound> b{
      {"scenario.physics_dt_s", {1e-5, 0.05, "a sane physics step"}},
      {"scenario.duration_s", {0, 1e300, ""}},  // bounded by its tick count
      {"x_m", {-P, P, "start positions within 1e4 m of W's origin"}},
      {"y_m", {-P, P, "start positions within 1e4 m of W's origin"}},
      {"theta_rad", {-100, 100, "a start heading within 100 rad"}},
      {"separation_m", {0, P, "a slot within 1e4 m"}},
      {"leader.v_mps", {-10, 10, "a leader speed within 10 m/s"}},
      {"leader.w_radps", {-100, 100, "a leader yaw rate within 100 rad/s"}},
      {"leader.s_amplitude_radps",
       {-100, 100, "a leader yaw rate within 100 rad/s"}},
      {"leader.turn_radius_m", {0, P, "a loop within 1e4 m"}},
      {"leader.straight_m", {0, P, "a loop within 1e4 m"}},
      {"leader.nav_tolerance_m", {0, P, "a tolerance within 1e4 m"}},
      {"burger.wheel_radius_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.wheel_separation_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.wheel_width_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.length_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.width_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.height_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.chassis_x_m", {-10, 10, "a robot of at most 10 m"}},
      {"burger.com_height_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.caster_x_m", {-10, 10, "a robot of at most 10 m"}},
      {"burger.caster_radius_m", {0, 10, "a robot of at most 10 m"}},
      {"burger.wheel_mass_kg", {0, 1000, "a robot of at most 1000 kg"}},
      {"burger.mass_kg", {0, 1000, "a robot of at most 1000 kg"}},
      {"burger.max_wheel_radps", {0, 1e4, "wheel speeds within 1e4 rad/s"}},
      {"burger.max_wheel_accel_radps2",
       {0, 1e4, "wheel accelerations within 1e4 rad/s^2"}},
      {"burger.max_wheel_torque_Nm", {0, 1e4, "torques within 1e4 N m"}},
      {"burger.wheel_friction", {0, 1000, "a friction within 1000"}},
      {"burger.caster_friction", {0, 1000, "a friction within 1000"}},
      {"burger.body_friction", {0, 1000, "a friction within 1000"}},
      {"faults.slip_mu", {0, 1000, "a friction within 1000"}},
      {"saturation.max_wheel_radps", {0, 1e4, "wheel speeds within 1e4 rad/s"}},
      {"saturation.wheel_radius_m", {0, 10, "a robot of at most 10 m"}},
      {"saturation.wheel_separation_m", {0, 10, "a robot of at most 10 m"}},
      {"odometry.wheel_radius_m", {0, 10, "a robot of at most 10 m"}},
      {"odometry.wheel_separation_m", {0, 10, "a robot of at most 10 m"}},
      {"laser.mount_x_m", {-10, 10, "a mount within 10 m of the robot"}},
      {"laser.mount_y_m", {-10, 10, "a mount within 10 m of the robot"}},
      {"laser.mount_z_m", {0, 10, "a mount within 10 m of the robot"}},
      {"ode.cfm", {0, 1, "a constraint force mixing of at most 1"}},
      {"ode.contact_cfm", {0, 1, "a constraint force mixing of at most 1"}},
  };
  return b;
}

/// Visits one section's params and checks every number against bounds().
class Checker final : public params::Visitor {
 public:
  Checker(const config::IniDocument& doc, std::string section)
      : doc_(doc),
        section_(std::move(section)),
        lsec_(config::lower(section_)) {}

  void real(const char* key, double& value, const char* unit, const char*,
            params::Range) override {
    check(key, value, unit);
  }
  void integer(const char*, std::int64_t&, const char*, const char*,
               params::Range) override {}  // their ranges are finite already
  void flag(const char*, bool&, const char*) override {}
  void text(const char*, std::string&, const char*) override {}
  void choice(const char*, std::string&, const std::vector<std::string>&,
              const char*) override {}
  void textList(const char*, std::vector<std::string>&, const char*) override {}
  void realList(const char* key, std::vector<double>& value, const char* unit,
                const char*) override {
    for (double v : value)
      if (!(std::fabs(v) <= kMaxPosition_m))
        fail(key, formatReal(v),
             std::string("a list of numbers [") + unit +
                 "] each within [-10000, 10000] (positions within 1e4 m of "
                 "W's origin)");
  }

 private:
  void check(const char* key, double v, const char* unit) const {
    const auto& b = bounds();
    auto it = b.find(lsec_ + "." + key);
    if (it == b.end()) it = b.find(key);
    double lo = -kMaxScenarioMagnitude, hi = kMaxScenarioMagnitude;
    std::string why = "no number beyond 1e6 in a scenario";
    if (it != b.end()) {
      lo = it->second.lo;
      hi = it->second.hi;
      why = it->second.why;
    }
    if (v >= lo && v <= hi) return;
    fail(key, formatReal(v),
         std::string("a number [") + unit + "] in [" + formatReal(lo) + ", " +
             formatReal(hi) + "] (" + why + ")");
  }
  [[noreturn]] void fail(const std::string& key, const std::string& value,
                         const std::string& expected) const {
    throw InputError(doc_.originOf(section_, key), section_, key, value,
                     expected);
  }

  const config::IniDocument& doc_;
  std::string section_, lsec_;
};

/// Rate gains [1/s] of a control law at most the control rate.
class GainChecker final : public params::Visitor {
 public:
  GainChecker(const config::IniDocument& doc, std::string section,
              double control_hz)
      : doc_(doc), section_(std::move(section)), control_(control_hz) {}
  void real(const char* key, double& value, const char* unit, const char*,
            params::Range) override {
    if (std::string(unit) != "1/s" || value <= control_) return;
    throw InputError(
        doc_.originOf(section_, key), section_, key, formatReal(value),
        "at most [scenario] control_rate_hz = " + formatReal(control_) +
            " 1/s (a larger gain overshoots within one control "
            "period)");
  }
  void integer(const char*, std::int64_t&, const char*, const char*,
               params::Range) override {}
  void flag(const char*, bool&, const char*) override {}
  void text(const char*, std::string&, const char*) override {}
  void choice(const char*, std::string&, const std::vector<std::string>&,
              const char*) override {}
  void textList(const char*, std::vector<std::string>&, const char*) override {}
  void realList(const char*, std::vector<double>&, const char*,
                const char*) override {}

 private:
  const config::IniDocument& doc_;
  std::string section_;
  double control_;
};

template <class P>
void checkSection(const config::IniDocument& doc, const std::string& section,
                  P p) {  // a copy: visit() takes references
  Checker c(doc, section);
  p.visit(c);
}

}  // namespace

void checkScenarioSafety(const Scenario& sc, const config::IniDocument& doc) {
  // [scenario] first: the physics step and the control rate the rest is
  // compared with.
  checkSection(doc, "scenario", sc.scenario);
  const auto fail = [&](const std::string& section, const std::string& key,
                        double value, const std::string& expected) {
    throw InputError(doc.originOf(section, key), section, key,
                     formatReal(value), expected);
  };
  // Rates sampled on the control clock: a faster one would only fire once
  // per control tick anyway.
  const double control = sc.scenario.control_rate_hz;
  const std::string at_most =
      "at most [scenario] control_rate_hz = " + formatReal(control) +
      " Hz (it is sampled on the control clock)";
  if (sc.link.rate_hz > control)
    fail("link", "rate_hz", sc.link.rate_hz, at_most);
  if (sc.laser.rate_hz > control)
    fail("laser", "rate_hz", sc.laser.rate_hz, at_most);
  if (sc.metrics.clearance_rate_hz > control)
    fail("metrics", "clearance_rate_hz", sc.metrics.clearance_rate_hz, at_most);
  // Gains: a rate gain [1/s] of a control law above the control rate
  // overshoots the error within one control period.
  for (const auto& law : formation::controllers().entries()) {
    if (law.section.empty()) continue;
    GainChecker g(doc, law.section, control);
    sc.components.at(law.section).clone()->visit(g);
  }
  // Then every number against its bound.
  checkSection(doc, "leader", sc.leader);
  for (const auto& f : sc.followers) checkSection(doc, f.name, f);
  checkSection(doc, "link", sc.link);
  checkSection(doc, "faults", sc.faults);
  for (const std::string& section : sc.components.sections()) {
    Checker c(doc, section);
    sc.components.at(section).clone()->visit(c);
  }
  checkSection(doc, "metrics", sc.metrics);
  checkSection(doc, "burger", sc.burger);
  checkSection(doc, "ode", sc.ode);
  checkSection(doc, "odometry", sc.odometry);
  checkSection(doc, "laser", sc.laser);
}

}  // namespace formsim::sim
