// The leader link (libs/sensors/link.h) on its own, without the simulator:
// delivery times, loss statistics, bursts, blackouts, jitter, determinism,
// the noise stream and bad input; and the estimators across long gaps.
//
// Statistical checks use many messages and a 4-sigma tolerance from the
// exact distribution (binomial, geometric, uniform): on these fixed seeds
// they pass deterministically, and a real bias of a fraction of the
// tolerance would still show.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/core/rng.h"
#include "formsim/core/unicycle.h"
#include "formsim/formation/estimator.h"
#include "formsim/formation/registry.h"
#include "formsim/sensors/link.h"

using namespace formsim;
using sensors::LeaderLink;
using sensors::LinkMessage;
using sensors::LinkParams;

namespace {

constexpr double kRate = 100.0;  // control ticks [Hz]

double tickTime(std::size_t k) { return static_cast<double>(k) / kRate; }

LeaderLink makeLink(const LinkParams& p, std::uint64_t seed = 1) {
  return LeaderLink(p, Rng::stream(seed, "link/f"),
                    Rng::stream(seed, "link/f/channel"), 1e-9 / kRate);
}

/// A leader state that changes with the stamp, so that messages can be
/// told apart.
LinkMessage stateAt(double t) {
  LinkMessage m;
  m.stamp_s = t;
  m.state.pose = {0.1 * t, -0.05 * t, wrapToPi(0.3 * t)};
  m.state.twist = {0.1, 0.3};
  return m;
}

struct Delivery {
  double stamp_s, tick_s, arrival_s;
  formation::LeaderState msg;
};

/// Runs the link as the simulator does: at control rate kRate, a broadcast
/// every `every` ticks (20 Hz: 5), receive at every tick, for n_ticks.
std::vector<Delivery> drive(LeaderLink& link, std::size_t n_ticks,
                            std::size_t every = 5) {
  std::vector<Delivery> out;
  std::vector<LinkMessage> inbox;
  std::vector<double> arrivals;
  for (std::size_t k = 0; k < n_ticks; ++k) {
    const double t = tickTime(k);
    if (k % every == 0) link.send(stateAt(t));
    inbox.clear();
    arrivals.clear();
    link.receive(t, inbox, &arrivals);
    for (std::size_t i = 0; i < inbox.size(); ++i)
      out.push_back({inbox[i].stamp_s, t, arrivals[i], inbox[i].state});
  }
  return out;
}

}  // namespace

// --------------------------------------------------------------- delay ----

TEST(Link, DefaultsDeliverEveryMessageAtItsOwnTickUnchanged) {
  LeaderLink link = makeLink({});
  const auto d = drive(link, 1000);
  ASSERT_EQ(d.size(), 200u);
  for (const auto& x : d) {
    EXPECT_EQ(x.tick_s, x.stamp_s);
    const LinkMessage truth = stateAt(x.stamp_s);
    EXPECT_EQ(x.msg.pose.x, truth.state.pose.x);
    EXPECT_EQ(x.msg.pose.theta, truth.state.pose.theta);
    EXPECT_EQ(x.msg.twist.w, truth.state.twist.w);
  }
  EXPECT_EQ(link.stats().sent, 200u);
  EXPECT_EQ(link.stats().delivered, 200u);
  EXPECT_EQ(link.inFlight(), 0u);
}

TEST(Link, LatencyDeliversAtTheFirstTickAtOrAfterArrival) {
  // 150 ms is 15 ticks exactly; 123 ms arrives between ticks and waits for
  // the 13th.
  for (const auto& [latency, ticks] : std::vector<std::pair<double, int>>{
           {0.15, 15}, {0.123, 13}, {0.05, 5}}) {
    LinkParams p;
    p.latency_s = latency;
    LeaderLink link = makeLink(p);
    const auto d = drive(link, 2000);
    // Broadcast j (tick 5 j) is delivered at tick 5 j + ticks if that is
    // within the 2000 ticks run; the last ones are still in flight.
    const auto expected = static_cast<std::size_t>((1999 - ticks) / 5 + 1);
    ASSERT_EQ(d.size(), expected) << latency;
    EXPECT_EQ(link.inFlight(), 400u - expected);
    for (const auto& x : d) {
      EXPECT_NEAR(x.arrival_s, x.stamp_s + latency, 1e-12);
      EXPECT_NEAR(x.tick_s - x.stamp_s, ticks / kRate, 1e-9) << latency;
    }
  }
}

