// A dynamics model: the robot as a controller sees it. Built (in Simbody) from its own
// description, which may differ from the plant's on purpose. Every query is evaluated at the
// state last given to setState(); controllers receive a Model already set to the measurement.
#pragma once

#include <memory>

#include "engine/arm.hpp"

namespace osclab {

class Model {
 public:
  explicit Model(const SystemDescription& description);  // validates; throws std::invalid_argument
  ~Model();
  Model(Model&&) noexcept;
  Model& operator=(Model&&) noexcept;
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const SystemDescription& description() const;
  int dof() const;      // n
  int taskDim() const;  // m: rows of jacobian()

  /// Sets (q, qd) and realizes the model to Velocity. Sizes must be n; throws otherwise.
  void setState(const Vec& q, const Vec& qd);
  const Vec& q() const;
  const Vec& qd() const;

  // Joint space: M(q) qdd + C(q,qd) qd + g(q) = tau (friction and damping excluded).
  Mat massMatrix() const;                       // M(q) (n x n)
  Vec coriolisTimesQdot() const;                // C(q,qd) qd (n)
  Vec gravityTorque() const;                    // g(q) = dV/dq (n): the torque that holds the arm still
  Vec inverseDynamics(const Vec& qdd) const;    // M qdd + C qd + g (n)
  Vec forwardDynamics(const Vec& tau) const;    // qdd = M^-1 (tau - C qd - g) (n)
  Vec frictionTorque() const;                   // damping and Coulomb friction the model knows of, as a torque opposing qd (n)

  // Task space (rows as in TaskSpace; for the spring-mass-damper x = q, J = [1]).
  Vec3 endEffectorPosition() const;             // the end-effector point in ground (z = 0 for planar arms)
  Mat3 endEffectorOrientation() const;          // R of the last link frame in ground (spatial arms)
  Vec taskPosition() const;                     // x (m); Pose: position, then the rotation vector of R
  Vec taskVelocity() const;                     // xdot = J qd (m)
  Mat jacobian() const;                         // J (m x n); Pose: linear rows first
  Vec jacobianDotTimesQdot() const;             // Jdot qd (m)
  Mat taskInertia() const;                      // Lambda = (J M^-1 J^T)^-1 (m x m); throws std::domain_error when singular
  double manipulability() const;                // w = sqrt(det(J J^T))
  double conditionNumber() const;               // sigma_max / sigma_min of J (inf at a singularity)

  /// All link-frame origins and the end-effector point in ground, base first: for drawing the arm.
  std::vector<Vec3> jointPositions() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Orientation error of R against Rdesired as a rotation vector in ground: the axis-angle of
/// Rdesired R^T. Used as the angular rows of a Pose task error, beside xd - x for position.
Vec3 orientationError(const Mat3& Rdesired, const Mat3& R);

}  // namespace osclab
