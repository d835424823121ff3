// The joint-based control architecture of section 3: inverse kinematics, then joint computed torque.
#pragma once

#include <memory>

#include "engine/controllers/controller_support.hpp"

namespace osclab {

/// Joint-based architecture (section 3): the Cartesian trajectory is turned into a joint one,
/// <pre>
///   q_d   = f^-1(x_d)                          inverse kinematics
///   qd_d  = J^-1(q_d) xd_d
///   qdd_d = J^-1(q_d) (xdd_d - Jdot(q_d, qd_d) qd_d)         (Acceleration::Analytic)
///         = (qd_d(t_k) - qd_d(t_k-1)) / (t_k - t_k-1)          (Acceleration::NumericalDifference)
///   tau   = M (qdd_d + Kv (qd_d - qd) + Kp (q_d - q)) + C qd + g      (eq. 2)
/// </pre>
/// Inverse kinematics: closed form for the planar two-link arm, both branches (theory.md):
/// c2 = (x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2), q2 = atan2(-+sqrt(1 - c2^2), c2) (elbow up: q2 < 0),
/// q1 = atan2(y, x) - atan2(l2 s2, l1 + l2 c2), unwrapped to the previous q_d; for every other arm,
/// damped least-squares iterations q += J^T (J J^T + lambda^2 I)^-1 (x_d - f(q)) from the previous
/// q_d. An unreachable or unconverged x_d is reported ("ik_failed") once per entry and the closest
/// q found is used. J^-1 per SingularityHandling. The queries at q_d use a private Model built
/// from the controller model's description (ctx.model is const and set to the measurement).
/// The differenced qdd_d uses the previous sample (zero at the first): reset() clears it.
class JointSpaceIK final : public Controller {
 public:
  explicit JointSpaceIK(const JointSpaceIKGains& gains);
  std::string name() const override { return "joint_space_ik"; }
  void reset() override;
  Vec torque(const ControlContext& ctx) override;

  /// q with f(q) = x (the arm of `model`), starting from `guess`; for tests and the Lua API.
  /// Sets `reached` to whether x was reached within the tolerance.
  Vec inverseKinematics(const Model& model, const Vec& x, const Vec& guess, bool& reached);

 private:
  JointSpaceIKGains gains_;
  std::unique_ptr<Model> ik_;  // private model for the queries at q_d
  bool hasPrevious_ = false;
  double tPrevious_ = 0;
  Vec qdPrevious_, qPrevious_;
  detail::SingularityMonitor singularity_;
  bool ikFailing_ = false;
};

}  // namespace osclab
