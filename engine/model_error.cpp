// Model errors (issue 3): a controller's model as a deliberately changed copy of the plant's
// description, and a payload at the end effector.
#include <cmath>
#include <set>

#include "engine/arm.hpp"

namespace osclab {
namespace {

void requireFiniteScale(int link, const char* field, double value) {
  if (!(std::isfinite(value) && value >= 0))
    throw std::invalid_argument(
        cat("ModelError: link ", link, ": '", field, "' must be finite and >= 0, got ", value));
}

/// Unit vector along v, or along x when v is zero (a link with no offset is drawn along x).
Vec3 directionOr(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 0 ? Vec3(v / n) : fallback;
}

}  // namespace

/// Point mass mp at the point p (last link frame) merged into the last link's rigid body:
/// m' = m + mp, c' = (m c + mp p) / m', and by the parallel-axis theorem about c'
/// I' = I + m (|d|^2 1 - d d^T) + mp (|e|^2 1 - e e^T), d = c - c', e = p - c'.
ArmDescription withPayload(const ArmDescription& arm, double payloadMass) {
  if (!(std::isfinite(payloadMass) && payloadMass >= 0))
    throw std::invalid_argument(
        cat("withPayload: payload mass must be finite and >= 0 [kg], got ", payloadMass));
  if (arm.links.empty())
    throw std::invalid_argument(cat("withPayload: arm '", arm.name, "' has no links"));
  ArmDescription out = arm;
  if (payloadMass == 0) return out;
  Link& last = out.links.back();
  const Vec3 p = arm.endEffector;
  const double m = last.mass, total = m + payloadMass;
  const Vec3 c = (m * last.com + payloadMass * p) / total;
  auto shift = [](double mass, const Vec3& d) {
    return Mat3(mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose()));
  };
  last.inertia = last.inertia + shift(m, last.com - c) + shift(payloadMass, p - c);
  last.com = c;
  last.mass = total;
  return out;
}

/// Per link: mass and inertia scaled, centre of mass shifted, length changed (the next joint, or
/// the end-effector point for the last link, moves along the link by lengthError); then the
/// payload; then, if the model does not know about friction, no damping and no Coulomb friction.
ArmDescription perturbed(const ArmDescription& exact, const ModelError& error) {
  ArmDescription out = exact;
  const int n = exact.dof();
  std::set<int> seen;
  for (const LinkError& e : error.links) {
    if (e.link < 1 || e.link > n)
      throw std::invalid_argument(cat("ModelError: link ", e.link, " does not exist (the arm has ", n,
                                      " link", n == 1 ? "" : "s", ")"));
    if (!seen.insert(e.link).second)
      throw std::invalid_argument(cat("ModelError: link ", e.link, " is given twice"));
    requireFiniteScale(e.link, "massScale", e.massScale);
    requireFiniteScale(e.link, "inertiaScale", e.inertiaScale);
    if (!std::isfinite(e.lengthError))
      throw std::invalid_argument(
          cat("ModelError: link ", e.link, ": 'lengthError' must be finite, got ", e.lengthError));
    if (!e.comOffset.allFinite())
      throw std::invalid_argument(cat("ModelError: link ", e.link, ": 'comOffset' must be finite"));

    Link& l = out.links[e.link - 1];
    l.mass *= e.massScale;
    l.inertia *= e.inertiaScale;
    l.com += e.comOffset;
    if (e.lengthError != 0) {
      if (l.length + e.lengthError <= 0)
        throw std::invalid_argument(cat("ModelError: link ", e.link, ": 'lengthError' ", e.lengthError,
                                        " makes the link's length ", l.length + e.lengthError,
                                        " (must stay > 0)"));
      l.length += e.lengthError;
      Vec3& next = e.link < n ? out.links[e.link].parentOffset : out.endEffector;
      next += e.lengthError * directionOr(next, Vec3::UnitX());
    }
  }
  if (!(std::isfinite(error.payload) && error.payload >= 0))
    throw std::invalid_argument(
        cat("ModelError: 'payload' must be finite and >= 0 [kg], got ", error.payload));
  out = withPayload(out, error.payload);
  if (!error.knowsFriction)
    for (Link& l : out.links) l.damping = 0, l.coulombFriction = 0;
  return out;
}

}  // namespace osclab
