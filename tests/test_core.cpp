// libs/core: angle wrapping, seeded random streams, exact unicycle
// integration and pose composition.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "formsim/core/angles.h"
#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/core/params.h"
#include "formsim/core/parse.h"
#include "formsim/core/pose.h"
#include "formsim/core/rng.h"
#include "formsim/core/schedule.h"
#include "formsim/core/unicycle.h"

namespace formsim {
namespace {

// ------------------------------------------------------------ wrapToPi ----

TEST(WrapToPi, IdentityInsideTheRange) {
  // Values already in (-pi, pi] take the fast path and must come back
  // bit-identical (EXPECT_EQ, no tolerance).
  const std::vector<double> inside{0.0,  1e-300, -1e-300,
                                   1.0,  -1.0,   3.0,
                                   -3.0, kPi,    std::nextafter(-kPi, 0.0)};
  for (double a : inside) EXPECT_EQ(wrapToPi(a), a) << a;
}

TEST(WrapToPi, BoundariesMapIntoHalfOpenRange) {
  // The range is (-pi, pi]: -pi itself, and every odd multiple of pi, must
  // land on +pi. Odd multiples k*pi are not exact in binary, so for k != +-1
  // the result is within a few ulps of +pi or just above -pi; we demand it is
  // within 1e-12 of +pi *or* strictly above -pi and within 1e-12 of it.
  EXPECT_EQ(wrapToPi(-kPi), kPi);
  EXPECT_EQ(wrapToPi(kPi), kPi);
  for (int k : {3, 5, -3, -5, 101, -101}) {
    const double w = wrapToPi(k * kPi);
    EXPECT_GT(w, -kPi) << k;
    EXPECT_LE(w, kPi) << k;
    EXPECT_LT(std::min(std::abs(w - kPi), std::abs(w + kPi)), 1e-12) << k;
  }
  // 2 pi + pi is rounded once inside wrapToPi: a few ulps of pi.
  EXPECT_NEAR(wrapToPi(kTwoPi), 0.0, 1e-15);
  EXPECT_NEAR(wrapToPi(-kTwoPi), 0.0, 1e-15);
}

TEST(WrapToPi, RangeAndPeriodicityOnRandomAngles) {
  Rng rng(12345);
  for (int i = 0; i < 100000; ++i) {
    // Mix of small and large magnitudes, up to 1e6 rad.
    const double scale = (i % 3 == 0) ? 10.0 : (i % 3 == 1) ? 1e3 : 1e6;
    const double a = rng.uniform(-scale, scale);
    const double w = wrapToPi(a);
    ASSERT_GT(w, -kPi) << a;
    ASSERT_LE(w, kPi) << a;
    // a - w must be an integer multiple of 2 pi. fmod is exact, but a + pi
    // is rounded once: the residue is a few ulps of |a| (<= 1e6 * 2.2e-16
    // = 2.2e-10 rad), i.e. < 1e-9 turns after division by 2 pi.
    const double turns = (a - w) / kTwoPi;
    ASSERT_NEAR(turns, std::round(turns), 1e-9) << a;
  }
}

TEST(WrapToPi, IdempotentAndOddExceptAtPi) {
  Rng rng(7);
  for (int i = 0; i < 10000; ++i) {
    const double a = rng.uniform(-100.0, 100.0);
    const double w = wrapToPi(a);
    EXPECT_EQ(wrapToPi(w), w);  // idempotent: w is inside, fast path
    // wrap(-a) == -wrap(a) away from the +-pi seam; 1e-12 covers the
    // rounding of a + pi for |a| <= 100.
    if (std::abs(std::abs(w) - kPi) > 1e-9) {
      EXPECT_NEAR(wrapToPi(-a), -w, 1e-12) << a;
    }
  }
}

TEST(Angles, DegreeConversionsRoundTrip) {
  EXPECT_DOUBLE_EQ(deg2rad(180.0), kPi);
  EXPECT_DOUBLE_EQ(rad2deg(kPi / 2.0), 90.0);
  EXPECT_DOUBLE_EQ(rad2deg(deg2rad(37.5)), 37.5);
}

// ----------------------------------------------------------------- Rng ----

TEST(Rng, HashNameMatchesFnv1aTestVectors) {
  // Published FNV-1a 64-bit test vectors (offset basis, "a", "foobar").
  EXPECT_EQ(hashName(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(hashName("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(hashName("foobar"), 0x85944171f73967e8ULL);
}

TEST(Rng, GoldenSequenceIsPlatformIndependent) {
  // xoshiro256** seeded through splitmix64, values computed by an independent
  // Python implementation of the two published algorithms. If this fails,
  // every recorded run changes: "same seed, same bytes out" is broken.
  Rng r(42);
  EXPECT_EQ(r.nextU64(), 0x15780b2e0c2ec716ULL);
  EXPECT_EQ(r.nextU64(), 0x6104d9866d113a7eULL);
  EXPECT_EQ(r.nextU64(), 0xae17533239e499a1ULL);
  // Rng::stream(seed, name) seeds with splitmix64(seed ^ fnv1a(name)).
  Rng s = Rng::stream(7, "link/follower1");
  EXPECT_EQ(s.nextU64(), 0x8961fc209206dbd4ULL);
  EXPECT_EQ(s.nextU64(), 0xfeeab3ec3007333aULL);
}

TEST(Rng, SameSeedSameSequence) {
  Rng a(2024), b(2024);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.nextU64(), b.nextU64()) << i;
  Rng c = Rng::stream(5, "sensor/laser"), d = Rng::stream(5, "sensor/laser");
  for (int i = 0; i < 1000; ++i) {
    // Exact equality: determinism means the same bits, normal() included.
    ASSERT_EQ(c.normal(), d.normal()) << i;
    ASSERT_EQ(c.uniform(), d.uniform()) << i;
  }
}

TEST(Rng, DifferentSeedsAndStreamNamesDiffer) {
  const auto firstValues = [](Rng r) {
    std::vector<std::uint64_t> v;
    for (int i = 0; i < 8; ++i) v.push_back(r.nextU64());
    return v;
  };
  const auto base = firstValues(Rng::stream(1, "link/follower1"));
  EXPECT_NE(base, firstValues(Rng::stream(1, "link/follower2")));
  EXPECT_NE(base, firstValues(Rng::stream(2, "link/follower1")));
  EXPECT_NE(base, firstValues(Rng(1)));
  EXPECT_NE(firstValues(Rng(1)), firstValues(Rng(2)));
  // Independent streams should not even share values at the same position:
  // 8 equal 64-bit draws by chance has probability ~8 * 2^-64.
  const auto other = firstValues(Rng::stream(1, "link/follower2"));
  for (std::size_t i = 0; i < base.size(); ++i) EXPECT_NE(base[i], other[i]);
}

TEST(Rng, UniformMomentsAndRange) {
  Rng r(99);
  const int n = 1000000;
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum_sq += u * u;
  }
  const double mean = sum / n, var = sum_sq / n - mean * mean;
  // U(0,1): mean 1/2, sd 1/sqrt(12); var 1/12, sd of the sample variance
  // sqrt((1/80 - 1/144) / n). 4-sigma tolerances.
  EXPECT_NEAR(mean, 0.5, 4.0 * std::sqrt(1.0 / 12.0 / n));
  EXPECT_NEAR(var, 1.0 / 12.0, 4.0 * std::sqrt((1.0 / 80 - 1.0 / 144) / n));
  Rng q(3);
  for (int i = 0; i < 1000; ++i) {
    const double u = q.uniform(-2.0, 5.0);
    ASSERT_GE(u, -2.0);
    ASSERT_LT(u, 5.0);
  }
}

TEST(Rng, NormalMomentsWithinFourSigma) {
  Rng r = Rng::stream(31337, "test/normal");
  const int n = 1000000;
  double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;
  int within_1sd = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    s1 += x;
    s2 += x * x;
    s3 += x * x * x;
    s4 += x * x * x * x;
    within_1sd += std::abs(x) < 1.0;
  }
  const double mean = s1 / n, var = s2 / n - mean * mean;
  // Standard errors for N(0,1): mean 1/sqrt(n), variance sqrt(2/n), third
  // moment sqrt(15/n), fourth moment sqrt(96/n); tolerance 4 standard
  // errors each (a false alarm rate of ~6e-5 per check).
  EXPECT_NEAR(mean, 0.0, 4.0 / std::sqrt(n));
  EXPECT_NEAR(var, 1.0, 4.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s3 / n, 0.0, 4.0 * std::sqrt(15.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, 4.0 * std::sqrt(96.0 / n));
  // P(|x| < 1) = 0.682689..., binomial sd sqrt(p (1-p) / n).
  const double p = 0.6826894921370859;
  EXPECT_NEAR(static_cast<double>(within_1sd) / n, p,
              4.0 * std::sqrt(p * (1 - p) / n));
}

TEST(Rng, NormalWithMeanAndSigma) {
  Rng r(5);
  const int n = 200000;
  double s1 = 0.0, s2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal(3.0, 0.5);
    s1 += x;
    s2 += x * x;
  }
  const double mean = s1 / n, sd = std::sqrt(s2 / n - mean * mean);
  // 4 standard errors: sigma/sqrt(n) for the mean, sigma/sqrt(2n) for sd.
  EXPECT_NEAR(mean, 3.0, 4.0 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.5, 4.0 * 0.5 / std::sqrt(2.0 * n));

  // sigma == 0 returns the mean and consumes nothing from the stream.
  Rng a(77), b(77);
  EXPECT_EQ(a.normal(1.25, 0.0), 1.25);
  EXPECT_EQ(a.nextU64(), b.nextU64());
}

TEST(Rng, BernoulliFrequency) {
  Rng r(11);
  const int n = 200000;
  int hits = 0;
  for (int i = 0; i < n; ++i) hits += r.bernoulli(0.3);
  EXPECT_NEAR(static_cast<double>(hits) / n, 0.3,
              4.0 * std::sqrt(0.3 * 0.7 / n));  // 4-sigma binomial
}

// ------------------------------------------------------ unicycle / arc ----

/// Forward-Euler reference with n substeps. Heading is integrated exactly by
/// Euler (it is linear in t), so the only error is the left Riemann sum of
/// v (cos th, sin th): |error| <= v |w| T h / 2 with h = T / n.
Pose2 eulerReference(Pose2 X, const Twist2& u, double T, int n) {
  const double h = T / n;
  double th = X.theta;  // unwrapped
  for (int i = 0; i < n; ++i) {
    X.x += h * u.v * std::cos(th);
    X.y += h * u.v * std::sin(th);
    th += h * u.w;
  }
  X.theta = wrapToPi(th);
  return X;
}

void expectPoseNear(const Pose2& a, const Pose2& b, double tol_xy,
                    double tol_th) {
  EXPECT_NEAR(a.x, b.x, tol_xy);
  EXPECT_NEAR(a.y, b.y, tol_xy);
  EXPECT_NEAR(wrapToPi(a.theta - b.theta), 0.0, tol_th);
}

// Tolerance: the Euler bound v |w| T^2 / (2 n), plus 1e-9 m for the
// accumulated rounding of 1e5 additions (~1e5 * 2.2e-16 * |x| ~ 1e-10 m).
double eulerTol(const Twist2& u, double T, int n) {
  return std::abs(u.v * u.w) * T * T / (2.0 * n) + 1e-9;
}

TEST(IntegrateUnicycle, StraightLineMatchesEuler) {
  const Pose2 X0{1.0, -2.0, 0.7};
  const Twist2 u{0.8, 0.0};
  const double T = 2.5;
  const Pose2 exact = integrateUnicycle(X0, u, T);
  expectPoseNear(exact, eulerReference(X0, u, T, 100000), eulerTol(u, T, 1),
                 1e-12);
  // Closed form for a straight line: 2 m along the heading.
  EXPECT_NEAR(exact.x, 1.0 + 2.0 * std::cos(0.7), 1e-12);
  EXPECT_NEAR(exact.y, -2.0 + 2.0 * std::sin(0.7), 1e-12);
  EXPECT_EQ(exact.theta, 0.7);
}

TEST(IntegrateUnicycle, PureSpinStaysInPlace) {
  const Pose2 X0{0.3, 0.4, -2.0};
  const Twist2 u{0.0, 2.84};
  const double T = 3.0;
  const Pose2 exact = integrateUnicycle(X0, u, T);
  // v = 0: no translation at all (exactly, r = 0), heading wraps.
  EXPECT_EQ(exact.x, 0.3);
  EXPECT_EQ(exact.y, 0.4);
  EXPECT_NEAR(exact.theta, wrapToPi(-2.0 + 2.84 * 3.0), 1e-12);
  expectPoseNear(exact, eulerReference(X0, u, T, 100000), 1e-12, 1e-9);
}

TEST(IntegrateUnicycle, ArcMatchesEulerAndCircle) {
  struct Case {
    Pose2 X0;
    Twist2 u;
    double T;
  };
  const std::vector<Case> cases{
      {{0, 0, 0}, {1.25, 0.4}, 2.0},        // thesis MATLAB leader
      {{1, 2, 3.0}, {0.22, -2.0}, 4.0},     // Burger, right turn past +-pi
      {{-1, 0.5, -1.0}, {-0.3, 0.9}, 5.0},  // reversing
  };
  for (const Case& c : cases) {
    const Pose2 exact = integrateUnicycle(c.X0, c.u, c.T);
    expectPoseNear(exact, eulerReference(c.X0, c.u, c.T, 100000),
                   eulerTol(c.u, c.T, 100000), 1e-9);
    // The robot stays on its circle: centre = p0 + r (-sin th0, cos th0).
    const double r = c.u.v / c.u.w;
    const double cx = c.X0.x - r * std::sin(c.X0.theta);
    const double cy = c.X0.y + r * std::cos(c.X0.theta);
    EXPECT_NEAR(std::hypot(exact.x - cx, exact.y - cy), std::abs(r), 1e-12);
  }
}

TEST(IntegrateUnicycle, TinyYawRateSeriesBranch) {
  // |w dt| < 1e-6 takes the series branch. Its truncation error is
  // v dt (w dt)^3 / 24 ~ 1e-20 m here; compare with Euler (bound eulerTol)
  // and with a long-double evaluation of the closed form.
  const Pose2 X0{2.0, -1.0, 1.2};
  const Twist2 u{0.5, 2e-7};
  const double T = 2.0;  // w T = 4e-7
  const Pose2 exact = integrateUnicycle(X0, u, T);
  // Heading: the Euler reference sums 1e5 increments of 4e-12 rad onto 1.2,
  // each rounded by up to ulp(1.2)/2 = 1.1e-16: 1e-10 rad covers it.
  expectPoseNear(exact, eulerReference(X0, u, T, 100000),
                 eulerTol(u, T, 100000), 1e-10);
  const long double dth = static_cast<long double>(u.w) * T;
  const long double r = static_cast<long double>(u.v) / u.w;
  const long double dx = r * std::sin(dth),
                    dy = 2.0L * r * std::sin(dth / 2.0L) * std::sin(dth / 2.0L);
  const long double c0 = std::cos(1.2L), s0 = std::sin(1.2L);
  EXPECT_NEAR(exact.x, static_cast<double>(2.0L + c0 * dx - s0 * dy), 1e-14);
  EXPECT_NEAR(exact.y, static_cast<double>(-1.0L + s0 * dx + c0 * dy), 1e-14);
  // The lateral drift v w T^2 / 2 = 2e-7 m must be there (not dropped).
  const Pose2 straight = integrateUnicycle(X0, {0.5, 0.0}, T);
  const double lateral = -std::sin(1.2) * (exact.x - straight.x) +
                         std::cos(1.2) * (exact.y - straight.y);
  // 1e-14 m: the difference of two ~2 m coordinates carries ~1e-15 m of
  // rounding each.
  EXPECT_NEAR(lateral, 0.5 * 2e-7 * T * T / 2.0, 1e-14);
}

TEST(IntegrateUnicycle, ContinuousAcrossTheSeriesThreshold) {
  // Just below and just above |w dt| = 1e-6 the two branches must agree to
  // first order in the step of w. The closed form loses relative precision
  // in 1 - cos(w dt) near the threshold (eps / (w dt)^2 / 2 ~ 4e-4 relative
  // on the lateral displacement v dt * w dt / 2 = 5e-7 m), i.e. ~2e-10 m
  // absolute for v dt = 1 m: a 1e-9 m tolerance covers it.
  const Pose2 X0{0.0, 0.0, 0.0};
  const Pose2 below = integrateUnicycle(X0, {1.0, 0.999999e-6}, 1.0);
  const Pose2 above = integrateUnicycle(X0, {1.0, 1.000001e-6}, 1.0);
  EXPECT_NEAR(below.x, above.x, 1e-12);
  EXPECT_NEAR(below.y, above.y, 1e-9);
  EXPECT_NEAR(below.y, 0.5e-6, 1e-9);
}

TEST(IntegrateUnicycle, SplittingTheIntervalGivesTheSameArc) {
  // Exactness means composition: n steps of T/n equal one step of T.
  // Tolerance 1e-12 m: 100 roundings of O(1) quantities.
  const Pose2 X0{0.5, 0.5, 2.5};
  const Twist2 u{0.22, 1.3};
  Pose2 X = X0;
  for (int i = 0; i < 100; ++i) X = integrateUnicycle(X, u, 0.05);
  expectPoseNear(X, integrateUnicycle(X0, u, 5.0), 1e-12, 1e-12);
}

TEST(IntegrateUnicycle, NegativeTimeRunsBackwards) {
  const Pose2 X0{1.0, 1.0, 0.3};
  const Twist2 u{0.7, -0.9};
  const Pose2 fwd = integrateUnicycle(X0, u, 1.7);
  expectPoseNear(integrateUnicycle(fwd, u, -1.7), X0, 1e-12, 1e-12);
}

// ------------------------------------------------ compose and relative ----

Pose2 randomPose(Rng& r) {
  return {r.uniform(-10, 10), r.uniform(-10, 10), r.uniform(-kPi, kPi)};
}

TEST(Pose, ComposeRelativeInverseIdentities) {
  Rng r(2718);
  // Tolerance 1e-12: poses of size <= 30 m after two rotations, a few ulps.
  for (int i = 0; i < 1000; ++i) {
    const Pose2 A = randomPose(r), B = randomPose(r), C = randomPose(r);
    expectPoseNear(relative(A, compose(A, B)), B, 1e-12, 1e-12);
    expectPoseNear(compose(A, relative(A, C)), C, 1e-12, 1e-12);
    expectPoseNear(relative(A, A), Pose2{}, 1e-12, 1e-12);
    expectPoseNear(compose(A, Pose2{}), A, 1e-12, 1e-12);
    expectPoseNear(compose(Pose2{}, A), A, 1e-12, 1e-12);
    // Associativity.
    expectPoseNear(compose(compose(A, B), C), compose(A, compose(B, C)), 1e-12,
                   1e-12);
    // Inverse: relative(A, origin) composed with A gives the origin.
    const Pose2 A_inv = relative(A, Pose2{});
    expectPoseNear(compose(A, A_inv), Pose2{}, 1e-12, 1e-12);
    expectPoseNear(compose(A_inv, A), Pose2{}, 1e-12, 1e-12);
    ASSERT_FALSE(HasFailure()) << "iteration " << i;
  }
}

TEST(Pose, ComposeKnownValueAndRotate) {
  // B one metre ahead of A, which faces +y: it lands at A + (0, 1).
  const Pose2 A{2.0, 3.0, kPi / 2};
  const Pose2 C = compose(A, Pose2{1.0, 0.0, kPi / 2});
  EXPECT_NEAR(C.x, 2.0, 1e-15);
  EXPECT_NEAR(C.y, 4.0, 1e-15);
  EXPECT_NEAR(C.theta, kPi, 1e-15);
  const Point2 p = rotate({1.0, 0.0}, kPi / 2);
  EXPECT_NEAR(p.x, 0.0, 1e-15);
  EXPECT_NEAR(p.y, 1.0, 1e-15);
  // relative: C seen from A is one metre ahead, turned by +pi/2.
  const Pose2 rel = relative(A, C);
  EXPECT_NEAR(rel.x, 1.0, 1e-15);
  EXPECT_NEAR(rel.y, 0.0, 1e-15);
  EXPECT_NEAR(rel.theta, kPi / 2, 1e-15);
}

// ------------------------------------------------------ errors, params ----

TEST(InputError, MessageNamesEveryPart) {
  const InputError e("cfg.ini", "svsf", "gamma", "1.5", "a number in (0, 1)");
  // The message names the file, section, key, value seen and what was
  // expected (the error contract); the exact punctuation is not pinned here.
  const std::string msg = e.what();
  for (const char* part :
       {"cfg.ini", "svsf", "gamma", "'1.5'", "expected a number in (0, 1)"})
    EXPECT_NE(msg.find(part), std::string::npos) << part << " in " << msg;
  EXPECT_EQ(e.where(), "cfg.ini");
  EXPECT_EQ(e.expected(), "a number in (0, 1)");
  EXPECT_EQ(e.section(), "svsf");
  EXPECT_EQ(e.key(), "gamma");
  EXPECT_EQ(e.value(), "1.5");
}

TEST(FileSyncer, SyncsWhatIsAddedAndNamesTheFirstFailureAsShown) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "formsim_test_syncer";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // A staged file written without fsync, synced beside, then put in place.
  writeFileAtomic((dir / "a.png").string(), "bytes", ".part",
                  OutputFile::Sync::later);
  FileSyncer s;
  s.wait();  // nothing added yet
  s.add((dir / "a.png").string(), "out/a.png");
  EXPECT_NO_THROW(s.wait());
  commitFile((dir / "a.png").string(), (dir / "b.png").string());
  std::ifstream in(dir / "b.png");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "bytes");
  EXPECT_FALSE(fs::exists(dir / "a.png.part"));
  // A file that is not there: the failure names it as the caller shows it,
  // and the files after it are still synced.
  s.add((dir / "gone.png").string(), "out/gone.png");
  s.add((dir / "b.png").string(), "out/b.png");
  try {
    s.wait();
    ADD_FAILURE() << "no error";
  } catch (const OutputError& e) {
    EXPECT_EQ(e.path(), "out/gone.png");
    EXPECT_NE(e.reason().find("No such file"), std::string::npos) << e.reason();
  }
  fs::remove_all(dir);
}

TEST(FormsimCheck, ThrowsLogicErrorWithCondition) {
  try {
    FORMSIM_CHECK(1 + 1 == 3, "arithmetic");
    FAIL() << "FORMSIM_CHECK did not throw";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("1 + 1 == 3"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("arithmetic"), std::string::npos);
  }
  EXPECT_NO_THROW(FORMSIM_CHECK(true, "fine"));
}

TEST(ParamsRange, ContainsAndDescribe) {
  using params::Range;
  EXPECT_FALSE(Range::positive().contains(0.0));
  EXPECT_TRUE(Range::positive().contains(1e-300));
  EXPECT_TRUE(Range::nonNegative().contains(0.0));
  EXPECT_FALSE(Range::open(0, 1).contains(1.0));
  EXPECT_TRUE(Range::closed(0, 1).contains(1.0));
  EXPECT_FALSE(Range::any().contains(std::nan("")));
  EXPECT_EQ(Range::positive().describe(), "a number > 0");
  EXPECT_EQ(Range::open(0, 1).describe(), "a number in (0, 1)");
  EXPECT_EQ(Range::atLeast(2).describe("an integer"), "an integer >= 2");
}

// ------------------------------------------------------- PeriodicSchedule --

/// The schedule as it was before it became O(1): one period per loop step.
class LoopSchedule {
 public:
  LoopSchedule(double period_s, double tolerance_s)
      : period_s_(period_s), tolerance_s_(tolerance_s) {}
  bool due(double t_s) {
    bool any = false;
    while (static_cast<double>(next_) * period_s_ <= t_s + tolerance_s_) {
      ++next_;
      any = true;
    }
    return any;
  }