TEST(Link, JitterStaysInItsBoundsIsUniformAndReorders) {
  // latency 50 ms + U[0, 200 ms): the spread is four broadcast periods, so
  // messages overtake each other; each receive() still hands out its batch
  // in stamp order.
  LinkParams p;
  p.latency_s = 0.05;
  p.jitter_s = 0.2;
  LeaderLink link = makeLink(p);
  const auto d = drive(link, 200000);
  ASSERT_GT(d.size(), 39000u);
  double sum = 0.0;
  std::size_t below_quarter = 0, reordered = 0;
  double max_stamp = -1.0;
  std::map<double, std::vector<double>> batches;  // tick -> stamps
  for (const auto& x : d) {
    const double delay = x.arrival_s - x.stamp_s;
    ASSERT_GE(delay, 0.05 - 1e-12);
    ASSERT_LT(delay, 0.25 + 1e-12);
    ASSERT_GE(x.tick_s + 1e-9, x.arrival_s);
    ASSERT_LT(x.tick_s, x.arrival_s + 1.0 / kRate);  // the first tick after
    sum += delay - 0.05;
    if (delay - 0.05 < 0.05) ++below_quarter;
    if (x.stamp_s < max_stamp) ++reordered;
    max_stamp = std::max(max_stamp, x.stamp_s);
    batches[x.tick_s].push_back(x.stamp_s);
  }
  const double n = static_cast<double>(d.size());
  // U[0, 0.2): mean 0.1, sd 0.2 / sqrt(12); a quarter below 0.05.
  EXPECT_NEAR(sum / n, 0.1, 4.0 * 0.2 / std::sqrt(12.0 * n));
  EXPECT_NEAR(below_quarter / n, 0.25, 4.0 * std::sqrt(0.25 * 0.75 / n));
  EXPECT_GT(reordered, d.size() / 10);
  for (const auto& [tick, stamps] : batches)
    EXPECT_TRUE(std::is_sorted(stamps.begin(), stamps.end())) << tick;
}

// ---------------------------------------------------------------- loss ----

TEST(Link, DropRateIsBinomial) {
  for (double q : {0.05, 0.3, 0.5, 0.9}) {
    LinkParams p;
    p.drop_probability = q;
    LeaderLink link = makeLink(p, 11);
    const std::size_t n = 100000;
    std::vector<LinkMessage> inbox;
    std::size_t got = 0;
    for (std::size_t k = 0; k < n; ++k) {
      link.send(stateAt(0.05 * k));
      got += link.receive(0.05 * k, inbox);
    }
    const double lost = static_cast<double>(link.stats().lost_drop);
    EXPECT_NEAR(lost, q * n, 4.0 * std::sqrt(n * q * (1.0 - q))) << q;
    EXPECT_EQ(link.stats().lost_drop + got, n);
    EXPECT_EQ(link.stats().delivered, got);
  }
  LinkParams all;
  all.drop_probability = 1.0;
  LeaderLink link = makeLink(all);
  EXPECT_TRUE(drive(link, 1000).empty());
}

