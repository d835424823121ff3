// Validation of descriptions and the ready-made arms. (perturbed() and withPayload() live in
// engine/model_error.cpp.)
#include "engine/arm.hpp"

#include <cmath>

namespace osclab {

namespace {

std::string str(const Vec3& v) { return cat("(", v.x(), ", ", v.y(), ", ", v.z(), ")"); }

std::string str(const Mat3& A) {
  return cat("[", A(0, 0), " ", A(0, 1), " ", A(0, 2), "; ", A(1, 0), " ", A(1, 1), " ", A(1, 2),
             "; ", A(2, 0), " ", A(2, 1), " ", A(2, 2), "]");
}

/// Principal moments of a (symmetric) inertia; ascending.
Vec3 principalMoments(const Mat3& I) {
  return Eigen::SelfAdjointEigenSolver<Mat3>(I, Eigen::EigenvaluesOnly).eigenvalues();
}

void validateLink(const Link& l, int index) {
  const std::string where = cat("link ", index, " ('", l.name, "'): ");
  auto fail = [&](const std::string& what) { throw std::invalid_argument(where + what); };

  if (!l.axis.allFinite() || l.axis.norm() == 0)
    fail("axis must be finite and non-zero, got " + str(l.axis));
  if (!l.parentOffset.allFinite()) fail("parentOffset must be finite, got " + str(l.parentOffset));
  if (!l.parentRotation.allFinite() ||
      (l.parentRotation.transpose() * l.parentRotation - Mat3::Identity()).cwiseAbs().maxCoeff() >
          1e-9 ||
      l.parentRotation.determinant() < 0)
    fail("parentRotation must be a rotation matrix (orthonormal, det = +1), got " +
         str(l.parentRotation));
  if (!std::isfinite(l.length) || l.length < 0)
    fail(cat("length must be finite and >= 0, got ", l.length));
  if (!std::isfinite(l.mass) || l.mass < 0) fail(cat("mass must be finite and >= 0, got ", l.mass));
  if (!l.com.allFinite()) fail("com must be finite, got " + str(l.com));
  const Mat3& I = l.inertia;
  if (!I.allFinite()) fail("inertia must be finite, got " + str(I));
  const double scale = std::max(I.cwiseAbs().maxCoeff(), 1e-300);
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale)
    fail("inertia must be symmetric, got " + str(I));
  // Thin rods and point masses have singular central inertias, so semi-definite is accepted;
  // a negative principal moment is not physical.
  const Vec3 p = principalMoments(I);
  const double tol = 1e-12 * scale;
  if (p[0] < -tol)
    fail(cat("inertia must be positive (semi-)definite, got principal moments ", p[0], ", ", p[1],
             ", ", p[2]));
  // Triangle inequality of principal moments: each is at most the sum of the other two.
  if (p[2] > p[0] + p[1] + tol)
    fail(cat("inertia violates the triangle inequality (", p[2], " > ", p[0], " + ", p[1],
             ") of its principal moments"));
  if (l.mass == 0 && I.cwiseAbs().maxCoeff() > 0)
    fail("inertia must be zero when mass is 0, got " + str(I));
  if (!std::isfinite(l.damping) || l.damping < 0)
    fail(cat("damping must be finite and >= 0, got ", l.damping));
  if (!std::isfinite(l.coulombFriction) || l.coulombFriction < 0)
    fail(cat("coulombFriction must be finite and >= 0, got ", l.coulombFriction));
  if (std::isnan(l.torqueLimit) || l.torqueLimit <= 0)
    fail(cat("torqueLimit must be > 0 (inf for none), got ", l.torqueLimit));
}

}  // namespace