 private:
  double period_s_, tolerance_s_;
  std::size_t next_ = 0;
};

TEST(PeriodicSchedule, SameAsOnePeriodPerLoopOnManyRatesAndClocks) {
  // Rates below, at and above the control clocks, including the shipped
  // ones (5, 10, 20, 1 Hz on 100 Hz) and awkward ratios (3, 7, 33.3, 99.9).
  const std::vector<double> rates{0.1, 0.3,   1.0,  2.5,  3.0,  5.0,
                                  7.0, 10.0,  20.0, 33.3, 50.0, 99.9,
                                  100, 100.1, 150,  250,  333,  1000};
  const std::vector<double> clocks{10.0, 30.0, 100.0, 250.0, 1000.0};
  long fired = 0;
  for (double clock : clocks) {
    const double dt = 1.0 / clock;
    for (double rate : rates) {
      for (double tol : {1e-9 * dt, 0.0, 1e-9 / rate}) {
        PeriodicSchedule fast(1.0 / rate, tol);
        LoopSchedule slow(1.0 / rate, tol);
        // Ticks as the simulation makes them: k * dt.
        for (long k = 0; k < 3000; ++k) {
          const double t = static_cast<double>(k) * dt;
          const bool a = fast.due(t), b = slow.due(t);
          ASSERT_EQ(a, b) << "rate " << rate << " clock " << clock << " tick "
                          << k;
          fired += a;
        }
      }
    }
  }
  EXPECT_GT(fired, 1000);
  // Irregular, sometimes repeated or decreasing, tick times.
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const double period = std::exp(rng.uniform(-8.0, 3.0));
    PeriodicSchedule fast(period, 1e-9 * period);
    LoopSchedule slow(period, 1e-9 * period);
    double t = 0;
    for (int k = 0; k < 300; ++k) {
      t += rng.uniform(-0.1, 1.0) * period * rng.uniform(0.0, 5.0);
      ASSERT_EQ(fast.due(t), slow.due(t)) << "period " << period << " t " << t;
    }
  }
}

