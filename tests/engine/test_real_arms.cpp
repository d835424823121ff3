// The arms after the Franka Emika Panda and the UR5e against their published DH tables (a small
// DH product written here, apart from engine/arm.cpp's conversion), the rank of J at the named
// singular poses, M symmetric positive definite and equal to the Hessian of the kinetic energy,
// and the published masses and limits.
#include <cmath>
#include <random>

#include "engine/model.hpp"
#include "kinematics_oracle.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using osclab::test::WithinAbsMatrix;

namespace {

constexpr double pi = 3.14159265358979323846;
using Mat4 = Eigen::Matrix4d;

Mat4 rotX(double a) {
  Mat4 T = Mat4::Identity();
  T.block<3, 3>(0, 0) = Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix();
  return T;
}
Mat4 rotZ(double a) {
  Mat4 T = Mat4::Identity();
  T.block<3, 3>(0, 0) = Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix();
  return T;
}
Mat4 transX(double a) {
  Mat4 T = Mat4::Identity();
  T(0, 3) = a;
  return T;
}
Mat4 transZ(double d) {
  Mat4 T = Mat4::Identity();
  T(2, 3) = d;
  return T;
}

/// Franka's modified DH table (a_{i-1}, d_i, alpha_{i-1}), then the flange 0.107 m along z7:
/// T = prod_i Rot_x(alpha_{i-1}) Trans_x(a_{i-1}) Rot_z(q_i) Trans_z(d_i) * Trans_z(0.107).
Mat4 pandaFlange(const Vec& q) {
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[7] = {0, -pi / 2, pi / 2, pi / 2, -pi / 2, pi / 2, pi / 2};
  Mat4 T = Mat4::Identity();
  for (int i = 0; i < 7; ++i) T = T * rotX(alpha[i]) * transX(a[i]) * rotZ(q[i]) * transZ(d[i]);
  return T * transZ(0.107);
}

/// UR's standard DH table: T = prod_i Rot_z(q_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i).
Mat4 ur5eFlange(const Vec& q) {
  const double a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  const double alpha[6] = {pi / 2, 0, 0, pi / 2, -pi / 2, 0};
  Mat4 T = Mat4::Identity();
  for (int i = 0; i < 6; ++i) T = T * rotZ(q[i]) * transZ(d[i]) * transX(a[i]) * rotX(alpha[i]);
  return T;
}

struct RealArm {
  std::string label;
  ArmDescription arm;
  Mat4 (*flange)(const Vec&);
  double publishedMass;               // the sum of the published link masses [kg]
  std::vector<std::string> singular;  // poses where J (6 x n) loses rank
  std::vector<std::string> regular;
};

std::vector<RealArm> realArms() {
  return {
      // Gaz et al. 2019, tables VIII-IX: 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 +
      // 1.666555 + 0.735522.
      {"panda", pandaArm(), pandaFlange, 16.062132, {"zero", "elbow_singular", "wrist_singular"}, {"ready"}},
      // UR's DH article: 3.761 + 8.058 + 2.846 + 1.37 + 1.3 + 0.365.
      {"ur5e", ur5eArm(), ur5eFlange, 17.7, {"zero", "wrist_singular", "elbow_singular", "shoulder_singular"},
       {"ready"}},
  };
}

std::vector<Vec> randomConfigurations(int n, int count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(-pi, pi);
  std::vector<Vec> out;
  for (int k = 0; k < count; ++k) {
    Vec q(n);
    for (int i = 0; i < n; ++i) q[i] = angle(rng);
    out.push_back(q);
  }
  return out;
}

Vec singularValues(const Mat& J) { return Eigen::JacobiSVD<Mat>(J).singularValues(); }

}  // namespace

TEST_CASE("real arms: the flange pose matches the published DH table", "[model][real_arms]") {
  for (const RealArm& c : realArms()) {
    CAPTURE(c.label);
    Model model(c.arm);
    std::vector<Vec> qs = randomConfigurations(c.arm.dof(), 10, 7);
    for (const auto& [name, q] : c.arm.poses) qs.push_back(q);
    for (const Vec& q : qs) {
      CAPTURE(q.transpose());
      model.setState(q, Vec::Zero(q.size()));
      const Mat4 T = c.flange(q);
      CHECK_THAT(Mat(model.endEffectorPosition()), WithinAbsMatrix(T.block<3, 1>(0, 3), 1e-12));
      CHECK_THAT(Mat(model.endEffectorOrientation()), WithinAbsMatrix(T.block<3, 3>(0, 0), 1e-12));
    }
  }
}