void ArmDescription::validate() const {
  const std::string where = cat("arm '", name, "': ");
  if (links.empty()) throw std::invalid_argument(where + "needs at least one link, got 0");
  for (int i = 0; i < dof(); ++i) validateLink(links[i], i + 1);
  if (!gravity.allFinite())
    throw std::invalid_argument(where + "gravity must be finite, got " + str(gravity));
  if (!endEffector.allFinite())
    throw std::invalid_argument(where + "endEffector must be finite, got " + str(endEffector));
  if (links.back().mass <= 0)
    throw std::invalid_argument(cat("link ", dof(), " ('", links.back().name,
                                    "'): mass must be > 0 for the last link (a massless tip "
                                    "makes M(q) singular), got ",
                                    links.back().mass));
  for (const auto& [poseName, q] : poses) {
    if (q.size() != dof())
      throw std::invalid_argument(cat(where, "pose '", poseName, "' must have ", dof(),
                                      " joint angles, got ", q.size()));
    if (!q.allFinite())
      throw std::invalid_argument(cat(where, "pose '", poseName, "' must be finite"));
  }
}

void SpringMassDamper::validate() const {
  const std::string where = cat("spring-mass-damper '", name, "': ");
  if (!std::isfinite(mass) || mass <= 0)
    throw std::invalid_argument(cat(where, "mass must be finite and > 0, got ", mass));
  if (!std::isfinite(damping) || damping < 0)
    throw std::invalid_argument(cat(where, "damping must be finite and >= 0, got ", damping));
  if (!std::isfinite(cubicStiffness))
    throw std::invalid_argument(cat(where, "cubicStiffness must be finite, got ", cubicStiffness));
  if (std::isnan(forceLimit) || forceLimit <= 0)
    throw std::invalid_argument(cat(where, "forceLimit must be > 0 (inf for none), got ",
                                    forceLimit));
}

int dof(const SystemDescription& d) {
  return std::visit([](const auto& x) { return x.dof(); }, d);
}
int taskDim(const SystemDescription& d) {
  return std::visit([](const auto& x) { return x.taskDim(); }, d);
}
const std::string& name(const SystemDescription& d) {
  return std::visit([](const auto& x) -> const std::string& { return x.name; }, d);
}
void validate(const SystemDescription& d) {
  std::visit([](const auto& x) { x.validate(); }, d);
}

// ---- Ready-made arms -------------------------------------------------------------------------

