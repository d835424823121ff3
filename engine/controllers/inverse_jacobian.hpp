// Inverse-Jacobian Cartesian control, section 4.1 of the lecture notes.
#pragma once

#include "engine/controllers/controller_support.hpp"

namespace osclab {

/// Inverse-Jacobian control (section 4.1): the Cartesian error is turned into a joint error by
/// J^-1 (x_d - x ~ J (q_d - q) for small errors) and servoed in joint space:
/// <pre>
///   tau = Kp J^-1 (x_d - x) + Kv J^-1 (xd_d - xdot) - D qd [+ g(q)]
/// </pre>
/// Kp, Kv per joint. J^-1 per SingularityHandling: the plain (pseudo-)inverse, which is unstable
/// near singularities (the joint rates it asks for grow as 1 / sin q2 on the two-link arm), damped
/// least squares, or truncation. A singular J is reported once per entry into the singular region;
/// with the plain inverse the J^-1 terms are then zero (the torque stays finite).
class InverseJacobian final : public Controller {
 public:
  explicit InverseJacobian(const InverseJacobianGains& gains);
  std::string name() const override { return "inverse_jacobian"; }
  void reset() override { monitor_.reset(); }
  Vec torque(const ControlContext& ctx) override;

 private:
  std::string whatActsWhenSingular(const detail::RobustInverse& Jinv) const;

  InverseJacobianGains gains_;
  detail::SingularityMonitor monitor_;
};

}  // namespace osclab
