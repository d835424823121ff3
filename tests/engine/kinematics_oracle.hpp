// Independent forward kinematics of a serial arm, straight from the description (no Simbody):
// the oracle for positions, orientations, potential and (by finite differences) kinetic energy.
// Frame of link i: R_i = R_{i-1} parentRotation_i Rot(axis_i, q_i), p_i = p_{i-1} + R_{i-1} parentOffset_i.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "engine/arm.hpp"

namespace osclab::test {

struct Frame {
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
};

inline std::vector<Frame> linkFrames(const ArmDescription& arm, const Eigen::VectorXd& q) {
  std::vector<Frame> frames;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < arm.dof(); ++i) {
    const Link& l = arm.links[i];
    p = p + R * l.parentOffset;
    R = R * l.parentRotation * Eigen::AngleAxisd(q[i], l.axis.normalized()).toRotationMatrix();
    frames.push_back({R, p});
  }
  return frames;
}

inline Eigen::Vector3d tipPosition(const ArmDescription& arm, const Eigen::VectorXd& q) {
  const Frame f = linkFrames(arm, q).back();
  return f.p + f.R * arm.endEffector;
}

/// V(q) = -sum_i m_i g . c_i, c_i the centre of mass of link i in ground.
inline double potentialEnergy(const ArmDescription& arm, const Eigen::VectorXd& q) {
  const auto frames = linkFrames(arm, q);
  double V = 0;
  for (int i = 0; i < arm.dof(); ++i) {
    const Eigen::Vector3d c = frames[i].p + frames[i].R * arm.links[i].com;
    V -= arm.links[i].mass * arm.gravity.dot(c);
  }
  return V;
}

/// Angular velocity w from Rdot R^T = [w]x, Rdot by a central difference.
inline Eigen::Vector3d angularVelocity(const Eigen::Matrix3d& Rminus, const Eigen::Matrix3d& Rplus,
                                       const Eigen::Matrix3d& R, double twoH) {
  const Eigen::Matrix3d W = (Rplus - Rminus) / twoH * R.transpose();
  return Eigen::Vector3d(W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1)) / 2;
}

/// T = sum_i 1/2 m_i |v_ci|^2 + 1/2 w_i^T (R_i I_i R_i^T) w_i, the velocities by central
/// differences of the kinematics along q + qd t (truncation error O(h^2)).
inline double kineticEnergy(const ArmDescription& arm, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                            double h = 1e-5) {
  const auto f0 = linkFrames(arm, q), fm = linkFrames(arm, q - h * qd), fp = linkFrames(arm, q + h * qd);
  double T = 0;
  for (int i = 0; i < arm.dof(); ++i) {
    const Link& l = arm.links[i];
    const Eigen::Vector3d cm = fm[i].p + fm[i].R * l.com, cp = fp[i].p + fp[i].R * l.com;
    const Eigen::Vector3d v = (cp - cm) / (2 * h);
    const Eigen::Vector3d w = angularVelocity(fm[i].R, fp[i].R, f0[i].R, 2 * h);
    T += 0.5 * l.mass * v.squaredNorm() + 0.5 * w.dot(f0[i].R * l.inertia * f0[i].R.transpose() * w);
  }
  return T;
}

}  // namespace osclab::test
