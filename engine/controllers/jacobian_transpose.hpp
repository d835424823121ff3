// Jacobian-transpose control, section 4.2 of the lecture notes.
#pragma once

#include "engine/controllers/controllers.hpp"

namespace osclab {

/// Jacobian-transpose control (section 4.2): a fictional Cartesian spring-damper force mapped
/// to joint torques by tau = J^T F, no inverse anywhere:
/// <pre>
///   F   = K (x_d - x) - D xdot
///   tau = J^T F - Dq qd [+ g(q)]
/// </pre>
/// At the singular pose q = (0, 0) of the two-link arm (example 4.2.1) tau1 = (l1 + l2) Fy,
/// tau2 = l2 Fy: a force along x is ignored. With g, the set point is asymptotically stable away
/// from singularities (Takegaki and Arimoto); with a wrong ghat it settles at
/// ex = K^-1 J^-T (g - ghat) (theory.md).
class JacobianTranspose final : public Controller {
 public:
  explicit JacobianTranspose(const JacobianTransposeGains& gains);
  std::string name() const override { return "jacobian_transpose"; }
  Vec torque(const ControlContext& ctx) override;

 private:
  JacobianTransposeGains gains_;
};

}  // namespace osclab
