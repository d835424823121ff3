// The two-link arm's Simbody dynamics against the closed forms of theory.md ("Two-link planar arm").
#include <cmath>

#include "engine/model.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using osclab::test::WithinAbsMatrix;

namespace {

struct TwoLinkClosedForm {
  double l1, l2, m1, m2, lc1, lc2, I1, I2, g = 9.81;

  TwoLinkClosedForm(TwoLinkMass kind, double l1_, double l2_, double m1_, double m2_)
      : l1(l1_), l2(l2_), m1(m1_), m2(m2_) {
    const bool point = kind == TwoLinkMass::PointMasses;
    lc1 = point ? l1 : l1 / 2;
    lc2 = point ? l2 : l2 / 2;
    I1 = point ? 0 : m1 * l1 * l1 / 12;
    I2 = point ? 0 : m2 * l2 * l2 / 12;
  }
  Mat M(const Vec& q) const {
    const double c2 = std::cos(q[1]);
    Mat out(2, 2);
    out(0, 0) = m1 * lc1 * lc1 + I1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2) + I2;
    out(0, 1) = out(1, 0) = m2 * (lc2 * lc2 + l1 * lc2 * c2) + I2;
    out(1, 1) = m2 * lc2 * lc2 + I2;
    return out;
  }
  Vec Cqd(const Vec& q, const Vec& qd) const {
    const double s2 = std::sin(q[1]);
    Vec out(2);
    out << -m2 * l1 * lc2 * s2 * (2 * qd[0] * qd[1] + qd[1] * qd[1]), m2 * l1 * lc2 * s2 * qd[0] * qd[0];
    return out;
  }
  Vec gq(const Vec& q) const {
    const double c1 = std::cos(q[0]), c12 = std::cos(q[0] + q[1]);
    Vec out(2);
    out << (m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12, m2 * lc2 * g * c12;
    return out;
  }
  Vec x(const Vec& q) const {
    Vec out(2);
    out << l1 * std::cos(q[0]) + l2 * std::cos(q[0] + q[1]), l1 * std::sin(q[0]) + l2 * std::sin(q[0] + q[1]);
    return out;
  }
  Mat J(const Vec& q) const {
    const double s1 = std::sin(q[0]), c1 = std::cos(q[0]), s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
    Mat out(2, 2);
    out << -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12;
    return out;
  }
  Vec Jdqd(const Vec& q, const Vec& qd) const {
    const double s1 = std::sin(q[0]), c1 = std::cos(q[0]), s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
    const double w1 = qd[0] * qd[0], w12 = (qd[0] + qd[1]) * (qd[0] + qd[1]);
    Vec out(2);
    out << -(l1 * c1 * w1 + l2 * c12 * w12), -(l1 * s1 * w1 + l2 * s12 * w12);
    return out;
  }
};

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
