// Joint computed torque, eq. 2 of the lecture notes.
#pragma once

#include "engine/controllers/controllers.hpp"

namespace osclab {

/// Joint computed torque (section 1, eq. 2), alpha-beta partitioning with alpha = M(q) and
/// beta = C(q,qd) qd + E(q,qd), all from the controller's model:
/// <pre>
///   tau = M(q) (qdd_d + Kv (qd_d - qd) + Kp (q_d - q)) + C(q,qd) qd + E(q,qd)
///   E   = g(q) - f(qd)      f = model.frictionTorque(): the damping and Coulomb friction the
///                           model knows of (none when ModelError::knowsFriction is false)
/// </pre>
/// A perfect model leaves e'' + Kv e' + Kp e = 0 per joint; a wrong one leaves, at rest,
/// e = Kp^-1 Mhat^-1 (g - ghat) (theory.md).
class JointComputedTorque final : public Controller {
 public:
  explicit JointComputedTorque(const ComputedTorqueGains& gains);
  std::string name() const override { return "computed_torque"; }
  Vec torque(const ControlContext& ctx) override;

 private:
  ComputedTorqueGains gains_;
};

/// The joint computed-torque law itself, shared with the joint-based architecture.
Vec computedTorque(const Model& model, const Vec& q, const Vec& qd, const Vec& qDesired,
                   const Vec& qdDesired, const Vec& qddDesired, const Vec& kp, const Vec& kv);

}  // namespace osclab
