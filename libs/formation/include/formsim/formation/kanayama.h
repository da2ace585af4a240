// formsim formation: Kanayama et al.'s pose-tracking law on the slot pose.
//
// Y. Kanayama, Y. Kimura, F. Miyazaki and T. Noguchi, "A stable tracking
// control method for an autonomous mobile robot", Proc. IEEE ICRA 1990,
// pp. 384-389. The follower's wheel-axle centre tracks the reference pose
//   r = c - d (cos thL, sin thL),  theta_r = thL
// (c the slot's desired point, thL the leader's heading): once r is reached
// the control point o_F = p_F + d (cos thF, sin thF) sits on c, so the
// formation metrics of every law measure the same thing. The reference
// moves at (a, b') in frame L with a = v_L - y_d w_L, b' = (x_d - d) w_L and
// turns at w_L. Errors in the follower frame:
//   (x_e, y_e) = R(thF)^T (r - p_F),  theta_e = thL - thF (wrapped)
// and the law (v_r = a, w_r = w_L):
//   v = v_r cos(theta_e) + k_x x_e
//   w = w_r + v_r k_y y_e + |v_r| k_theta sin(theta_e)
// (|v_r| instead of the paper's v_r on the heading term keeps the law
// stable when the reference backs up). With b' = 0 (a straight leader, or
// a slot whose reference point is abeam the leader) the reference is a
// unicycle path and
//   V = (x_e^2 + y_e^2)/2 + (1 - cos(theta_e)) / k_y
// gives Vdot = -k_x x_e^2 - |v_r| k_theta sin^2(theta_e) / k_y <= 0. With b' !=
// 0 the slot pose (leader heading, sideways motion) is not a path a unicycle
// can follow: the law keeps a residual error, which docs/control_laws.md
// measures.
#pragma once

#include "formsim/core/params.h"
#include "formsim/formation/control.h"

namespace formsim::formation {

struct KanayamaParams {
  double k_x = 1.0;       ///< along-track gain [1/s], > 0
  double k_y = 25.0;      ///< cross-track gain [1/m^2], > 0
  double k_theta = 10.0;  ///< heading gain [1/m], > 0
  void visit(params::Visitor& v);
};

/// Errors of Kanayama's law for a follower at X_WF (cos/sin cf, sf) and its
/// leader estimate, slot desired point p_d in L and offset d.
struct KanayamaError {
  double x_e = 0.0, y_e = 0.0;  ///< reference position in F [m]
  double theta_e = 0.0;         ///< thL - thF, wrapped [rad]
  double v_r = 0.0;             ///< reference speed a [m/s]
  double w_r = 0.0;             ///< reference turn rate w_L [rad/s]
  double b = 0.0;               ///< reference sideways speed b' [m/s]
};
KanayamaError kanayamaError(const ControlInput& in);

/// The law on those errors.
Twist2 kanayamaLaw(const KanayamaError& e, const KanayamaParams& p);

class KanayamaController final : public Controller {
 public:
  explicit KanayamaController(const KanayamaParams& p) : p_(p) {}
  Twist2 command(const ControlInput& in) override {
    return kanayamaLaw(kanayamaError(in), p_);
  }
  const char* name() const override { return "kanayama"; }

 private:
  KanayamaParams p_;
};

}  // namespace formsim::formation