namespace {

/// A link of a planar arm: joint about z, the link along its x axis. Uniform rod (thin: no
/// inertia about its own axis) or a point mass at its tip.
Link planarLink(const std::string& name, double parentLength, double length, double mass,
                bool pointMass) {
  Link l;
  l.name = name;
  l.axis = Vec3::UnitZ();
  l.parentOffset = Vec3(parentLength, 0, 0);
  l.length = length;
  l.mass = mass;
  if (pointMass) {
    l.com = Vec3(length, 0, 0);
    l.inertia.setZero();
  } else {
    l.com = Vec3(length / 2, 0, 0);
    const double I = mass * length * length / 12;
    l.inertia = Vec3(0, I, I).asDiagonal();
  }
  return l;
}

Vec vec(std::initializer_list<double> v) {
  Vec out(static_cast<int>(v.size()));
  int i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

}  // namespace

ArmDescription twoLinkArm(TwoLinkMass kind, double l1, double l2, double m1, double m2) {
  const bool point = kind == TwoLinkMass::PointMasses;
  ArmDescription arm;
  arm.name = point ? "two_link_point_masses" : "two_link";
  arm.links = {planarLink("upper_arm", 0, l1, m1, point), planarLink("forearm", l1, l2, m2, point)};
  arm.gravity = Vec3(0, -9.81, 0);
  arm.endEffector = Vec3(l2, 0, 0);
  arm.task = TaskSpace::Planar;
  // Both elbow branches reaching the same tip point: q1 = atan2(y, x) -+ atan2(l2 s2, l1 + l2 c2).
  const double q1down = 0.2, q2down = 1.2;
  const double beta = std::atan2(l2 * std::sin(q2down), l1 + l2 * std::cos(q2down));
  arm.poses = {{"zero", vec({0, 0})},
               {"elbow_down", vec({q1down, q2down})},
               {"elbow_up", vec({q1down + 2 * beta, -q2down})}};
  arm.validate();
  return arm;
}

ArmDescription threeLinkPlanarArm(double l1, double l2, double l3, double m1, double m2,
                                  double m3) {
  ArmDescription arm;
  arm.name = "three_link";
  arm.links = {planarLink("upper_arm", 0, l1, m1, false), planarLink("forearm", l1, l2, m2, false),
               planarLink("hand", l2, l3, m3, false)};
  arm.gravity = Vec3(0, -9.81, 0);
  arm.endEffector = Vec3(l3, 0, 0);
  arm.task = TaskSpace::Planar;
  arm.poses = {{"zero", vec({0, 0, 0})}, {"ready", vec({0.4, 0.9, 0.7})},
               {"folded", vec({1.2, -1.6, 1.4})}};
  arm.validate();
  return arm;
}

/// Six revolute joints, z up (gravity along -z), all links along their x axes at q = 0:
/// base yaw about z, shoulder and elbow pitch about y, then a spherical wrist (roll about x,
/// pitch about y, roll about x, all three axes through the wrist centre). Dimensions roughly a
/// small industrial arm: shoulder height 0.4 m, upper arm 0.5 m, forearm 0.45 m, tool 0.1 m.
/// Singular: q5 = 0 (wrist axes 4 and 6 align), q3 = 0 (stretched elbow), wrist centre on z.
ArmDescription spatialArm() {
  auto rod = [](double m, double len, double r) {  // solid cylinder along x, radius r
    const double Ia = 0.5 * m * r * r, It = m * (3 * r * r + len * len) / 12;
    return Mat3(Vec3(Ia, It, It).asDiagonal());
  };
  auto link = [](std::string name, Vec3 axis, Vec3 offset, double length, double mass, Vec3 com,
                 Mat3 inertia, double limit) {
    Link l;
    l.name = std::move(name);
    l.axis = axis;
    l.parentOffset = offset;
    l.length = length;
    l.mass = mass;
    l.com = com;
    l.inertia = inertia;
    l.torqueLimit = limit;
    return l;
  };
  const double d1 = 0.4, a2 = 0.5, a3 = 0.45, d6 = 0.1;
  // The base column stands along z: its inertia is that of a rod along z.
  const Mat3 column = Vec3(4 * (3 * 0.06 * 0.06 + d1 * d1) / 12, 4 * (3 * 0.06 * 0.06 + d1 * d1) / 12,
                           0.5 * 4 * 0.06 * 0.06).asDiagonal();
  const Mat3 small = Vec3(2e-3, 2e-3, 2e-3).asDiagonal();
  ArmDescription arm;
  arm.name = "spatial6";
  arm.links = {
      link("base", Vec3::UnitZ(), Vec3::Zero(), d1, 4.0, Vec3(0, 0, d1 / 2), column, 150),
      link("upper_arm", Vec3::UnitY(), Vec3(0, 0, d1), a2, 3.0, Vec3(a2 / 2, 0, 0), rod(3.0, a2, 0.05),
           150),
      link("forearm", Vec3::UnitY(), Vec3(a2, 0, 0), a3, 2.0, Vec3(a3 / 2, 0, 0), rod(2.0, a3, 0.04),
           80),
      link("wrist_roll", Vec3::UnitX(), Vec3(a3, 0, 0), 0, 0.5, Vec3::Zero(), small, 20),
      link("wrist_pitch", Vec3::UnitY(), Vec3::Zero(), 0, 0.5, Vec3::Zero(), small, 20),
      link("tool_roll", Vec3::UnitX(), Vec3::Zero(), d6, 0.3, Vec3(d6 / 2, 0, 0),
           rod(0.3, d6, 0.03), 10),
  };
  arm.gravity = Vec3(0, 0, -9.81);
  arm.endEffector = Vec3(d6, 0, 0);
  arm.task = TaskSpace::Pose;
  const double pi = 3.14159265358979323846;
  // Positive pitch about y turns x towards -z: q2 < 0 raises the upper arm.
  arm.poses = {
      {"home", vec({0, -pi / 4, pi / 2, 0, pi / 4, 0})},        // tool pointing straight down
      {"ready", vec({0.3, -0.8, 1.4, 0.2, 0.7, -0.3})},
      {"singular", vec({0, -pi / 4, pi / 2, 0, 0, 0})},         // wrist singularity q5 = 0
      {"stretched", vec({0, 0, 0, 0, 0.5, 0})},                 // elbow singularity q3 = 0
  };
  arm.validate();
  return arm;
}

}  // namespace osclab