TEST(Link, BurstLengthsAreGeometricWithTheConfiguredMean) {
  for (const double mean : {1.0, 5.0, 20.0}) {
    LinkParams p;
    p.burst_probability = 0.02;
    p.burst_mean_length = mean;
    LeaderLink link = makeLink(p, 5);
    const std::size_t n = 1000000;
    std::vector<std::size_t> runs;
    std::size_t run = 0;
    std::vector<LinkMessage> inbox;
    for (std::size_t k = 0; k < n; ++k) {
      link.send(stateAt(0.05 * k));
      inbox.clear();
      const bool lost = link.receive(0.05 * k, inbox) == 0;
      if (lost) {
        ++run;
      } else if (run > 0) {
        runs.push_back(run);
        run = 0;
      }
    }
    ASSERT_GT(runs.size(), 1000u);
    double sum = 0.0, sum_sq = 0.0;
    for (std::size_t r : runs) {
      sum += static_cast<double>(r);
      sum_sq += static_cast<double>(r * r);
    }
    const double m = sum / runs.size();
    // Geometric on {1, 2, ...} with mean L: variance L (L - 1).
    const double se = std::sqrt(mean * (mean - 1.0) / runs.size());
    EXPECT_NEAR(m, mean, 4.0 * se + 1e-12) << mean;
    if (mean == 1.0) {
      EXPECT_EQ(sum_sq, sum);  // every burst exactly one
    }
    // Each loss run is one burst (bursts never touch), and every loss is
    // a burst loss here.
    EXPECT_EQ(runs.size() + (run > 0), link.stats().bursts);
    EXPECT_EQ(link.stats().lost_burst, static_cast<std::size_t>(sum) + run);
    // Stationary loss fraction p / (p + 1/L).
    const double pi_bad = 0.02 / (0.02 + 1.0 / mean);
    EXPECT_NEAR(link.stats().lost_burst / double(n), pi_bad,
                0.1 * pi_bad);  // runs are correlated: a loose 10 %
  }
}

TEST(Link, BlackoutLosesWhatIsSentInsideAndNothingElse) {
  LinkParams p;
  p.blackouts = "1:0.5, 3:1";
  p.latency_s = 0.2;
  LeaderLink link = makeLink(p);
  const auto d = drive(link, 600);  // 6 s, 120 messages
  std::vector<double> stamps;
  for (const auto& x : d) stamps.push_back(x.stamp_s);
  for (std::size_t j = 0; j < 116; ++j) {  // the last 4 are in flight
    const double s = 0.05 * j;
    const bool inside = (s >= 1.0 - 1e-9 && s < 1.5 - 1e-9) ||
                        (s >= 3.0 - 1e-9 && s < 4.0 - 1e-9);
    const bool got = std::any_of(stamps.begin(), stamps.end(), [&](double x) {
      return std::abs(x - s) < 1e-9;
    });
    EXPECT_EQ(got, !inside) << "stamp " << s;
  }
  EXPECT_EQ(link.stats().lost_blackout, 10u + 20u);
  // Sent at 0.95 s, before the first window, it arrives at 1.15 s, inside
  // it, and is delivered.
  EXPECT_TRUE(std::any_of(d.begin(), d.end(), [](const Delivery& x) {
    return std::abs(x.stamp_s - 0.95) < 1e-9 &&
           std::abs(x.tick_s - 1.15) < 1e-9;
  }));
}

TEST(Link, BlackoutSyntax) {
  using sensors::parseBlackouts;
  EXPECT_TRUE(parseBlackouts("").empty());
  EXPECT_TRUE(parseBlackouts("  , ").empty());
  const auto b = parseBlackouts("10:2, 30:5 45.5:0.25");
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b[0].start_s, 10.0);
  EXPECT_EQ(b[0].duration_s, 2.0);
  EXPECT_EQ(b[1].start_s, 30.0);
  EXPECT_EQ(b[2].duration_s, 0.25);
  for (const char* bad : {"10", "10:", ":2", "a:2", "10:b", "-1:2", "1:0",
                          "1:-2", "1:2:3", "1:inf", "nan:1", "10;2"}) {
    try {
      parseBlackouts(bad);
      ADD_FAILURE() << "'" << bad << "' should be rejected";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("start_s:duration_s"),
                std::string::npos);
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << bad;
    }
  }
}

TEST(Link, BadParametersAndDecreasingStampsThrow) {
  const auto bad = [](auto set) {
    LinkParams p;
    set(p);
    EXPECT_THROW(makeLink(p), std::invalid_argument);
  };
  bad([](LinkParams& p) { p.drop_probability = 1.5; });
  bad([](LinkParams& p) { p.drop_probability = -0.1; });
  bad([](LinkParams& p) { p.burst_probability = 2.0; });
  bad([](LinkParams& p) { p.burst_mean_length = 0.5; });
  bad([](LinkParams& p) { p.latency_s = -0.1; });
  bad([](LinkParams& p) { p.jitter_s = std::nan(""); });
  bad([](LinkParams& p) { p.position_noise_m = -1.0; });
  bad([](LinkParams& p) { p.blackouts = "3"; });
  LeaderLink link = makeLink({});
  link.send(stateAt(1.0));
  EXPECT_THROW(link.send(stateAt(0.5)), std::invalid_argument);
}