TEST_CASE("real arms: J loses rank at the named singular poses and only there", "[model][real_arms]") {
  for (const RealArm& c : realArms()) {
    CAPTURE(c.label);
    Model model(c.arm);
    for (const std::string& pose : c.singular) {
      CAPTURE(pose);
      model.setState(c.arm.poses.at(pose), Vec::Zero(c.arm.dof()));
      const Vec s = singularValues(model.jacobian());
      // Exact singularities: sigma_min is round-off of J's entries (~1e-16 of sigma_max ~ 2).
      CHECK(s[5] < 1e-12 * s[0]);
      // A named *_singular pose is one singularity, not two at once: J loses one rank only (the
      // UR5e's zero pose is elbow and wrist singular, and says so).
      if (pose.size() > 9 && pose.compare(pose.size() - 9, 9, "_singular") == 0) CHECK(s[4] > 1e-2 * s[0]);
      CHECK(std::isinf(model.conditionNumber()));
      CHECK_THROWS_AS(model.taskInertia(), std::domain_error);
    }
    for (const std::string& pose : c.regular) {
      CAPTURE(pose);
      model.setState(c.arm.poses.at(pose), Vec::Zero(c.arm.dof()));
      const Vec s = singularValues(model.jacobian());
      CHECK(s[5] > 0.1);
      CHECK(model.conditionNumber() < 20);
    }
  }
}

TEST_CASE("panda: the elbow and wrist singularities and the ready pose lie inside Franka's joint limits",
          "[model][real_arms]") {
  const ArmDescription arm = pandaArm();
  for (const char* pose : {"ready", "elbow_singular", "wrist_singular"}) {
    CAPTURE(pose);
    const Vec& q = arm.poses.at(pose);
    for (int i = 0; i < arm.dof(); ++i) {
      CAPTURE(i + 1);
      CHECK(q[i] > arm.links[i].lowerLimit);
      CHECK(q[i] < arm.links[i].upperLimit);
    }
  }
  // The upright pose is the exception: q4 = 0 lies past joint 4's upper limit of -0.0698 rad.
  CHECK(arm.poses.at("zero")[3] > arm.links[3].upperLimit);
}

TEST_CASE("real arms: M is symmetric positive definite and the Hessian of the kinetic energy; g = dV/dq",
          "[model][real_arms][fd]") {
  for (const RealArm& c : realArms()) {
    CAPTURE(c.label);
    const ArmDescription& arm = c.arm;
    const int n = arm.dof();
    Model model(arm);
    std::vector<Vec> qs = randomConfigurations(n, 4, 11);
    for (const auto& [name, q] : arm.poses) qs.push_back(q);
    for (const Vec& q : qs) {
      CAPTURE(q.transpose());
      model.setState(q, Vec::Zero(n));
      const Mat M = model.massMatrix();
      CHECK_THAT(M, WithinAbsMatrix(M.transpose(), 1e-14));
      CHECK(Eigen::SelfAdjointEigenSolver<Mat>(M).eigenvalues()[0] > 0);
      // T(qd) = 1/2 qd^T M qd from the oracle's link velocities (central differences, O(h^2) ~ 1e-10):
      // M_ii = 2 T(e_i), M_ij = T(e_i + e_j) - T(e_i) - T(e_j).
      Mat Mfd(n, n);
      auto T = [&](const Vec& qd) { return test::kineticEnergy(arm, q, qd); };
      for (int i = 0; i < n; ++i) Mfd(i, i) = 2 * T(Vec::Unit(n, i));
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
          Mfd(i, j) = Mfd(j, i) = T(Vec::Unit(n, i) + Vec::Unit(n, j)) - Mfd(i, i) / 2 - Mfd(j, j) / 2;
      CHECK_THAT(M, WithinAbsMatrix(Mfd, 1e-8));
      // g = dV/dq, central differences of the oracle's potential energy: truncation ~1e-11.
      const double h = 1e-6;
      Vec gfd(n);
      for (int i = 0; i < n; ++i)
        gfd[i] = (test::potentialEnergy(arm, q + h * Vec::Unit(n, i)) - test::potentialEnergy(arm, q - h * Vec::Unit(n, i))) /
                 (2 * h);
      CHECK_THAT(Mat(model.gravityTorque()), WithinAbsMatrix(gfd, 1e-7));
    }
  }
}

TEST_CASE("real arms: masses and limits as published", "[real_arms]") {
  for (const RealArm& c : realArms()) {
    CAPTURE(c.label);
    double total = 0;
    for (const Link& l : c.arm.links) total += l.mass;
    CHECK_THAT(total, Catch::Matchers::WithinAbs(c.publishedMass, 1e-12));
    CHECK(c.arm.task == TaskSpace::Pose);
    CHECK(c.arm.gravity == Vec3(0, 0, -9.81));
  }
  const ArmDescription panda = pandaArm();
  REQUIRE(panda.dof() == 7);
  const double torque[7] = {87, 87, 87, 87, 12, 12, 12}, speed[7] = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  for (int i = 0; i < 7; ++i) {
    CHECK(panda.links[i].torqueLimit == torque[i]);
    CHECK(panda.links[i].velocityLimit == speed[i]);
  }
  CHECK(panda.links[3].lowerLimit == -3.0718);
  CHECK(panda.links[5].upperLimit == 3.7525);
  const ArmDescription ur = ur5eArm();
  REQUIRE(ur.dof() == 6);
  for (int i = 0; i < 6; ++i) {
    CHECK(ur.links[i].torqueLimit == (i < 3 ? 150 : 28));
    CHECK_THAT(ur.links[i].velocityLimit, Catch::Matchers::WithinAbs(pi, 1e-15));
    CHECK_THAT(ur.links[i].upperLimit, Catch::Matchers::WithinAbs(2 * pi, 1e-15));
  }
}
