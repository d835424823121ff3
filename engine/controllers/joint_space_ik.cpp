// The joint-based architecture of section 3: inverse kinematics, J^-1 for the rates, joint
// computed torque.
#include "engine/controllers/joint_space_ik.hpp"

#include <cmath>

#include "engine/controllers/computed_torque.hpp"
#include "engine/controllers/jdot.hpp"

namespace osclab {
namespace {

constexpr double kPi = 3.14159265358979323846;
const char* const kName = "JointSpaceIK";

/// The planar two-link arm of theory.md: joints about z, no fixed rotations, the elbow at
/// (l1, 0, 0) in link 1 and the tip at (l2, 0, 0) in link 2. Fills the lengths and the base.
bool isPlanarTwoLink(const SystemDescription& description, double& l1, double& l2, Vec3& base) {
  const auto* arm = std::get_if<ArmDescription>(&description);
  if (!arm || arm->dof() != 2 || arm->task != TaskSpace::Planar) return false;
  for (const Link& l : arm->links) {
    const Vec3 a = l.axis.normalized();
    if (std::abs(a.z() - 1) > 1e-12 || !l.parentRotation.isIdentity(1e-12)) return false;
  }
  const Vec3& elbow = arm->links[1].parentOffset;
  const Vec3& tip = arm->endEffector;
  if (elbow.x() <= 0 || elbow.y() != 0 || elbow.z() != 0 || tip.x() <= 0 || tip.y() != 0 || tip.z() != 0)
    return false;
  l1 = elbow.x();
  l2 = tip.x();
  base = arm->links[0].parentOffset;
  return true;
}

/// Nearest angle to `reference` among angle + 2 pi k.
double unwrapTo(double angle, double reference) {
  return angle + 2 * kPi * std::round((reference - angle) / (2 * kPi));
}

}  // namespace

JointSpaceIK::JointSpaceIK(const JointSpaceIKGains& gains) : gains_(gains) {
  detail::checkGain(kName, "kp", gains.kp);
  detail::checkGain(kName, "kv", gains.kv);
  detail::checkSingularityHandling(kName, gains.singularity);
  if (gains.ikIterations < 1)
    throw std::invalid_argument(cat(kName, ": 'ikIterations' must be >= 1, got ", gains.ikIterations));
  detail::checkScalarGain(kName, "ikTolerance", gains.ikTolerance, true);
  using A = JointSpaceIKGains::Acceleration;
  if (gains.acceleration != A::Analytic && gains.acceleration != A::NumericalDifference)
    throw std::invalid_argument(cat(kName, ": unknown 'acceleration' ", static_cast<int>(gains.acceleration)));
}

void JointSpaceIK::reset() {
  ik_.reset();  // the next run may bring another description
  hasPrevious_ = false;
  qdPrevious_.resize(0);
  qPrevious_.resize(0);
  singularity_.reset();
  ikFailing_ = false;
}

Vec JointSpaceIK::inverseKinematics(const Model& model, const Vec& x, const Vec& guess, bool& reached) {
  const int n = model.dof(), m = model.taskDim();
  if (x.size() != m)
    throw std::invalid_argument(cat(kName, ": desired x has ", x.size(), " values, expected ", m));
  if (guess.size() != n)
    throw std::invalid_argument(cat(kName, ": IK guess has ", guess.size(), " values, expected ", n));
  double l1, l2;
  Vec3 base;
  if (isPlanarTwoLink(model.description(), l1, l2, base)) {
    const double dx = x[0] - base.x(), dy = x[1] - base.y();
    double c2 = (dx * dx + dy * dy - l1 * l1 - l2 * l2) / (2 * l1 * l2);
    reached = std::abs(c2) <= 1;
    c2 = std::max(-1.0, std::min(1.0, c2));  // out of reach: the arm points at the target
    const double s2 = (gains_.elbowUp ? -1.0 : 1.0) * std::sqrt(1 - c2 * c2);
    const double q2 = std::atan2(s2, c2);
    const double q1 = std::atan2(dy, dx) - std::atan2(l2 * s2, l1 + l2 * c2);
    Vec q(2);
    q << unwrapTo(q1, guess[0]), unwrapTo(q2, guess[1]);
    return q;
  }
  // Damped least squares from the guess; lambda small enough for near-Newton convergence,
  // large enough to keep the steps finite at a singular iterate.
  detail::ensurePrivateModel(ik_, model);
  const double lambda2 = 1e-8;
  Vec q = guess, best = guess;
  double bestError = INFINITY;
  const Vec zero = Vec::Zero(n);
  for (int it = 0; it <= gains_.ikIterations; ++it) {
    ik_->setState(q, zero);
    const Vec e = detail::taskError(*ik_, x);
    const double err = e.norm();
    if (err < bestError) bestError = err, best = q;
    if (err <= gains_.ikTolerance || it == gains_.ikIterations) break;
    const Mat J = ik_->jacobian();
    Vec step = J.transpose() * (J * J.transpose() + lambda2 * Mat::Identity(m, m)).ldlt().solve(e);
    const double norm = step.norm();
    if (norm > 0.5) step *= 0.5 / norm;  // no jumps to another branch from a bad iterate
    q += step;
  }
  reached = bestError <= gains_.ikTolerance;
  return best;
}

Vec JointSpaceIK::torque(const ControlContext& ctx) {
  const Model& model = ctx.model;
  const int n = model.dof(), m = model.taskDim();
  const Vec kp = detail::expandGain(kName, "kp", gains_.kp, n, "the arm's dof");
  const Vec kv = detail::expandGain(kName, "kv", gains_.kv, n, "the arm's dof");
  const detail::TaskTarget d = detail::taskTarget(kName, ctx.desired, m);
  detail::ensurePrivateModel(ik_, model);

  // q_d = f^-1(x_d), continued from the previous sample's solution (the measurement at the first).
  bool reached = false;
  const Vec qDesired = inverseKinematics(model, d.x, qPrevious_.size() ? qPrevious_ : ctx.q, reached);
  if (!reached && !ikFailing_)
    ctx.report("ik_failed", cat(kName, ": x_d not reached by inverse kinematics (out of reach or not converged); the closest q is used"));
  ikFailing_ = !reached;

  // qd_d = J^-1(q_d) xd_d
  ik_->setState(qDesired, Vec::Zero(n));
  const detail::RobustInverse Jinv = detail::invertJacobian(ik_->jacobian(), gains_.singularity);
  singularity_.update(ctx, kName, Jinv);
  const Vec qdDesired = Jinv.inverse * d.xd;

  Vec qddDesired;
  if (gains_.acceleration == JointSpaceIKGains::Acceleration::Analytic) {
    // qdd_d = J^-1 (xdd_d - Jdot(q_d, qd_d) qd_d), Jdot from the private model at (q_d, qd_d)
    ik_->setState(qDesired, qdDesired);
    qddDesired = Jinv.inverse * (d.xdd - ik_->jacobianDotTimesQdot());
  } else {
    // Backward difference of qd_d over the last sample period: lags by half a period.
    const double dt = ctx.t - tPrevious_;
    qddDesired = hasPrevious_ && dt > 0 ? Vec((qdDesired - qdPrevious_) / dt) : Vec(Vec::Zero(n));
  }
  hasPrevious_ = true;
  tPrevious_ = ctx.t;
  qdPrevious_ = qdDesired;
  qPrevious_ = qDesired;
  return computedTorque(model, ctx.q, ctx.qd, qDesired, qdDesired, qddDesired, kp, kv);
}

std::unique_ptr<Controller> makeJointSpaceIK(const JointSpaceIKGains& gains) {
  return std::make_unique<JointSpaceIK>(gains);
}

}  // namespace osclab
