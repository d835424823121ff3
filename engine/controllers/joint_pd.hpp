// Joint-space PD control, with optional gravity compensation.
#pragma once

#include "engine/controllers/controllers.hpp"

namespace osclab {

/// Independent joint PD (the baseline the lecture notes start from):
/// <pre>
///   tau = Kp (q_d - q) + Kv (qd_d - qd) [+ g(q)]
/// </pre>
/// g from the controller's model. With a wrong model the set-point error settles where
/// Kp e = g(q) - ghat(q) (theory.md).
class JointPD final : public Controller {
 public:
  explicit JointPD(const JointPDGains& gains);
  std::string name() const override { return "joint_pd"; }
  Vec torque(const ControlContext& ctx) override;

 private:
  JointPDGains gains_;
};

}  // namespace osclab
