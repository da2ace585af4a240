// formsim sensors: the lossy, late leader-state link.
//
// A leader (the formation's leader, or a follower that others follow)
// broadcasts its state (pose, twist, send time) at [link] rate_hz. Each
// receiver hears it through its own LeaderLink, which models, per message:
//
//  - additive Gaussian measurement noise on x, y, theta, v, w;
//  - loss: a scheduled blackout (messages *sent* inside a window
//    start_s <= stamp < start_s + duration_s are lost; those already in
//    flight still arrive), a burst (Gilbert-Elliott two-state channel: in
//    the good state a message enters a burst with burst_probability; in a
//    burst every message is lost and each following message ends it with
//    probability 1 / burst_mean_length, so burst lengths are geometric with
//    that mean and at least one message separates two bursts), and
//    independent drops with drop_probability in the good state;
//  - delay: latency_s + U[0, jitter_s) (uniform: bounded, the simplest
//    law with a given spread). With jitter above the broadcast period
//    messages can overtake each other; receive() hands them out in stamp
//    order and the estimator ignores any older than one it already fused.
//
// A message is delivered at the first receive(t) with t >= its arrival
// time (the first control tick at or after it). Every message that has
// arrived is delivered, in stamp order: fusing all of them uses every
// measurement, the newest is fused last, and one older than a message
// already fused is dropped by the estimator's stamp check.
//
// Randomness comes from two seeded streams: `noise` draws the measurement
// noise (x, y, theta, v, w in that order, nothing for a zero sigma, for
// every message sent, lost or not), `channel` the loss and the jitter (a
// draw only for a knob that is on). So with the loss and delay knobs at
// their defaults (0, empty) the noise is what it was before they existed,
// and turning a loss knob on does not change the noise of the messages
// that still get through. Pure C++, deterministic, no simulator needed.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "formsim/core/params.h"
#include "formsim/core/pose.h"
#include "formsim/core/rng.h"
#include "formsim/formation/estimator.h"

namespace formsim::sensors {

/// One scheduled blackout: messages sent in [start_s, start_s + duration_s)
/// are lost.
struct Blackout {
  double start_s = 0.0;
  double duration_s = 0.0;
};

/// Parses "start_s:duration_s" pairs separated by commas and/or blanks,
/// e.g. "10:2, 30:5" ("" or blanks: none). Throws std::invalid_argument
/// whose what() says what was expected, on a bad pair, a negative start or
/// a non-positive duration.
std::vector<Blackout> parseBlackouts(const std::string& text);

struct LinkParams {
  double rate_hz = 20.0;            ///< broadcast rate [Hz]
  double position_noise_m = 0.0;    ///< std dev added to x and y [m]
  double heading_noise_rad = 0.0;   ///< std dev added to theta [rad]
  double v_noise_mps = 0.0;         ///< std dev added to v [m/s]
  double w_noise_radps = 0.0;       ///< std dev added to w [rad/s]
  double latency_s = 0.0;           ///< fixed delay [s]
  double jitter_s = 0.0;            ///< extra delay U[0, jitter_s) [s]
  double drop_probability = 0.0;    ///< independent loss, good state [-]
  double burst_probability = 0.0;   ///< per message: a burst starts [-]
  double burst_mean_length = 10.0;  ///< mean messages lost per burst [-]
  /// "start_s:duration_s" pairs, see parseBlackouts().
  std::string blackouts;
  /// What a leader broadcasts: its odometry estimate (as on the robots)
  /// or its ground truth.
  std::string state_source = "estimate";
  void visit(params::Visitor& v);
};

/// One broadcast as sent or received: the estimators' own message type
/// (stamp = the send time, the time the state refers to), so what the link
/// delivers goes to the follower as it is.
using LinkMessage = formation::LeaderMeasurement;

/// Why a message was lost (a message lost for several reasons counts once,
/// under the first: blackout, burst, drop).
struct LinkStats {
  std::size_t sent = 0;
  std::size_t delivered = 0;
  std::size_t lost_blackout = 0;
  std::size_t lost_burst = 0;
  std::size_t lost_drop = 0;
  std::size_t bursts = 0;  ///< bursts entered
};

/// One receiver's link from its leader.
class LeaderLink {
 public:
  /// Throws std::invalid_argument on parameters out of range (the scenario
  /// loader has checked them with better messages). `tolerance_s`: a
  /// message arriving up to this much after t still counts as arrived at t
  /// (rounding of tick times).
  LeaderLink(const LinkParams& p, Rng noise, Rng channel,
             double tolerance_s = 1e-9);

  /// The leader sends its true (noise-free) state `m` at m.stamp_s. Stamps
  /// must not decrease from one call to the next.
  void send(const LinkMessage& m);
  /// Appends to `out`, in stamp order, every message arrived by t_s that
  /// was not delivered yet (and their arrival times to `arrivals`, if
  /// given); returns how many.
  std::size_t receive(double t_s, std::vector<LinkMessage>& out,
                      std::vector<double>* arrivals = nullptr);

  const LinkStats& stats() const { return stats_; }
  /// Messages sent, not lost, not yet delivered.
  std::size_t inFlight() const { return queue_.size(); }
  /// Whether the channel is in a burst (the last message was lost to it).
  bool inBurst() const { return bad_; }

 private:
  LinkParams p_;
  std::vector<Blackout> blackouts_;
  Rng noise_, channel_;
  double tolerance_s_;
  double leave_burst_ = 1.0;  ///< 1 / burst_mean_length
  bool bad_ = false;
  double last_stamp_s_ = -1e300;
  struct InFlight {
    LinkMessage msg;
    double arrival_s = 0.0;  ///< when it reaches the receiver [s]
  };
  std::vector<InFlight> queue_;  ///< in flight, in send order
  LinkStats stats_;
};

}  // namespace formsim::sensors
