// The controller's Model: a Simbody system of its own (no friction elements, no held forces),
// queried at the state given to setState().
#include "engine/model.hpp"

#include <cmath>
#include <limits>

#include "engine/simbody_system.hpp"

namespace osclab {

struct Model::Impl {
  std::unique_ptr<detail::SimbodySystem> sys;
  SimTK::State state;
  Vec q, qd;
};

Model::Model(const SystemDescription& description) : impl_(std::make_unique<Impl>()) {
  impl_->sys = detail::buildSystem(description, /*plantForces=*/false);
  impl_->state = impl_->sys->system.getDefaultState();
  const int n = impl_->sys->n;
  setState(Vec::Zero(n), Vec::Zero(n));
}

Model::~Model() = default;
Model::Model(Model&&) noexcept = default;
Model& Model::operator=(Model&&) noexcept = default;

const SystemDescription& Model::description() const { return impl_->sys->description; }
int Model::dof() const { return impl_->sys->n; }
int Model::taskDim() const { return impl_->sys->m; }

void Model::setState(const Vec& q, const Vec& qd) {
  const int n = impl_->sys->n;
  if (q.size() != n || qd.size() != n)
    throw std::invalid_argument(cat("Model '", name(description()), "': setState expects q and qd of size ", n,
                                    ", got ", q.size(), " and ", qd.size()));
  SimTK::State& s = impl_->state;
  SimTK::Vector& sq = s.updQ();
  SimTK::Vector& su = s.updU();
  for (int i = 0; i < n; ++i) {
    sq[i] = q[i];
    su[i] = qd[i];
  }
  impl_->q = q;
  impl_->qd = qd;
  impl_->sys->system.realize(s, SimTK::Stage::Velocity);
}

const Vec& Model::q() const { return impl_->q; }
const Vec& Model::qd() const { return impl_->qd; }

Mat Model::massMatrix() const { return detail::massMatrix(*impl_->sys, impl_->state); }
Vec Model::coriolisTimesQdot() const { return detail::coriolisTimesQdot(*impl_->sys, impl_->state); }
Vec Model::gravityTorque() const { return detail::gravityTorque(*impl_->sys, impl_->state); }

Vec Model::inverseDynamics(const Vec& qdd) const {
  if (qdd.size() != dof())
    throw std::invalid_argument(cat("Model::inverseDynamics: qdd must have ", dof(), " entries, got ", qdd.size()));
  return detail::inverseDynamics(*impl_->sys, impl_->state, qdd);
}

Vec Model::forwardDynamics(const Vec& tau) const {
  if (tau.size() != dof())
    throw std::invalid_argument(cat("Model::forwardDynamics: tau must have ", dof(), " entries, got ", tau.size()));
  return detail::forwardDynamics(*impl_->sys, impl_->state, tau);
}

Vec Model::frictionTorque() const { return detail::frictionTorque(*impl_->sys, impl_->state); }
Vec3 Model::endEffectorPosition() const { return detail::endEffectorPosition(*impl_->sys, impl_->state); }
Mat3 Model::endEffectorOrientation() const { return detail::endEffectorOrientation(*impl_->sys, impl_->state); }
Vec Model::taskPosition() const { return detail::taskPosition(*impl_->sys, impl_->state); }
Vec Model::taskVelocity() const { return detail::taskVelocity(*impl_->sys, impl_->state); }
Mat Model::jacobian() const { return detail::jacobian(*impl_->sys, impl_->state); }
Vec Model::jacobianDotTimesQdot() const { return detail::jacobianDotTimesQdot(*impl_->sys, impl_->state); }

Mat Model::taskInertia() const {
  const Mat J = jacobian();
  const Mat M = massMatrix();
  const Mat A = J * M.llt().solve(J.transpose());  // J M^-1 J^T (m x m), symmetric
  const Eigen::SelfAdjointEigenSolver<Mat> eig(A);
  const Vec& lambda = eig.eigenvalues();  // ascending
  if (!(lambda[0] > 1e-12 * lambda[lambda.size() - 1]))
    throw std::domain_error(cat("task inertia undefined: J M^-1 J^T is singular (eigenvalues ",
                                lambda[0], " .. ", lambda[lambda.size() - 1],
                                "): the arm is at a singularity"));
  return eig.eigenvectors() * lambda.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
}

double Model::manipulability() const { return detail::conditioning(jacobian()).manipulability; }
double Model::conditionNumber() const { return detail::conditioning(jacobian()).condition; }

std::vector<Vec3> Model::jointPositions() const { return detail::jointPositions(*impl_->sys, impl_->state); }

Vec3 orientationError(const Mat3& Rdesired, const Mat3& R) {
  return detail::rotationVector(Rdesired * R.transpose());
}

}  // namespace osclab