TEST(PeriodicSchedule, HugeRateIsConstantTime) {
  // 1e12 Hz sampled at 100 Hz for 1000 s: the loop would step 1e15 times.
  PeriodicSchedule s(1e-12, 1e-11);
  const auto t0 = std::chrono::steady_clock::now();
  long fired = 0;
  for (long k = 0; k <= 100000; ++k) fired += s.due(k * 0.01);
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  EXPECT_EQ(fired, 100001);
  EXPECT_LT(secs, 1.0);
  EXPECT_FALSE(s.due(1000.0));  // already served
  EXPECT_FALSE(s.due(std::nan("")));
}

// ------------------------------------------------------------ parseNumber --

TEST(ParseNumber, DecimalOnly) {
  double v = -1;
  for (const char* ok :
       {"0", "5", "-2.5", "+1e3", "1E-300", ".5", "5.", "1e308", "-1e308"}) {
    EXPECT_TRUE(parseNumber(ok, v)) << ok;
  }
  EXPECT_EQ(v, -1e308);
  v = 42;
  for (const char* bad :
       {"",     "0x10", "0X10",     "0x1p3",  "-0x1p3", "inf",
        "-inf", "INF",  "infinity", "nan",    "NAN",    "nan(1)",
        " 5",   "5 ",   "1e309",    "-1e400", "1e-400", "5x",
        "e5",   ".",    "-",        "1,5",    "1_000"}) {
    EXPECT_FALSE(parseNumber(bad, v)) << bad;
  }
  EXPECT_EQ(v, 42);
}

}  // namespace
}  // namespace formsim

