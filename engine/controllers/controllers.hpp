// The controller family of the lecture notes "Operational Space Control" (Henshaw, Carignan).
// Each controller implements osclab::Controller and sees the robot only through ctx.model.
// Gains are diagonal, given as vectors (one entry per joint or task coordinate); a gain vector of
// size 1 is broadcast. Constructors check sizes, signs and finiteness and throw
// std::invalid_argument ("JointComputedTorque: 'kp' must be finite and >= 0, got -1 at index 2").
// The control laws are written in the doc comments of the classes in the engine/controllers/*.hpp
// headers that implement them; this header gathers the gain structs and factories.
#pragma once

#include <memory>

#include "engine/controller.hpp"
#include "engine/orientation.hpp"
#include "engine/trajectory.hpp"

namespace osclab {

/// How a singular J (or an undefined Lambda) is handled.
struct SingularityHandling {
  enum class Method {
    None,                // plain inverse; at a singularity the event is reported and the torque is zero
    DampedLeastSquares,  // J* = J^T (J J^T + lambda^2 I)^-1, lambda from the manipulability schedule
    Truncation,          // Lambda from the eigen-decomposition of J M^-1 J^T, small eigenvalues dropped
    ConditionClamp,      // eigenvalues of J M^-1 J^T (singular values of J) raised to e_max / maxCondition
  } method = Method::None;
  double maxDamping = 0.05;       // lambda_max [m]: lambda^2 = lambda_max^2 (1 - (w / w0)^2) for w < w0
  double threshold = 0.05;        // w0, the manipulability below which damping starts
  double eigenvalueFloor = 1e-6;  // Truncation: eigenvalues of J M^-1 J^T below this are dropped
  double maxCondition = 1e5;      // ConditionClamp: the largest condition number of J M^-1 J^T (of J) allowed
};

/// Where Jdot qd comes from in the Cartesian computed-torque law.
enum class JdotSource {
  Simbody,           // the model's analytic bias term (calcBiasForStationJacobian)
  FiniteDifference,  // (J(q + qd h) - J(q)) qd / h, central, h = 1e-6 s
  AutoDiff,          // forward-mode automatic differentiation of the forward kinematics
};

/// Section 1: f = alpha f' + beta, alpha = m, beta = b xd + q x^3, f' = xdd_d + kv ed + kp e.
struct AlphaBetaGains { double kp = 100, kv = 20; };

/// tau = Kp (q_d - q) + Kv (qd_d - qd) [+ g(q)].
struct JointPDGains { Vec kp, kv; bool gravityCompensation = false; };

/// Eq. 2: tau = M(q) (qdd_d + Kv (qd_d - qd) + Kp (q_d - q)) + C(q,qd) qd + g(q).
struct ComputedTorqueGains { Vec kp, kv; };

/// Section 3: x_d -> inverse kinematics -> q_d, qd_d = J^-1(q_d) xd_d, qdd_d (differenced or
/// analytic: J^-1 (xdd_d - Jdot(q_d) qd_d)), then joint computed torque.
struct JointSpaceIKGains {
  Vec kp, kv;
  bool elbowUp = true;                 // two-link analytic IK branch (q2 < 0 is elbow up)
  enum class Acceleration { Analytic, NumericalDifference } acceleration = Acceleration::Analytic;
  int ikIterations = 100;              // damped least-squares IK (arms other than the two-link)
  double ikTolerance = 1e-12;          // [m]
  SingularityHandling singularity;
};

/// Section 4.1: tau = Kp J^-1 (x_d - x) + Kv J^-1 (xd_d - xdot) - D qd [+ g(q)].
struct InverseJacobianGains {
  Vec kp, kv;                          // act on joint-space errors obtained through J^-1
  Vec jointDamping;                    // D (size n or 1), may be empty
  bool gravityCompensation = true;
  SingularityHandling singularity;
};

/// Section 4.2: F = K (x_d - x) - D xdot, tau = J^T F [- Dq qd] [+ g(q)].
struct JacobianTransposeGains {
  Vec stiffness, damping;              // K [N/m], D [N s/m] (task)
  Vec jointDamping;                    // Dq [N m s/rad] (joints), may be empty
  bool gravityCompensation = false;
};

/// Section 5: F = Hx F' + Cx + Ex, F' = xdd_d + Kv (xd_d - xdot) + Kp (x_d - x), tau = J^T F,
/// in the general form Lambda = (J M^-1 J^T)^-1, mu = Jbar^T C qd - Lambda Jdot qd, p = Jbar^T g
/// and, for a redundant arm, tau += N^T tau0 with N^T = I - J^T Jbar^T and
/// tau0 = M (Kp0 (q_posture - q) - Kv0 qd) + C qd + E (dynamically consistent posture control;
/// C qd + E alone without a posture: see cartesian_computed_torque.hpp for why).
struct CartesianComputedTorqueGains {
  Vec kp, kv;
  JdotSource jdot = JdotSource::Simbody;
  SingularityHandling singularity;
  Vec posture;                         // q_posture (n); empty = no null-space control
  /// Or a joint trajectory for the posture: tau0 = M (qdd_p + Kp0 (q_p - q) + Kv0 (qd_p - qd)) + C qd + E.
  TrajectoryPtr postureTrajectory;
  Vec posturekp, posturekv;            // Kp0, Kv0
  OrientationError orientation = OrientationError::RotationVector;  // the angular rows of x_d - x (pose tasks)
  Vec directions;                      // the task rows controlled (1) and left to the null space (0); empty = all
};

std::unique_ptr<Controller> makeAlphaBeta(const AlphaBetaGains& gains);
std::unique_ptr<Controller> makeJointPD(const JointPDGains& gains);
std::unique_ptr<Controller> makeComputedTorque(const ComputedTorqueGains& gains);
std::unique_ptr<Controller> makeJointSpaceIK(const JointSpaceIKGains& gains);
std::unique_ptr<Controller> makeInverseJacobian(const InverseJacobianGains& gains);
std::unique_ptr<Controller> makeJacobianTranspose(const JacobianTransposeGains& gains);
std::unique_ptr<Controller> makeCartesianComputedTorque(const CartesianComputedTorqueGains& gains);

/// Jdot qd of `model` at its current state, from the chosen source (for tests and lab 06).
Vec jacobianDotTimesQdot(const Model& model, JdotSource source);

}  // namespace osclab
