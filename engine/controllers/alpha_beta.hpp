// The alpha-beta partitioned servo of the lecture notes, section 1.
#pragma once

#include "engine/controllers/controllers.hpp"

namespace osclab {

/// Alpha-beta partitioning for the nonlinear spring-mass-damper m xdd + b xd + q x^3 = f
/// (section 1, eq. 1), every term from the controller's model (which may carry a wrong m, b, q):
/// <pre>
///   f     = alpha f' + beta,   alpha = m,   beta = b xd + q x^3
///   f'    = xdd_d + kv (xd_d - xd) + kp (x_d - x)
/// </pre>
/// With the model's M = [m], C(q,qd) qd = b xd and g(q) = q x^3, alpha = M and beta = C qd + g.
/// A perfect model leaves e'' + kv e' + kp e = 0. The desired x comes from a joint or a task
/// trajectory (for the slider they are the same coordinate).
class AlphaBeta final : public Controller {
 public:
  explicit AlphaBeta(const AlphaBetaGains& gains);
  std::string name() const override { return "alpha_beta"; }
  Vec torque(const ControlContext& ctx) override;

 private:
  AlphaBetaGains gains_;
};

}  // namespace osclab