// -------------------------------------------------- noise, determinism ----

TEST(Link, NoiseKeepsThePreLinkStreamAndDraws) {
  // Before the link model the simulator drew x, y, theta, v, w from
  // Rng::stream(seed, "link/<follower>") for every broadcast; the link
  // draws the same numbers, so old outputs are reproduced.
  LinkParams p;
  p.position_noise_m = 0.05;
  p.heading_noise_rad = 0.02;
  p.v_noise_mps = 0.01;
  p.w_noise_radps = 0.03;
  LeaderLink link = makeLink(p, 42);
  Rng old = Rng::stream(42, "link/f");
  const auto d = drive(link, 500);
  ASSERT_EQ(d.size(), 100u);
  for (const auto& x : d) {
    const LinkMessage t = stateAt(x.stamp_s);
    EXPECT_EQ(x.msg.pose.x, old.normal(t.state.pose.x, 0.05));
    EXPECT_EQ(x.msg.pose.y, old.normal(t.state.pose.y, 0.05));
    EXPECT_EQ(x.msg.pose.theta, wrapToPi(old.normal(t.state.pose.theta, 0.02)));
    EXPECT_EQ(x.msg.twist.v, old.normal(t.state.twist.v, 0.01));
    EXPECT_EQ(x.msg.twist.w, old.normal(t.state.twist.w, 0.03));
  }
}

TEST(Link, NoiseHasTheConfiguredSpread) {
  LinkParams p;
  p.position_noise_m = 0.05;
  LeaderLink link = makeLink(p, 3);
  const auto d = drive(link, 100000);
  double sum = 0.0, sum_sq = 0.0;
  for (const auto& x : d) {
    const double e = x.msg.pose.x - stateAt(x.stamp_s).state.pose.x;
    sum += e;
    sum_sq += e * e;
    EXPECT_EQ(x.msg.twist.v, 0.1);  // no noise asked for on v
  }
  const double n = static_cast<double>(d.size());
  EXPECT_NEAR(sum / n, 0.0, 4.0 * 0.05 / std::sqrt(n));
  // Sample sd: relative standard error 1 / sqrt(2 n).
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.05, 4.0 * 0.05 / std::sqrt(2.0 * n));
}

TEST(Link, SameSeedSameDeliveriesOtherSeedOtherLosses) {
  LinkParams p;
  p.position_noise_m = 0.05;
  p.latency_s = 0.02;
  p.jitter_s = 0.1;
  p.drop_probability = 0.2;
  p.burst_probability = 0.05;
  p.burst_mean_length = 4.0;
  p.blackouts = "2:1";
  const auto run = [&](std::uint64_t seed) {
    LeaderLink link = makeLink(p, seed);
    return drive(link, 3000);
  };
  const auto a = run(9), b = run(9), c = run(10);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].stamp_s, b[i].stamp_s);
    EXPECT_EQ(a[i].tick_s, b[i].tick_s);
    EXPECT_EQ(a[i].msg.pose.x, b[i].msg.pose.x);
  }
  bool differ = a.size() != c.size();
  for (std::size_t i = 0; !differ && i < a.size(); ++i)
    differ = a[i].stamp_s != c[i].stamp_s || a[i].tick_s != c[i].tick_s;
  EXPECT_TRUE(differ);
}

TEST(Link, LossDoesNotChangeTheNoiseOfWhatGetsThrough) {
  // Common random numbers: the noise stream is drawn for every message
  // sent, so a run with drops sees the same noisy states, minus the lost
  // ones. Paired comparisons across loss levels rest on it.
  LinkParams p;
  p.position_noise_m = 0.05;
  LeaderLink clean = makeLink(p, 4);
  p.drop_probability = 0.5;
  p.jitter_s = 0.03;
  LeaderLink lossy = makeLink(p, 4);
  std::map<double, double> x_clean;
  for (const auto& x : drive(clean, 4000)) x_clean[x.stamp_s] = x.msg.pose.x;
  const auto d = drive(lossy, 4000);
  ASSERT_GT(d.size(), 300u);
  ASSERT_LT(d.size(), 500u);
  for (const auto& x : d) EXPECT_EQ(x.msg.pose.x, x_clean.at(x.stamp_s));
}

