#include "formsim/sensors/link.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "formsim/core/angles.h"
#include "formsim/core/parse.h"

namespace formsim::sensors {

namespace {

constexpr const char* kBlackoutSyntax =
    "start_s:duration_s pairs separated by commas or blanks, e.g. "
    "'10:2, 30:5', with start >= 0 and duration > 0";

}  // namespace

std::vector<Blackout> parseBlackouts(const std::string& text) {
  std::vector<Blackout> out;
  std::string tok;
  const auto flush = [&] {
    if (tok.empty()) return;
    const auto colon = tok.find(':');
    Blackout b;
    if (colon == std::string::npos ||
        !parseNumber(tok.substr(0, colon), b.start_s) ||
        !parseNumber(tok.substr(colon + 1), b.duration_s) ||
        !(b.start_s >= 0.0) || !(b.duration_s > 0.0))
      throw std::invalid_argument(std::string(kBlackoutSyntax) + " ('" + tok +
                                  "' is not)");
    out.push_back(b);
    tok.clear();
  };
  for (char c : text) {
    if (c == ',' || c == ' ' || c == '\t')
      flush();
    else
      tok += c;
  }
  flush();
  return out;
}

void LinkParams::visit(params::Visitor& v) {
  const auto nn = params::Range::nonNegative();
  v.real("rate_hz", rate_hz, "Hz", "leader-state broadcast rate",
         params::Range::positive());
  v.choice("state_source", state_source,
           {"estimate", "odometry", "ground_truth"},
           "what a leader broadcasts: its estimate of its own pose (its "
           "localization: [localization]), its raw wheel odometry (the "
           "thesis), or its ground truth; the speeds are its wheels' in the "
           "first two");
  v.real("position_noise_m", position_noise_m, "m",
         "std dev of the noise added to the broadcast x and y", nn);
  v.real("heading_noise_rad", heading_noise_rad, "rad",
         "std dev of the noise added to the broadcast heading", nn);
  v.real("v_noise_mps", v_noise_mps, "m/s",
         "std dev of the noise added to the broadcast v", nn);
  v.real("w_noise_radps", w_noise_radps, "rad/s",
         "std dev of the noise added to the broadcast w", nn);
  v.real("latency_s", latency_s, "s",
         "fixed delay from send to arrival (delivered at the first control "
         "tick at or after the arrival)",
         nn);
  v.real("jitter_s", jitter_s, "s",
         "extra delay, uniform in [0, jitter_s); above the broadcast period "
         "messages arrive out of order",
         nn);
  v.real("drop_probability", drop_probability, "-",
         "independent probability that a message is lost",
         params::Range::closed(0.0, 1.0));
  v.real("burst_probability", burst_probability, "-",
         "per message, probability that a burst loss starts "
         "(Gilbert-Elliott)",
         params::Range::closed(0.0, 1.0));
  v.real("burst_mean_length", burst_mean_length, "messages",
         "mean number of messages lost per burst (geometric)",
         params::Range::atLeast(1.0));
  v.text("blackouts", blackouts,
         "scheduled outages, start_s:duration_s pairs, e.g. '10:2, 30:5'; "
         "messages sent inside are lost");
}

LeaderLink::LeaderLink(const LinkParams& p, Rng noise, Rng channel,
                       double tolerance_s)
    : p_(p),
      blackouts_(parseBlackouts(p.blackouts)),
      noise_(noise),
      channel_(channel),
      tolerance_s_(tolerance_s) {
  const auto check = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("link: ") + what);
  };
  check(p.latency_s >= 0.0 && std::isfinite(p.latency_s), "latency_s >= 0");
  check(p.jitter_s >= 0.0 && std::isfinite(p.jitter_s), "jitter_s >= 0");
  check(p.drop_probability >= 0.0 && p.drop_probability <= 1.0,
        "drop_probability in [0, 1]");
  check(p.burst_probability >= 0.0 && p.burst_probability <= 1.0,
        "burst_probability in [0, 1]");
  check(p.burst_mean_length >= 1.0 && std::isfinite(p.burst_mean_length),
        "burst_mean_length >= 1");
  for (double s : {p.position_noise_m, p.heading_noise_rad, p.v_noise_mps,
                   p.w_noise_radps})
    check(s >= 0.0 && std::isfinite(s), "noise std devs >= 0");
  leave_burst_ = 1.0 / p.burst_mean_length;
}

void LeaderLink::send(const LinkMessage& m) {
  if (m.stamp_s < last_stamp_s_)
    throw std::invalid_argument("link: send() stamps must not decrease");
  last_stamp_s_ = m.stamp_s;
  ++stats_.sent;
  // Noise first, for every message, in the order the pre-link simulator
  // drew it (x, y, theta, v, w).
  InFlight z{m, 0.0};
  const formation::LeaderState& x = m.state;
  z.msg.state.pose.x = noise_.normal(x.pose.x, p_.position_noise_m);
  z.msg.state.pose.y = noise_.normal(x.pose.y, p_.position_noise_m);
  z.msg.state.pose.theta =
      wrapToPi(noise_.normal(x.pose.theta, p_.heading_noise_rad));
  z.msg.state.twist.v = noise_.normal(x.twist.v, p_.v_noise_mps);
  z.msg.state.twist.w = noise_.normal(x.twist.w, p_.w_noise_radps);

  // Channel draws, each only when its knob is on, whatever the outcome of
  // the others (so that one knob does not shift another's numbers).
  if (p_.burst_probability > 0.0) {
    const double u = channel_.uniform();
    if (bad_) {
      if (u < leave_burst_) bad_ = false;
    } else if (u < p_.burst_probability) {
      bad_ = true;
      ++stats_.bursts;
    }
  }
  const bool dropped =
      p_.drop_probability > 0.0 && channel_.bernoulli(p_.drop_probability);
  const double jitter =
      p_.jitter_s > 0.0 ? channel_.uniform(0.0, p_.jitter_s) : 0.0;

  bool blackout = false;
  for (const Blackout& b : blackouts_)
    blackout = blackout ||
               (m.stamp_s >= b.start_s && m.stamp_s < b.start_s + b.duration_s);
  if (blackout) {
    ++stats_.lost_blackout;
  } else if (bad_) {
    ++stats_.lost_burst;
  } else if (dropped) {
    ++stats_.lost_drop;
  } else {
    z.arrival_s = m.stamp_s + p_.latency_s + jitter;
    queue_.push_back(z);
  }
}

std::size_t LeaderLink::receive(double t_s, std::vector<LinkMessage>& out,
                                std::vector<double>* arrivals) {
  // The queue is in send (= stamp) order; the arrived ones keep it.
  std::size_t n = 0, kept = 0;
  for (std::size_t i = 0; i < queue_.size(); ++i) {
    if (queue_[i].arrival_s <= t_s + tolerance_s_) {
      out.push_back(queue_[i].msg);
      if (arrivals) arrivals->push_back(queue_[i].arrival_s);
      ++n;
    } else {
      queue_[kept++] = queue_[i];
    }
  }
  queue_.resize(kept);
  stats_.delivered += n;
  return n;
}

}  // namespace formsim::sensors
