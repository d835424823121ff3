#include "engine/controllers/kinematics.hpp"

#include <unsupported/Eigen/AutoDiff>

namespace osclab {
namespace {

void checkSize(const char* what, const ArmDescription& arm, const Vec& v) {
  if (v.size() != arm.dof())
    throw std::invalid_argument(cat(what, ": '", arm.name, "' has ", arm.dof(), " joints, got ",
                                    v.size(), " values"));
}

template <typename V>
Vec3 vee(const V& W) {  // skew part of W as a vector
  return Vec3(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1)));
}

}  // namespace

Vec3 forwardKinematicsPosition(const ArmDescription& arm, const Vec& q) {
  checkSize("forwardKinematicsPosition", arm, q);
  Vec3 p;
  Mat3 R;
  forwardKinematics<double>(arm, q, p, R);
  return p;
}

Mat jacobianAutoDiff(const ArmDescription& arm, const Vec& q) {
  checkSize("jacobianAutoDiff", arm, q);
  using AD = Eigen::AutoDiffScalar<Vec>;  // one derivative direction per joint
  const int n = arm.dof();
  Eigen::Matrix<AD, Eigen::Dynamic, 1> qa(n);
  for (int i = 0; i < n; ++i) qa[i] = AD(q[i], n, i);
  Eigen::Matrix<AD, 3, 1> p;
  Eigen::Matrix<AD, 3, 3> R;
  forwardKinematics<AD>(arm, qa, p, R);
  Mat J(arm.taskDim(), n);
  const int linear = arm.task == TaskSpace::Planar ? 2 : 3;
  for (int r = 0; r < linear; ++r) J.row(r) = p[r].derivatives().transpose();
  if (arm.task == TaskSpace::Pose) {
    Mat3 Rv;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Rv(r, c) = R(r, c).value();
    for (int i = 0; i < n; ++i) {
      Mat3 dR;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) dR(r, c) = R(r, c).derivatives()[i];
      J.block<3, 1>(3, i) = vee(dR * Rv.transpose());
    }
  }
  return J;
}

Vec jacobianDotTimesQdotAutoDiff(const ArmDescription& arm, const Vec& q, const Vec& qd) {
  checkSize("jacobianDotTimesQdotAutoDiff", arm, q);
  checkSize("jacobianDotTimesQdotAutoDiff", arm, qd);
  // Second derivative in t of the kinematics along q(t) = q + qd t, by an AD scalar of AD scalars:
  // value().derivatives() and derivatives().value() are first derivatives,
  // derivatives().derivatives() the second.
  using D1 = Eigen::Matrix<double, 1, 1>;
  using Inner = Eigen::AutoDiffScalar<D1>;
  using Outer = Eigen::AutoDiffScalar<Eigen::Matrix<Inner, 1, 1>>;
  const int n = arm.dof();
  Eigen::Matrix<Outer, Eigen::Dynamic, 1> qt(n);
  for (int i = 0; i < n; ++i)
    qt[i] = Outer(Inner(q[i], D1(qd[i])), Eigen::Matrix<Inner, 1, 1>(Inner(qd[i], D1(0.0))));
  Eigen::Matrix<Outer, 3, 1> p;
  Eigen::Matrix<Outer, 3, 3> R;
  forwardKinematics<Outer>(arm, qt, p, R);
  auto second = [](const Outer& s) { return s.derivatives()[0].derivatives()[0]; };
  Vec out(arm.taskDim());
  const int linear = arm.task == TaskSpace::Planar ? 2 : 3;
  for (int r = 0; r < linear; ++r) out[r] = second(p[r]);
  if (arm.task == TaskSpace::Pose) {
    Mat3 Rv, Rdd;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Rv(r, c) = R(r, c).value().value(), Rdd(r, c) = second(R(r, c));
    // omega = vee(Rdot R^T); d omega/dt = vee(Rddot R^T + Rdot Rdot^T) and the last is symmetric.
    out.tail<3>() = vee(Rdd * Rv.transpose());
  }
  return out;
}

}  // namespace osclab
