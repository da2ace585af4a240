#include "formsim/formation/estimator.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "formsim/core/unicycle.h"

namespace formsim::formation {

namespace {
bool finite(const LeaderMeasurement& z) {
  const LeaderState& s = z.state;
  return std::isfinite(z.stamp_s) && std::isfinite(s.pose.x) &&
         std::isfinite(s.pose.y) && std::isfinite(s.pose.theta) &&
         std::isfinite(s.twist.v) && std::isfinite(s.twist.w);
}
}  // namespace

void LeaderEstimator::step(double t_s, const LeaderMeasurement* z) {
  if (z && !finite(*z)) z = nullptr;  // a corrupt message is no message
  if (!initialized_) {
    if (!z) return;
    x_ = predictUnicycle(z->state, std::max(0.0, t_s - z->stamp_s));
    t_s_ = t_s;
    last_stamp_s_ = z->stamp_s;
    initialized_ = true;
    onInit(x_);
    refreshTrig();
    return;
  }
  predict(std::max(0.0, t_s - t_s_));
  t_s_ = std::max(t_s_, t_s);
  if (z && z->stamp_s > last_stamp_s_) {  // else none, or out of order
    last_stamp_s_ = z->stamp_s;
    correct(predictUnicycle(z->state, std::max(0.0, t_s - z->stamp_s)));
  }
  refreshTrig();
}

void LeaderEstimator::refreshTrig() {
  if (x_.pose.theta == trig_th_) return;
  trig_th_ = x_.pose.theta;
  cos_th_ = std::cos(trig_th_);
  sin_th_ = std::sin(trig_th_);
}

void LeaderEstimator::predictState(double dt_s) {
  if (dt_s <= 0.0) return;
  refreshTrig();  // a no-op unless a subclass changed x_ behind step()
  x_.pose = integrateUnicycle(x_.pose, cos_th_, sin_th_, x_.twist, dt_s);
}

Vec5 toVec(const LeaderState& s) {
  return {s.pose.x, s.pose.y, s.pose.theta, s.twist.v, s.twist.w};
}

LeaderState fromVec(const Vec5& v) {
  return {{v[0], v[1], wrapToPi(v[2])}, {v[3], v[4]}};
}

Vec5 innovation(const LeaderState& z, const LeaderState& x) {
  return {z.pose.x - x.pose.x, z.pose.y - x.pose.y,
          wrapToPi(z.pose.theta - x.pose.theta), z.twist.v - x.twist.v,
          z.twist.w - x.twist.w};
}

LeaderState predictUnicycle(const LeaderState& s, double dt_s) {
  if (dt_s <= 0.0) return s;
  return {integrateUnicycle(s.pose, s.twist, dt_s), s.twist};
}

// ---------------------------------------------------------------- SVSF ----

void SvsfParams::visit(params::Visitor& v) {
  v.real("gamma", gamma, "-",
         "memory of the a-posteriori error in the gain, 0 < gamma < 1",
         params::Range::open(0.0, 1.0));
  v.real("psi_x_m", psi_x_m, "m", "boundary layer width on x",
         params::Range::positive());
  v.real("psi_y_m", psi_y_m, "m", "boundary layer width on y",
         params::Range::positive());
  v.real("psi_theta_rad", psi_theta_rad, "rad",
         "boundary layer width on the heading", params::Range::positive());
  v.real("psi_v_mps", psi_v_mps, "m/s", "boundary layer width on v",
         params::Range::positive());
  v.real("psi_w_radps", psi_w_radps, "rad/s", "boundary layer width on w",
         params::Range::positive());
  v.choice("gain", gain, {"sat", "sign"},
           "sat: smoothed gain (eq. 3-27); sign: switching gain (eq. 3-24)");
}

SvsfEstimator::SvsfEstimator(const SvsfParams& p)
    : p_(p),
      psi_{p.psi_x_m, p.psi_y_m, p.psi_theta_rad, p.psi_v_mps, p.psi_w_radps},
      use_sat_(p.gain == "sat") {
  if (p.gain != "sat" && p.gain != "sign")
    throw std::invalid_argument("svsf gain must be 'sat' or 'sign', not '" +
                                p.gain + "'");
  if (!(p.gamma > 0.0 && p.gamma < 1.0))
    throw std::invalid_argument("svsf gamma must be in (0, 1)");
  for (double w : psi_)
    if (!(w > 0.0)) throw std::invalid_argument("svsf psi must be > 0");
}

void SvsfEstimator::onInit(const LeaderState&) { e_post_.fill(0.0); }

void SvsfEstimator::predict(double dt_s) { predictState(dt_s); }

void SvsfEstimator::correct(const LeaderState& z) {
  const Vec5 e_prior = innovation(z, x_);
  Vec5 x = toVec(x_);
  for (int i = 0; i < 5; ++i) {
    const double r = e_prior[i] / psi_[i];
    const double s = use_sat_ ? std::clamp(r, -1.0, 1.0)
                              : static_cast<double>((r > 0) - (r < 0));
    x[i] += (p_.gamma * std::abs(e_post_[i]) + std::abs(e_prior[i])) * s;
  }
  x_ = fromVec(x);
  e_post_ = innovation(z, x_);
}

// ----------------------------------------------------------------- EKF ----

void EkfParams::visit(params::Visitor& v) {
  v.real("q_xy_m2ps", q_xy_m2ps, "m^2/s",
         "process noise density on the position", params::Range::positive());
  v.real("q_theta_rad2ps", q_theta_rad2ps, "rad^2/s",
         "process noise density on the heading", params::Range::positive());
  v.real("q_v_m2ps3", q_v_m2ps3, "m^2/s^3",
         "random-walk density of the linear speed", params::Range::positive());
  v.real("q_w_rad2ps3", q_w_rad2ps3, "rad^2/s^3",
         "random-walk density of the angular speed", params::Range::positive());
  v.real("r_xy_m", r_xy_m, "m", "measurement std dev of x and y",
         params::Range::positive());
  v.real("r_theta_rad", r_theta_rad, "rad", "measurement std dev of heading",
         params::Range::positive());
  v.real("r_v_mps", r_v_mps, "m/s", "measurement std dev of v",
         params::Range::positive());
  v.real("r_w_radps", r_w_radps, "rad/s", "measurement std dev of w",
         params::Range::positive());
}

struct EkfEstimator::Impl {
  using Mat5 = Eigen::Matrix<double, 5, 5>;
  Mat5 P = Mat5::Identity();
  Eigen::Matrix<double, 5, 1> q_diag, r_diag;
};

EkfEstimator::EkfEstimator(const EkfParams& p)
    : p_(p), impl_(std::make_unique<Impl>()) {
  impl_->q_diag << p.q_xy_m2ps, p.q_xy_m2ps, p.q_theta_rad2ps, p.q_v_m2ps3,
      p.q_w_rad2ps3;
  impl_->r_diag << p.r_xy_m * p.r_xy_m, p.r_xy_m * p.r_xy_m,
      p.r_theta_rad * p.r_theta_rad, p.r_v_mps * p.r_v_mps,
      p.r_w_radps * p.r_w_radps;
}

EkfEstimator::~EkfEstimator() = default;

void EkfEstimator::onInit(const LeaderState&) {
  impl_->P = impl_->r_diag.asDiagonal();
}

void EkfEstimator::predict(double dt_s) {
  if (dt_s <= 0.0) return;
  const double v = x_.twist.v, c = cosHeading(), s = sinHeading();
  Impl::Mat5 F = Impl::Mat5::Identity();
  F(0, 2) = -v * s * dt_s;
  F(0, 3) = c * dt_s;
  F(1, 2) = v * c * dt_s;
  F(1, 3) = s * dt_s;
  F(2, 4) = dt_s;
  predictState(dt_s);
  impl_->P = F * impl_->P * F.transpose();
  impl_->P.diagonal() += impl_->q_diag * dt_s;
}

void EkfEstimator::correct(const LeaderState& z) {
  // H = I: S = P + R, K = P S^-1 = (S^-1 P)^T, both symmetric: one
  // Cholesky solve instead of an inverse.
  const Vec5 e = innovation(z, x_);
  const Eigen::Map<const Eigen::Matrix<double, 5, 1>> y(e.data());
  Impl::Mat5 S = impl_->P;
  S.diagonal() += impl_->r_diag;
  const Impl::Mat5 K = S.llt().solve(impl_->P).transpose();
  const Eigen::Matrix<double, 5, 1> dx = K * y;
  Vec5 x = toVec(x_);
  for (int i = 0; i < 5; ++i) x[i] += dx[i];
  x_ = fromVec(x);
  const Impl::Mat5 I_K = Impl::Mat5::Identity() - K;
  // Joseph form keeps P symmetric positive definite.
  impl_->P = I_K * impl_->P * I_K.transpose() +
             K * impl_->r_diag.asDiagonal() * K.transpose();
}

Vec5 EkfEstimator::covarianceDiagonal() const {
  Vec5 d;
  for (int i = 0; i < 5; ++i) d[i] = impl_->P(i, i);
  return d;
}

}  // namespace formsim::formation
