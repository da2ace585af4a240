// formsim sim: the safety checks a loaded scenario must pass.
//
// The per-key ranges of the Params structs say what a value means; these
// say what the simulator, MRPT and ODE can take, so that every accepted
// scenario runs to a finite end. Rejected (InputError naming the origin
// of the value, its section and key, the value and the bound):
//   - [scenario] physics_dt_s outside [1e-5, 0.05] s;
//   - rates sampled on the control clock above [scenario] control_rate_hz:
//     [link] rate_hz, [laser] rate_hz, [metrics] clearance_rate_hz;
//   - start positions (leader, followers) with |x| or |y| > 1e4 m, headings
//     with |theta| > 100 rad, waypoints with |coordinate| > 1e4 m, slot
//     separations > 1e4 m;
//   - leader speeds |v_mps| > 10 m/s, |w_radps| / s_amplitude_radps >
//     100 rad/s, turn_radius_m / straight_m > 1e4 m;
//   - control gains (k1, k2, alpha0) above control_rate_hz (one control
//     period would overshoot the error);
//   - Burger dimensions above 10 m, masses above 1000 kg, torques above
//     1e4 N m, wheel speeds and accelerations above 1e4 rad/s(^2),
//     frictions above 1000; laser mounts more than 10 m off the robot;
//   - [laser] range_min_m not below range_max_m;
//   - any other number (noise, gains, densities, widths, times) of
//     magnitude above 1e6 (duration_s is bounded by its tick count).
#pragma once

namespace formsim::config {
class IniDocument;
}

namespace formsim::sim {

struct Scenario;

/// Largest magnitude of any scenario number without a tighter bound.
inline constexpr double kMaxScenarioMagnitude = 1e6;
/// Bound on start positions and waypoints [m].
inline constexpr double kMaxPosition_m = 1e4;

/// Throws InputError for the first value of `sc` that is in range for its
/// key but unsafe for the simulation (see above). `doc` is the document
/// `sc` was loaded from: errors name where each value came from (the file
/// or --set).
void checkScenarioSafety(const Scenario& sc, const config::IniDocument& doc);

}  // namespace formsim::sim