// One run per output directory: a second holder is refused, naming the
// process that holds it, until the first lets go.
TEST(DirectoryLock, ASecondHolderIsRefusedUntilTheFirstGoes) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("formsim_lock_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    const formsim::DirectoryLock first(dir.string());
    try {
      const formsim::DirectoryLock second(dir.string());
      ADD_FAILURE() << "a second lock was granted";
    } catch (const formsim::OutputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("cannot lock " + dir.string()), std::string::npos)
          << what;
      EXPECT_NE(what.find("in use by process " + std::to_string(::getpid())),
                std::string::npos)
          << what;
    }
  }
  EXPECT_NO_THROW(formsim::DirectoryLock again(dir.string()));
  std::filesystem::remove_all(dir);
}

TEST(BoundedFile, ReadsOnlyARegularFileWithinTheBound) {
  using P = formsim::BoundedFile::Problem;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("formsim_bounded_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "f.txt").string();
  std::ofstream(file) << "twelve bytes";
  auto f = formsim::readBoundedFile(file, 12);
  EXPECT_EQ(f.problem, P::none);
  EXPECT_EQ(f.text, "twelve bytes");
  f = formsim::readBoundedFile(file, 11);
  EXPECT_EQ(f.problem, P::too_large);
  EXPECT_EQ(f.size, 12u);
  EXPECT_EQ(formsim::readBoundedFile((dir / "none").string(), 99).problem,
            P::cannot_stat);
  EXPECT_EQ(formsim::readBoundedFile(dir.string(), 99).problem, P::not_regular);
  // A FIFO is refused without being opened (opening it would block).
  const std::string fifo = (dir / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(formsim::readBoundedFile(fifo, 99).problem, P::not_regular);
  // A link to a regular file is followed; one to a device is refused.
  std::filesystem::create_symlink(file, dir / "link");
  EXPECT_EQ(formsim::readBoundedFile((dir / "link").string(), 99).text,
            "twelve bytes");
  std::filesystem::create_symlink("/dev/zero", dir / "zero");
  EXPECT_EQ(formsim::readBoundedFile((dir / "zero").string(), 99).problem,
            P::not_regular);
  std::filesystem::remove_all(dir);
}
