// The two-link arm's Simbody dynamics against the closed forms of theory.md ("Two-link planar arm").
#include <cmath>

#include "engine/model.hpp"
#include "support/matchers.hpp"
#include "two_link_oracle.hpp"

using namespace osclab;
using osclab::test::TwoLinkClosedForm;
using osclab::test::WithinAbsMatrix;

namespace {

Vec v2(double a, double b) { Vec v(2); v << a, b; return v; }

}  // namespace

TEST_CASE("two-link arm: M, C qd, g, x, J, Jdot qd match the closed forms", "[model][two_link]") {
  const auto kind = GENERATE(TwoLinkMass::UniformRods, TwoLinkMass::PointMasses);
  const double l1 = GENERATE(1.0, 0.7), l2 = 1.3, m1 = 1.7, m2 = 0.9;
  const TwoLinkClosedForm cf(kind, l1, l2, m1, m2);
  Model model(twoLinkArm(kind, l1, l2, m1, m2));
  const double pi = 3.14159265358979323846;
  const std::vector<std::pair<Vec, Vec>> states = {
      {v2(0, 0), v2(0, 0)},       {v2(0, 0), v2(1.5, -2.0)}, {v2(0.3, pi), v2(-0.7, 0.4)},
      {v2(-1.2, pi), v2(2, 3)},   {v2(0.5, 0.5), v2(0, 1)},  {v2(pi / 2, -pi / 2), v2(-3, 0.5)},
      {v2(2.9, 1.1), v2(4, -4)},  {v2(-2.2, -0.3), v2(0.1, 0.2)}, {v2(1.0, 2.5), v2(-1, -1)},
      {v2(-0.4, -2.8), v2(5, 0)}, {v2(3.1, 0.01), v2(0.3, -6)}, {v2(0, -pi), v2(1, 1)},
  };
  for (const auto& [q, qd] : states) {
    CAPTURE(q.transpose(), qd.transpose());
    model.setState(q, qd);
    CHECK_THAT(model.massMatrix(), WithinAbsMatrix(cf.M(q), 1e-12));
    CHECK_THAT(Mat(model.coriolisTimesQdot()), WithinAbsMatrix(cf.Cqd(q, qd), 1e-12));
    CHECK_THAT(Mat(model.gravityTorque()), WithinAbsMatrix(cf.gq(q), 1e-12));
    CHECK_THAT(Mat(model.taskPosition()), WithinAbsMatrix(cf.x(q), 1e-12));
    CHECK_THAT(model.jacobian(), WithinAbsMatrix(cf.J(q), 1e-12));
    CHECK_THAT(Mat(model.jacobianDotTimesQdot()), WithinAbsMatrix(cf.Jdqd(q, qd), 1e-12));
  }
}
