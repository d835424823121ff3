// The templated forward kinematics and its automatic differentiation against Simbody, and the
// three sources of Jdot qd (issue 3: finite differences within 1e-6, AD within 1e-12 of Simbody).
#include <catch2/catch.hpp>
#include <random>

#include "engine/controllers/controllers.hpp"
#include "engine/controllers/kinematics.hpp"
#include "engine/model.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using osclab::test::WithinAbsMatrix;

namespace {

struct NamedArm {
  const char* name;
  ArmDescription arm;
};

std::vector<NamedArm> arms() {
  // A tilted arm with a base offset and fixed rotations exercises every field of the chain.
  ArmDescription tilted = threeLinkPlanarArm();
  tilted.name = "tilted";
  tilted.task = TaskSpace::Position;
  tilted.links[0].parentOffset = Vec3(0.1, -0.2, 0.3);
  tilted.links[1].parentRotation = Eigen::AngleAxisd(0.4, Vec3(1, 0, 0)).toRotationMatrix();
  tilted.links[2].axis = Vec3(0, 1, 1);
  tilted.endEffector = Vec3(0.6, 0.1, -0.05);
  return {{"two-link", twoLinkArm()},
          {"two-link point masses", twoLinkArm(TwoLinkMass::PointMasses, 0.7, 1.3, 1.0, 2.0)},
          {"three-link", threeLinkPlanarArm()},
          {"spatial", spatialArm()},
          {"tilted", tilted}};
}

}  // namespace

TEST_CASE("AD of the templated kinematics matches Simbody's x, J and Jdot qd to 1e-12", "[kinematics][jdot]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), rate(-3.0, 3.0);
  for (const NamedArm& a : arms()) {
    INFO(a.name);
    Model model(a.arm);
    const int n = a.arm.dof();
    for (int trial = 0; trial < 8; ++trial) {
      Vec q(n), qd(n);
      for (int i = 0; i < n; ++i) q[i] = angle(rng), qd[i] = rate(rng);
      CAPTURE(q.transpose(), qd.transpose());
      model.setState(q, qd);
      CHECK_THAT(Mat(forwardKinematicsPosition(a.arm, q)), WithinAbsMatrix(model.endEffectorPosition(), 1e-12));
      CHECK_THAT(jacobianAutoDiff(a.arm, q), WithinAbsMatrix(model.jacobian(), 1e-12));
      const Vec simbody = model.jacobianDotTimesQdot();
      CHECK_THAT(Mat(jacobianDotTimesQdotAutoDiff(a.arm, q, qd)), WithinAbsMatrix(simbody, 1e-12));
      CHECK_THAT(Mat(jacobianDotTimesQdot(model, JdotSource::AutoDiff)), WithinAbsMatrix(simbody, 1e-12));
      // Central differences, h = 1e-6 s: O(h^2) truncation and O(eps/h) ~ 1e-10 rounding.
      CHECK_THAT(Mat(jacobianDotTimesQdot(model, JdotSource::FiniteDifference)), WithinAbsMatrix(simbody, 1e-6));
      CHECK_THAT(Mat(jacobianDotTimesQdot(model, JdotSource::Simbody)), WithinAbsMatrix(simbody, 0));
    }
  }
}

TEST_CASE("AD Jdot qd of the two-link arm is theory.md's closed form", "[kinematics][jdot]") {
  const double l1 = 0.7, l2 = 1.3;
  const ArmDescription arm = twoLinkArm(TwoLinkMass::UniformRods, l1, l2);
  Vec q(2), qd(2);
  q << 0.4, -1.1;
  qd << 1.7, -0.6;
  const double c1 = std::cos(q[0]), s1 = std::sin(q[0]), c12 = std::cos(q[0] + q[1]),
               s12 = std::sin(q[0] + q[1]), w = qd[0] + qd[1];
  Vec expected(2);
  expected << -(l1 * c1 * qd[0] * qd[0] + l2 * c12 * w * w), -(l1 * s1 * qd[0] * qd[0] + l2 * s12 * w * w);
  CHECK_THAT(Mat(jacobianDotTimesQdotAutoDiff(arm, q, qd)), WithinAbsMatrix(expected, 1e-14));
}

TEST_CASE("AD Jdot needs an arm", "[kinematics][jdot]") {
  Model smd(SpringMassDamper{});
  smd.setState(Vec::Ones(1), Vec::Ones(1));
  CHECK_THROWS_WITH(jacobianDotTimesQdot(smd, JdotSource::AutoDiff),
                    Catch::Matchers::Contains("needs an arm"));
}
