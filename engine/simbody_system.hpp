// Internal to the engine (included by engine/*.cpp only): the Simbody system built from a
// SystemDescription, shared by the plant (simulation.cpp) and the controller's Model (model.cpp),
// and the dynamics queries evaluated on it. This is the only header that includes Simbody.
#pragma once

// See engine/CMakeLists.txt: SimTK::StateImpl's layout depends on NDEBUG, and Debian's library
// is built without it.
#ifdef NDEBUG
#error "engine sources that include Simbody must be compiled without NDEBUG (see engine/CMakeLists.txt)"
#endif

#include <Simbody.h>

#include <memory>
#include <vector>

#include "engine/arm.hpp"

namespace osclab::detail {

/// Coulomb friction is smoothed as tau = -Fc tanh(qd / coulombVelocityScale): the sign function
/// is discontinuous at qd = 0, which makes an error-controlled integrator shrink its step to
/// nothing (or chatter) whenever a joint stops. Below 1e-3 rad/s the friction acts as a stiff
/// viscous damper Fc / 1e-3; above about 3e-3 rad/s it is Coulomb's law to within 0.5%.
constexpr double coulombVelocityScale = 1e-3;  // [rad/s] (or [m/s] for the slider)

/// A MultibodySystem built from a description. Subsystems refer to the system by address, so
/// this object is neither copied nor moved: hold it by unique_ptr.
struct SimbodySystem {
  SystemDescription description;
  bool isSpring = false;            // SpringMassDamper: one Slider along ground x
  int n = 0;                        // mobilities
  int m = 0;                        // task rows

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter;
  SimTK::GeneralForceSubsystem forces;
  SimTK::Force::Gravity gravity;
  SimTK::Force::DiscreteForces held;   // plant only: held joint torques and the disturbance
  bool hasHeldForces = false;
  std::vector<SimTK::MobilizedBody> bodies;  // bodies[i] moves with joint i (0-based)
  SimTK::Vec3 endEffector{0};              // station on the last body

  SimbodySystem() : matter(system), forces(system) {}
  SimbodySystem(const SimbodySystem&) = delete;
  SimbodySystem& operator=(const SimbodySystem&) = delete;

  const SimTK::MobilizedBody& lastBody() const { return bodies.back(); }
};

/// Builds the system of a (validated) description, topology realized.
/// plantForces = true: also the joint damping and Coulomb friction (or the spring-mass-damper's
/// own force -b xd - q x^3) and the DiscreteForces element that holds the applied torques. The
/// controller's Model is built without them: its M, C qd and g come from matter and gravity alone.
std::unique_ptr<SimbodySystem> buildSystem(const SystemDescription& description, bool plantForces);

// ---- Conversions ---------------------------------------------------------------------------
inline SimTK::Vec3 toSimTK(const Vec3& v) { return SimTK::Vec3(v.x(), v.y(), v.z()); }
inline Vec3 toEigen(const SimTK::Vec3& v) { return Vec3(v[0], v[1], v[2]); }
inline Mat3 toEigen(const SimTK::Mat33& R) {
  Mat3 out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = R(i, j);
  return out;
}
inline SimTK::Mat33 toSimTK(const Mat3& R) {
  SimTK::Mat33 out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = R(i, j);
  return out;
}
inline Vec toEigen(const SimTK::Vector& v) {
  Vec out(v.size());
  for (int i = 0; i < v.size(); ++i) out[i] = v[i];
  return out;
}
inline void toSimTK(const Vec& v, SimTK::Vector& out) {
  out.resize(static_cast<int>(v.size()));
  for (int i = 0; i < v.size(); ++i) out[i] = v[i];
}
inline Mat toEigen(const SimTK::Matrix& A) {
  Mat out(A.nrow(), A.ncol());
  for (int i = 0; i < A.nrow(); ++i)
    for (int j = 0; j < A.ncol(); ++j) out(i, j) = A(i, j);
  return out;
}

// ---- Queries at a state realized to Velocity (see engine/model.hpp for their meaning) -------
Mat massMatrix(const SimbodySystem& sys, const SimTK::State& s);
Vec coriolisTimesQdot(const SimbodySystem& sys, const SimTK::State& s);
Vec gravityTorque(const SimbodySystem& sys, const SimTK::State& s);
Vec inverseDynamics(const SimbodySystem& sys, const SimTK::State& s, const Vec& qdd);
Vec forwardDynamics(const SimbodySystem& sys, const SimTK::State& s, const Vec& tau);
Vec frictionTorque(const SimbodySystem& sys, const SimTK::State& s);
Vec3 endEffectorPosition(const SimbodySystem& sys, const SimTK::State& s);
Mat3 endEffectorOrientation(const SimbodySystem& sys, const SimTK::State& s);
Vec taskPosition(const SimbodySystem& sys, const SimTK::State& s);
Vec taskVelocity(const SimbodySystem& sys, const SimTK::State& s);
Mat jacobian(const SimbodySystem& sys, const SimTK::State& s);
Vec jacobianDotTimesQdot(const SimbodySystem& sys, const SimTK::State& s);
std::vector<Vec3> jointPositions(const SimbodySystem& sys, const SimTK::State& s);

/// Manipulability sqrt(det(J J^T)) and condition number sigma_max / sigma_min of J from one SVD.
struct JacobianConditioning {
  double manipulability = 0;
  double condition = 0;
};
JacobianConditioning conditioning(const Mat& J);

/// Rotation vector (axis * angle, angle in [0, pi]) of a rotation matrix.
Vec3 rotationVector(const Mat3& R);
/// Rotation matrix of a rotation vector (Rodrigues).
Mat3 rotationFromVector(const Vec3& v);

}  // namespace osclab::detail
