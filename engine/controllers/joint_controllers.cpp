// Joint-space controllers: alpha-beta (section 1), joint PD, joint computed torque (eq. 2).
#include "engine/controllers/alpha_beta.hpp"
#include "engine/controllers/computed_torque.hpp"
#include "engine/controllers/controller_support.hpp"
#include "engine/controllers/joint_pd.hpp"

namespace osclab {

AlphaBeta::AlphaBeta(const AlphaBetaGains& gains) : gains_(gains) {
  detail::checkScalarGain("AlphaBeta", "kp", gains.kp);
  detail::checkScalarGain("AlphaBeta", "kv", gains.kv);
}

Vec AlphaBeta::torque(const ControlContext& ctx) {
  const Model& model = ctx.model;
  if (model.dof() != 1)
    throw std::invalid_argument(cat("AlphaBeta: made for the 1-DOF spring-mass-damper, the model '",
                                    osclab::name(model.description()), "' has ", model.dof(), " joints"));
  // The slider's joint and task coordinates are both x: take whichever the trajectory gives.
  const detail::JointTarget d = ctx.desired.q.size() || !ctx.desired.x.size()
                                    ? detail::jointTarget("AlphaBeta", ctx.desired, 1)
                                    : [&] {
                                        const detail::TaskTarget t = detail::taskTarget("AlphaBeta", ctx.desired, 1);
                                        return detail::JointTarget{t.x, t.xd, t.xdd};
                                      }();
  const double alpha = model.massMatrix()(0, 0);                              // m
  const double beta = model.coriolisTimesQdot()[0] + model.gravityTorque()[0];  // b xd + q x^3
  const double fPrime = d.qdd[0] + gains_.kv * (d.qd[0] - ctx.qd[0]) + gains_.kp * (d.q[0] - ctx.q[0]);
  return Vec::Constant(1, alpha * fPrime + beta);
}

JointPD::JointPD(const JointPDGains& gains) : gains_(gains) {
  detail::checkGain("JointPD", "kp", gains.kp);
  detail::checkGain("JointPD", "kv", gains.kv);
}

Vec JointPD::torque(const ControlContext& ctx) {
  const int n = ctx.model.dof();
  const Vec kp = detail::expandGain("JointPD", "kp", gains_.kp, n, "the arm's dof");
  const Vec kv = detail::expandGain("JointPD", "kv", gains_.kv, n, "the arm's dof");
  const detail::JointTarget d = detail::jointTarget("JointPD", ctx.desired, n);
  Vec tau = kp.cwiseProduct(d.q - ctx.q) + kv.cwiseProduct(d.qd - ctx.qd);
  if (gains_.gravityCompensation) tau += ctx.model.gravityTorque();
  return tau;
}

Vec computedTorque(const Model& model, const Vec& q, const Vec& qd, const Vec& qDesired,
                   const Vec& qdDesired, const Vec& qddDesired, const Vec& kp, const Vec& kv) {
  const Vec fPrime = qddDesired + kv.cwiseProduct(qdDesired - qd) + kp.cwiseProduct(qDesired - q);
  // E(q, qd) = g(q) plus the friction the model knows of (frictionTorque() opposes qd).
  return model.massMatrix() * fPrime + model.coriolisTimesQdot() + model.gravityTorque() -
         model.frictionTorque();
}

JointComputedTorque::JointComputedTorque(const ComputedTorqueGains& gains) : gains_(gains) {
  detail::checkGain("JointComputedTorque", "kp", gains.kp);
  detail::checkGain("JointComputedTorque", "kv", gains.kv);
}

Vec JointComputedTorque::torque(const ControlContext& ctx) {
  const int n = ctx.model.dof();
  const Vec kp = detail::expandGain("JointComputedTorque", "kp", gains_.kp, n, "the arm's dof");
  const Vec kv = detail::expandGain("JointComputedTorque", "kv", gains_.kv, n, "the arm's dof");
  const detail::JointTarget d = detail::jointTarget("JointComputedTorque", ctx.desired, n);
  return computedTorque(ctx.model, ctx.q, ctx.qd, d.q, d.qd, d.qdd, kp, kv);
}

}  // namespace osclab

namespace osclab {
std::unique_ptr<Controller> makeAlphaBeta(const AlphaBetaGains& gains) {
  return std::make_unique<AlphaBeta>(gains);
}
std::unique_ptr<Controller> makeJointPD(const JointPDGains& gains) {
  return std::make_unique<JointPD>(gains);
}
std::unique_ptr<Controller> makeComputedTorque(const ComputedTorqueGains& gains) {
  return std::make_unique<JointComputedTorque>(gains);
}
}  // namespace osclab
