// Cartesian (operational-space) computed torque, section 5 of the lecture notes.
#pragma once

#include "engine/controllers/controller_support.hpp"
#include "engine/controllers/jdot.hpp"

namespace osclab {

/// Cartesian computed torque (section 5), in the general operational-space form that also holds
/// for a non-square J (theory.md; Khatib):
/// <pre>
///   F*    = xdd_d + Kv (xd_d - xdot) + Kp (x_d - x)
///   Lambda = (J M^-1 J^T)^-1,  Jbar = M^-1 J^T Lambda
///   mu    = Jbar^T C qd - Lambda Jdot qd,   p = Jbar^T E,   E = g - f (f: known friction)
///   F     = Lambda F* + mu + p,             tau = J^T F + N^T tau0,   N^T = I - J^T Jbar^T
///   tau0  = M (Kp0 (q_posture - q) - Kv0 qd) + C qd + E    (posture given)
///         = M (qdd_p + Kp0 (q_p - q) + Kv0 (qd_p - qd)) + C qd + E    (a posture trajectory q_p(t))
///         =                                  C qd + E    (no posture)
/// </pre>
/// For square J: Lambda = Hx = J^-T M J^-1, mu = Cx = J^-T (C qd - M J^-1 Jdot qd), p = Ex = J^-T E
/// and N^T = 0. Since J M^-1 N^T = 0, tau0 never reaches the task: xdd = F* with a perfect model,
/// so from rest to a set point the tip moves on a straight line. C qd + E in tau0 compensate the
/// null-space share of those terms (J^T Jbar^T (C qd + E) + N^T (C qd + E) = C qd + E), so the
/// posture settles without a gravity offset (lab 08's second form, with C qd too).
/// With `directions`, a selection matrix S (the rows marked 1) makes the task S x: J, F* and
/// Jdot qd are those rows, Lambda = (S J M^-1 J^T S^T)^-1, and the unselected directions are left
/// to the null space (the posture). For a pose task the angular rows of x_d - x are the
/// `orientation` error: the rotation vector (default), the quaternion's vector part, or the naive
/// ZYX Euler-angle difference (engine/orientation.hpp).
/// Jdot qd from Simbody, finite differences or automatic differentiation (JdotSource). Lambda per
/// SingularityHandling; Jbar and N always from the undamped inverse. With the plain inverse at a
/// singularity, Lambda = 0 (tau = C qd + E), and the event is reported once per entry.
class CartesianComputedTorque final : public Controller {
 public:
  explicit CartesianComputedTorque(const CartesianComputedTorqueGains& gains);
  std::string name() const override { return "cartesian_computed_torque"; }
  void reset() override {
    monitor_.reset();
    jdot_.reset();
  }
  Vec torque(const ControlContext& ctx) override;

 private:
  CartesianComputedTorqueGains gains_;
  detail::SingularityMonitor monitor_;
  detail::JdotEvaluator jdot_;
};

}  // namespace osclab
