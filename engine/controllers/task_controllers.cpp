// Operational-space controllers: inverse Jacobian (4.1), Jacobian transpose (4.2), Cartesian
// computed torque (5), and the sources of Jdot qd.
#include "engine/controllers/cartesian_computed_torque.hpp"
#include "engine/controllers/inverse_jacobian.hpp"
#include "engine/controllers/jacobian_transpose.hpp"
#include "engine/controllers/kinematics.hpp"

namespace osclab {

// ---- Inverse Jacobian (4.1) --------------------------------------------------------------------

InverseJacobian::InverseJacobian(const InverseJacobianGains& gains) : gains_(gains) {
  detail::checkGain("InverseJacobian", "kp", gains.kp);
  detail::checkGain("InverseJacobian", "kv", gains.kv);
  detail::checkGain("InverseJacobian", "jointDamping", gains.jointDamping, true);
  detail::checkSingularityHandling("InverseJacobian", gains.singularity);
}

/// The rest of the singularity event's detail: with the plain inverse at a singular J the law
/// is only tau = -D qd [+ g], so an arm started there at rest stays there.
std::string InverseJacobian::whatActsWhenSingular(const detail::RobustInverse& Jinv) const {
  if (!Jinv.inverse.isZero(0)) return "";
  std::string rest;
  if (gains_.jointDamping.size()) rest = "-D qd";
  if (gains_.gravityCompensation) rest += rest.empty() ? "g(q)" : " + g(q)";
  return cat(" (the arm is at a singular pose, e.g. q2 = 0 on the two-link arm), so tau = ",
             rest.empty() ? "0" : rest, ": the arm does not move towards the target. Start it off the singular pose "
             "(q2 = 0.1, say) or use singularity = { method = \"damped_least_squares\" }");
}

Vec InverseJacobian::torque(const ControlContext& ctx) {
  const Model& model = ctx.model;
  const int n = model.dof(), m = model.taskDim();
  const Vec kp = detail::expandGain("InverseJacobian", "kp", gains_.kp, n, "the arm's dof");
  const Vec kv = detail::expandGain("InverseJacobian", "kv", gains_.kv, n, "the arm's dof");
  const detail::TaskTarget d = detail::taskTarget("InverseJacobian", ctx.desired, m);
  const detail::RobustInverse Jinv = detail::invertJacobian(model.jacobian(), gains_.singularity);
  monitor_.update(ctx, "InverseJacobian", Jinv.singular, Jinv.detail + whatActsWhenSingular(Jinv));
  Vec tau = kp.cwiseProduct(Jinv.inverse * detail::taskError(model, d.x)) +
            kv.cwiseProduct(Jinv.inverse * (d.xd - model.taskVelocity()));
  if (gains_.jointDamping.size())
    tau -= detail::expandGain("InverseJacobian", "jointDamping", gains_.jointDamping, n, "the arm's dof")
               .cwiseProduct(ctx.qd);
  if (gains_.gravityCompensation) tau += model.gravityTorque();
  return tau;
}

// ---- Jacobian transpose (4.2) ------------------------------------------------------------------

JacobianTranspose::JacobianTranspose(const JacobianTransposeGains& gains) : gains_(gains) {
  detail::checkGain("JacobianTranspose", "stiffness", gains.stiffness);
  detail::checkGain("JacobianTranspose", "damping", gains.damping);
  detail::checkGain("JacobianTranspose", "jointDamping", gains.jointDamping, true);
}

Vec JacobianTranspose::torque(const ControlContext& ctx) {
  const Model& model = ctx.model;
  const int n = model.dof(), m = model.taskDim();
  const Vec K = detail::expandGain("JacobianTranspose", "stiffness", gains_.stiffness, m, "the task dimension");
  const Vec D = detail::expandGain("JacobianTranspose", "damping", gains_.damping, m, "the task dimension");
  const detail::TaskTarget d = detail::taskTarget("JacobianTranspose", ctx.desired, m);
  const Vec F = K.cwiseProduct(detail::taskError(model, d.x)) - D.cwiseProduct(model.taskVelocity());
  Vec tau = model.jacobian().transpose() * F;
  if (gains_.jointDamping.size())
    tau -= detail::expandGain("JacobianTranspose", "jointDamping", gains_.jointDamping, n, "the arm's dof")
               .cwiseProduct(ctx.qd);
  if (gains_.gravityCompensation) tau += model.gravityTorque();
  return tau;
}

// ---- Jdot qd -----------------------------------------------------------------------------------

namespace detail {

void ensurePrivateModel(std::unique_ptr<Model>& scratch, const Model& model) {
  if (!scratch || scratch->dof() != model.dof() || scratch->taskDim() != model.taskDim())
    scratch = std::make_unique<Model>(model.description());
}

Vec JdotEvaluator::evaluate(const Model& model, JdotSource source) {
  switch (source) {
    case JdotSource::Simbody:
      return model.jacobianDotTimesQdot();
    case JdotSource::FiniteDifference: {
      ensurePrivateModel(scratch_, model);
      const double h = 1e-6;  // [s]: truncation h^2 |J'''| ~ 1e-12, rounding eps |J| / h ~ 1e-10
      const Vec& q = model.q();
      const Vec& qd = model.qd();
      const Vec zero = Vec::Zero(q.size());
      scratch_->setState(q + h * qd, zero);
      const Mat Jplus = scratch_->jacobian();
      scratch_->setState(q - h * qd, zero);
      const Mat Jminus = scratch_->jacobian();
      return (Jplus - Jminus) * qd / (2 * h);
    }
    case JdotSource::AutoDiff: {
      const auto* arm = std::get_if<ArmDescription>(&model.description());
      if (!arm)
        throw std::invalid_argument(cat("Jdot qd by automatic differentiation needs an arm, the model is '",
                                        name(model.description()), "'"));
      return jacobianDotTimesQdotAutoDiff(*arm, model.q(), model.qd());
    }
  }
  throw std::invalid_argument(cat("unknown JdotSource ", static_cast<int>(source)));
}

}  // namespace detail

Vec jacobianDotTimesQdot(const Model& model, JdotSource source) {
  detail::JdotEvaluator evaluator;
  return evaluator.evaluate(model, source);
}

// ---- Cartesian computed torque (5) -------------------------------------------------------------

CartesianComputedTorque::CartesianComputedTorque(const CartesianComputedTorqueGains& gains)
    : gains_(gains) {
  const std::string c = "CartesianComputedTorque";
  detail::checkGain(c, "kp", gains.kp);
  detail::checkGain(c, "kv", gains.kv);
  detail::checkSingularityHandling(c, gains.singularity);
  if (gains.posture.size() && gains.postureTrajectory)
    throw std::invalid_argument(cat(c, ": give 'posture' as a joint vector or as a trajectory, not both"));
  if (gains.postureTrajectory && gains.postureTrajectory->space() != TrajectorySpace::Joint)
    throw std::invalid_argument(cat(c, ": 'posture' must be a joint-space trajectory, got ",
                                    gains.postureTrajectory->describe()));
  if (gains.postureTrajectory) {
    detail::checkGain(c, "posturekp", gains.posturekp);
    detail::checkGain(c, "posturekv", gains.posturekv);
  } else if (gains.posture.size()) {
    for (int i = 0; i < gains.posture.size(); ++i)
      if (!std::isfinite(gains.posture[i]))
        throw std::invalid_argument(cat(c, ": 'posture' must be finite, got ", gains.posture[i],
                                        " at index ", i + 1));
    detail::checkGain(c, "posturekp", gains.posturekp);
    detail::checkGain(c, "posturekv", gains.posturekv);
  } else if (gains.posturekp.size() || gains.posturekv.size()) {
    throw std::invalid_argument(cat(c, ": 'posturekp'/'posturekv' given without a 'posture'"));
  }
  if (gains.jdot != JdotSource::Simbody && gains.jdot != JdotSource::FiniteDifference &&
      gains.jdot != JdotSource::AutoDiff)
    throw std::invalid_argument(cat(c, ": unknown 'jdot' source ", static_cast<int>(gains.jdot)));
  // The mask's entries are checked here, its length (the task dimension) at the first sample.
  for (int i = 0; i < gains.directions.size(); ++i)
    if (gains.directions[i] != 0 && gains.directions[i] != 1)
      throw std::invalid_argument(cat(c, ": 'directions' must hold 0 (free) or 1 (controlled), got ",
                                      gains.directions[i], " at index ", i + 1));
  if (gains.directions.size() && gains.directions.sum() == 0)
    throw std::invalid_argument(cat(c, ": 'directions' controls no task row (all 0)"));
}

namespace {

/// The task rows a 0/1 mask keeps (all of them for an empty mask).
std::vector<int> selectedRows(const Vec& directions, int m) {
  std::vector<int> rows;
  if (directions.size() == 0) {
    for (int i = 0; i < m; ++i) rows.push_back(i);
    return rows;
  }
  if (directions.size() != m)
    throw std::invalid_argument(cat("CartesianComputedTorque: 'directions' has ", directions.size(),
                                    " entries, expected ", m, " (the task dimension)"));
  for (int i = 0; i < m; ++i)
    if (directions[i] == 1) rows.push_back(i);
  return rows;
}

}  // namespace

Vec CartesianComputedTorque::torque(const ControlContext& ctx) {
  const Model& model = ctx.model;
  const int n = model.dof(), m = model.taskDim();
  const Vec kp = detail::expandGain("CartesianComputedTorque", "kp", gains_.kp, m, "the task dimension");
  const Vec kv = detail::expandGain("CartesianComputedTorque", "kv", gains_.kv, m, "the task dimension");
  const detail::TaskTarget d = detail::taskTarget("CartesianComputedTorque", ctx.desired, m);

  // The controlled rows: S selects them from J, F* and Jdot qd; the others go to the null space.
  const std::vector<int> rows = selectedRows(gains_.directions, m);
  const Mat J = model.jacobian()(rows, Eigen::all);  // (k x n)
  const Mat M = model.massMatrix();        // (n x n)
  const Vec Cqd = model.coriolisTimesQdot();
  const Vec E = model.gravityTorque() - model.frictionTorque();  // g and the known friction
  const Vec FstarAll = d.xdd + kv.cwiseProduct(d.xd - model.taskVelocity()) +
                       kp.cwiseProduct(detail::taskError(model, d.x, gains_.orientation));  // (m)
  const Vec Fstar = FstarAll(rows);  // (k)

  const Mat MinvJt = M.llt().solve(J.transpose());  // M^-1 J^T (n x m)
  const detail::RobustTaskInertia L =
      detail::invertTaskInertia(J * MinvJt, static_cast<int>(rows.size()) == m ? model.manipulability()
                                                                               : Eigen::JacobiSVD<Mat>(J).singularValues().prod(),
                                gains_.singularity);
  monitor_.update(ctx, "CartesianComputedTorque", L.singular, L.detail);

  const Mat Jbar = MinvJt * L.projector;                      // M^-1 J^T Lambda (n x m)
  const Vec JdotQd = jdot_.evaluate(model, gains_.jdot)(rows);  // (k)
  const Vec F = L.Lambda * (Fstar - JdotQd) + Jbar.transpose() * (Cqd + E);  // Lambda F* + mu + p
  const Mat NT = Mat::Identity(n, n) - J.transpose() * Jbar.transpose();      // N^T (n x n)
  Vec tau0 = Cqd + E;
  if (gains_.posture.size()) {
    if (gains_.posture.size() != n)
      throw std::invalid_argument(cat("CartesianComputedTorque", ": 'posture' has ", gains_.posture.size(),
                                      " values, expected ", n, " (the arm's dof)"));
    const Vec kp0 = detail::expandGain("CartesianComputedTorque", "posturekp", gains_.posturekp, n, "the arm's dof");
    const Vec kv0 = detail::expandGain("CartesianComputedTorque", "posturekv", gains_.posturekv, n, "the arm's dof");
    tau0 += M * (kp0.cwiseProduct(gains_.posture - ctx.q) - kv0.cwiseProduct(ctx.qd));
  } else if (gains_.postureTrajectory) {
    const TrajectoryPoint p = gains_.postureTrajectory->at(ctx.t);
    if (p.position.size() != n)
      throw std::invalid_argument(cat("CartesianComputedTorque", ": the 'posture' trajectory has dimension ",
                                      p.position.size(), ", expected ", n, " (the arm's dof)"));
    const Vec kp0 = detail::expandGain("CartesianComputedTorque", "posturekp", gains_.posturekp, n, "the arm's dof");
    const Vec kv0 = detail::expandGain("CartesianComputedTorque", "posturekv", gains_.posturekv, n, "the arm's dof");
    tau0 += M * (p.acceleration + kp0.cwiseProduct(p.position - ctx.q) + kv0.cwiseProduct(p.velocity - ctx.qd));
  }
  return J.transpose() * F + NT * tau0;
}

// ---- Factories ---------------------------------------------------------------------------------

std::unique_ptr<Controller> makeInverseJacobian(const InverseJacobianGains& gains) {
  return std::make_unique<InverseJacobian>(gains);
}
std::unique_ptr<Controller> makeJacobianTranspose(const JacobianTransposeGains& gains) {
  return std::make_unique<JacobianTranspose>(gains);
}
std::unique_ptr<Controller> makeCartesianComputedTorque(const CartesianComputedTorqueGains& gains) {
  return std::make_unique<CartesianComputedTorque>(gains);
}

}  // namespace osclab