// ------------------------------------------ estimators through the gaps ----

namespace {

formation::LeaderMeasurement measure(const formation::LeaderState& s,
                                     double t) {
  formation::LeaderMeasurement z;
  z.stamp_s = t;
  z.state = s;
  return z;
}

bool finite(const formation::LeaderState& s) {
  return std::isfinite(s.pose.x) && std::isfinite(s.pose.y) &&
         std::isfinite(s.pose.theta) && std::isfinite(s.twist.v) &&
         std::isfinite(s.twist.w);
}

}  // namespace

TEST(EstimatorGaps, PredictThroughLongGapsAndRecover) {
  // The leader on a circle (0.12 m/s, 0.05 rad/s), broadcasting at 20 Hz,
  // silent from 5 s to 65 s (a one-minute gap: 3 full turns of heading).
  // Through the gap the model-based filters follow the unicycle exactly
  // (the leader's twist is constant); raw holds its last message. After it
  // all are back on the truth within a second.
  const formation::LeaderState s0{{0.0, 0.0, 0.0}, {0.12, 0.05}};
  for (const char* name : {"svsf", "ekf", "raw"}) {
    auto est = formation::estimators().make(name, formation::ParamBook{});
    for (int k = 0; k <= 7000; ++k) {
      const double t = k / 100.0;
      const auto truth = formation::predictUnicycle(s0, t);
      const bool gap = t > 5.0 && t < 65.0;
      if (k % 5 == 0 && !gap) {
        const auto z = measure(truth, t);
        est->step(t, &z);
      } else {
        est->step(t, nullptr);
      }
      ASSERT_TRUE(finite(est->state())) << name << " t=" << t;
      const auto d = formation::innovation(est->state(), truth);
      const double pos = std::hypot(d[0], d[1]);
      if (std::string(name) != "raw" && gap) {
        ASSERT_LT(pos, 1e-9) << name << " t=" << t;
      }
      // Raw holds each message for up to 45 ms: 5.4 mm at 0.12 m/s.
      const double tol = std::string(name) == "raw" ? 6e-3 : 1e-3;
      if (t >= 66.0) {
        ASSERT_LT(pos, tol) << name << " t=" << t;
        ASSERT_LT(std::abs(d[2]), tol) << name << " t=" << t;
      }
    }
  }
}

TEST(EstimatorGaps, HugeGapsAndCorruptMessagesStayFinite) {
  // A day of silence, spinning at 2.84 rad/s: angles wrap, the EKF's
  // covariance grows large but finite, and the next message puts every
  // estimator back on it. A NaN or infinite message is ignored.
  const formation::LeaderState s0{{1.0, 2.0, 3.0}, {0.22, 2.84}};
  for (const char* name : {"svsf", "ekf", "raw"}) {
    auto est = formation::estimators().make(name, formation::ParamBook{});
    auto z = measure(s0, 0.0);
    est->step(0.0, &z);
    est->step(86400.0, nullptr);
    ASSERT_TRUE(finite(est->state())) << name;
    EXPECT_LE(std::abs(est->state().pose.theta), kPi) << name;
    formation::LeaderMeasurement bad = measure(s0, 86400.5);
    bad.state.pose.x = std::numeric_limits<double>::quiet_NaN();
    est->step(86400.5, &bad);
    ASSERT_TRUE(finite(est->state())) << name;
    bad = measure(s0, 86400.6);
    bad.state.twist.w = std::numeric_limits<double>::infinity();
    est->step(86400.6, &bad);
    ASSERT_TRUE(finite(est->state())) << name;
    const formation::LeaderState back{{5.0, -3.0, -1.0}, {0.1, 0.0}};
    for (int k = 1; k <= 40; ++k) {
      const double t = 86401.0 + 0.05 * k;
      const auto zk = measure(formation::predictUnicycle(back, 0.05 * k), t);
      est->step(t, &zk);
      ASSERT_TRUE(finite(est->state())) << name;
    }
    const auto d = formation::innovation(est->state(),
                                         formation::predictUnicycle(back, 2.0));
    EXPECT_LT(std::hypot(d[0], d[1]), 1e-3) << name;
  }
}
