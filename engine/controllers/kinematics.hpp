// Forward kinematics of an ArmDescription written once, templated on the scalar type, and its
// forward-mode automatic differentiation (Eigen's unsupported AutoDiff module): J and Jdot qd
// without Simbody (the third source of Jdot qd of the Cartesian computed-torque law, section 5).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "engine/arm.hpp"

namespace osclab {

/// Tip position p and last-link orientation R of the chain at q (ground frame):
///   R_0 = 1, o_0 = 0;  for link i:  o_i = o_{i-1} + R_{i-1} parentOffset_i,
///   R_i = R_{i-1} parentRotation_i Rot(axis_i / |axis_i|, q_i);     p = o_n + R_n endEffector,
/// Rot(a, t) = 1 + sin t [a]x + (1 - cos t) [a]x^2 (Rodrigues). Any scalar type with sin, cos,
/// + and * works (double, Eigen::AutoDiffScalar, nested AutoDiffScalar).
template <typename S>
void forwardKinematics(const ArmDescription& arm, const Eigen::Matrix<S, Eigen::Dynamic, 1>& q,
                       Eigen::Matrix<S, 3, 1>& p, Eigen::Matrix<S, 3, 3>& R) {
  using std::cos;
  using std::sin;
  using V3 = Eigen::Matrix<S, 3, 1>;
  using M3 = Eigen::Matrix<S, 3, 3>;
  R = M3::Identity();
  V3 o = V3::Zero();
  for (std::size_t i = 0; i < arm.links.size(); ++i) {
    const Link& l = arm.links[i];
    o += R * l.parentOffset.template cast<S>();
    const Vec3 a = l.axis.normalized();
    Mat3 K;  // [a]x
    K << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
    const Mat3 K2 = K * K;
    const S st = sin(q[static_cast<int>(i)]), vt = S(1.0) - cos(q[static_cast<int>(i)]);
    M3 rot;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rot(r, c) = S((r == c) ? 1.0 : 0.0) + st * K(r, c) + vt * K2(r, c);
    const M3 fixed = l.parentRotation.template cast<S>();
    R = (R * fixed).eval();
    R = (R * rot).eval();
  }
  p = o + R * arm.endEffector.template cast<S>();
}

/// Tip position (double) by the templated chain: an oracle independent of Simbody.
Vec3 forwardKinematicsPosition(const ArmDescription& arm, const Vec& q);

/// J (taskDim x n) by forward-mode AD of forwardKinematics: the linear rows are dp/dq; for
/// TaskSpace::Pose the angular rows are vee(dR/dq_i R^T), linear rows first.
Mat jacobianAutoDiff(const ArmDescription& arm, const Vec& q);

/// Jdot qd (taskDim) by nested forward-mode AD along q(t) = q + qd t (so qdd = 0):
/// linear rows d^2 p / dt^2, angular rows vee(skew(Rddot R^T)) (= d omega / dt).
Vec jacobianDotTimesQdotAutoDiff(const ArmDescription& arm, const Vec& q, const Vec& qd);

}  // namespace osclab
