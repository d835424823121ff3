// The closed-form two-link dynamics of theory.md ("Two-link planar arm"): the oracle for the
// Simbody queries and, through qdd = M^-1 (tau - C qd - g), for independent integrations.
#pragma once

#include <cmath>

#include "engine/arm.hpp"

namespace osclab::test {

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
  /// Forward dynamics qdd = M^-1 (tau - C qd - g).
  Vec qdd(const Vec& q, const Vec& qd, const Vec& tau) const { return M(q).ldlt().solve(tau - Cqd(q, qd) - gq(q)); }
  /// Total energy 1/2 qd^T M qd + V, V = g ((m1 lc1 + m2 l1) s1 + m2 lc2 s12) (zero at y = 0).
  double energy(const Vec& q, const Vec& qd) const {
    const double V = g * ((m1 * lc1 + m2 * l1) * std::sin(q[0]) + m2 * lc2 * std::sin(q[0] + q[1]));
    return 0.5 * qd.dot(M(q) * qd) + V;
  }
};

}  // namespace osclab::test
