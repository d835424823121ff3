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
  if (std::isnan(l.lowerLimit) || std::isnan(l.upperLimit) || !(l.lowerLimit <= l.upperLimit))
    fail(cat("joint range must have lowerLimit <= upperLimit, got [", l.lowerLimit, ", ", l.upperLimit, "]"));
  if (std::isnan(l.velocityLimit) || l.velocityLimit <= 0)
    fail(cat("velocityLimit must be > 0 (inf for none), got ", l.velocityLimit));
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

// ---- Arms after real ones --------------------------------------------------------------------

namespace {

constexpr double kPi = 3.14159265358979323846;

Mat3 rotX(double alpha) { return Eigen::AngleAxisd(alpha, Vec3::UnitX()).toRotationMatrix(); }

/// The symmetric inertia [kg m^2] with these six entries.
Mat3 symmetricInertia(double xx, double xy, double xz, double yy, double yz, double zz) {
  Mat3 I;
  I << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  return I;
}

/// A solid cylinder of mass m, radius r and length h about its centre, its axis along the
/// coordinate axis `along` (0 = x, 1 = y, 2 = z): m r^2 / 2 about the axis, m (3 r^2 + h^2) / 12 across.
Mat3 solidCylinder(double m, double r, double h, int along) {
  Vec3 moments = Vec3::Constant(m * (3 * r * r + h * h) / 12);
  moments[along] = m * r * r / 2;
  return moments.asDiagonal();
}

/// Each link's `length` (drawing, model errors) is the distance to the next joint, or to the end
/// effector for the last link.
void setLengthsToNextJoint(ArmDescription& arm) {
  for (int i = 0; i < arm.dof(); ++i)
    arm.links[i].length = (i + 1 < arm.dof() ? arm.links[i + 1].parentOffset : arm.endEffector).norm();
}

/// One row of a modified (Craig) DH table: frame i in frame i-1 is
///   Rot_x(alpha_{i-1}) Trans_x(a_{i-1}) Rot_z(theta_i) Trans_z(d_i),
/// so the joint frame of link i is placed by parentRotation = Rot_x(alpha_{i-1}) at
/// parentOffset = (a_{i-1}, 0, 0) + Rot_x(alpha_{i-1}) (0, 0, d_i) and turns about its z axis.
/// Mass properties are given in frame i itself.
Link modifiedDhLink(std::string name, double aPrev, double alphaPrev, double d) {
  Link l;
  l.name = std::move(name);
  l.parentRotation = rotX(alphaPrev);
  l.parentOffset = Vec3(aPrev, 0, 0) + l.parentRotation * Vec3(0, 0, d);
  return l;
}

/// One row of a standard DH table with link i's mass properties in DH frame i: frame i in frame
/// i-1 is Rot_z(theta_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i), frame i at the far end of link i.
/// osclab's joint frame of link i is DH frame i-1 turned by theta_i: in it, DH frame i (and so
/// joint i+1) sits at (a_i, 0, d_i) turned by Rot_x(alpha_i). `prev` is the row of link i-1
/// (nullptr for the first link, whose joint frame is the base frame).
struct StandardDh {
  double a, d, alpha;
};
Link standardDhLink(std::string name, const StandardDh& row, const StandardDh* prev, double mass,
                    const Vec3& comInFrameI, const Mat3& inertiaInFrameI) {
  Link l;
  l.name = std::move(name);
  if (prev) {
    l.parentOffset = Vec3(prev->a, 0, prev->d);
    l.parentRotation = rotX(prev->alpha);
  }
  const Mat3 R = rotX(row.alpha);
  l.mass = mass;
  l.com = Vec3(row.a, 0, row.d) + R * comInFrameI;
  l.inertia = R * inertiaInFrameI * R.transpose();
  return l;
}

}  // namespace

/// The Franka Emika Panda without its hand (the end effector is the flange).
/// Sources:
///  [DH]    Franka Control Interface documentation, "Robot and interface specifications":
///          the modified (Craig) DH table a, d, alpha, and the flange 0.107 m along z7.
///  [Spec]  the same page, "Limits for Panda": joint ranges, speeds 2.175 (joints 1-4) and
///          2.61 rad/s (5-7), torques 87 (1-4) and 12 N m (5-7).
///  [Gaz]   C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic
///          identification of the Franka Emika Panda robot with retrieval of feasible parameters
///          using penalty-based optimization", IEEE RA-L 4(4), 2019, supplementary material,
///          tables VIII and IX: masses, centres of mass in frame i, and inertias about the centre
///          of mass with frame i's axes (Ixx Ixy Ixz Iyy Iyz Izz). Link 1's centre of mass height
///          does not enter the dynamics of a base-fixed arm and is given as 0 there.
///          Their friction model (a sigmoid per joint) is not a viscous plus Coulomb one: the
///          arm carries no friction (add it with damping / friction options).
ArmDescription pandaArm() {
  struct Row {
    const char* name;
    double aPrev, alphaPrev, d;                      // [DH]
    double mass;                                     // [Gaz] [kg]
    Vec3 com;                                        // [Gaz] [m]
    double ixx, ixy, ixz, iyy, iyz, izz;             // [Gaz] [kg m^2]
    double lower, upper, speed, torque;              // [Spec] [rad], [rad], [rad/s], [N m]
  };
  const Row rows[] = {
      {"panda_link1", 0, 0, 0.333, 4.970684, {3.875e-03, 2.081e-03, 0},
       7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03, -2.8973, 2.8973, 2.1750, 87},
      {"panda_link2", 0, -kPi / 2, 0, 0.646926, {-3.141e-03, -2.872e-02, 3.495e-03},
       7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02, -1.7628, 1.7628, 2.1750, 87},
      {"panda_link3", 0, kPi / 2, 0.316, 3.228604, {2.7518e-02, 3.9252e-02, -6.6502e-02},
       3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02, -2.8973, 2.8973, 2.1750, 87},
      {"panda_link4", 0.0825, kPi / 2, 0, 3.587895, {-5.317e-02, 1.04419e-01, 2.7454e-02},
       2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02, -3.0718, -0.0698, 2.1750, 87},
      {"panda_link5", -0.0825, -kPi / 2, 0.384, 1.225946, {-1.1953e-02, 4.1065e-02, -3.8437e-02},
       3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03, -2.8973, 2.8973, 2.6100, 12},
      {"panda_link6", 0, kPi / 2, 0, 1.666555, {6.0149e-02, -1.4117e-02, -1.0517e-02},
       1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03, -0.0175, 3.7525, 2.6100, 12},
      {"panda_link7", 0.088, kPi / 2, 0, 7.35522e-01, {1.0517e-02, -4.252e-03, 6.1597e-02},
       1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03, -2.8973, 2.8973, 2.6100, 12},
  };
  ArmDescription arm;
  arm.name = "panda";
  for (const Row& r : rows) {
    Link l = modifiedDhLink(r.name, r.aPrev, r.alphaPrev, r.d);
    l.mass = r.mass;
    l.com = r.com;
    l.inertia = symmetricInertia(r.ixx, r.ixy, r.ixz, r.iyy, r.iyz, r.izz);
    l.lowerLimit = r.lower;
    l.upperLimit = r.upper;
    l.velocityLimit = r.speed;
    l.torqueLimit = r.torque;
    arm.links.push_back(l);
  }
  arm.gravity = Vec3(0, 0, -9.81);
  arm.endEffector = Vec3(0, 0, 0.107);  // [DH] the flange
  arm.task = TaskSpace::Pose;
  setLengthsToNextJoint(arm);
  // The elbow singularity: the shoulder centre (joints 1-3 meet there), the origin of frame 4 and
  // the wrist point (joints 5 and 6 meet there) in line, which the elbow offsets a4 = -a5 = 0.0825 m
  // put at q4 = -(atan(a4 / d3) + atan(a4 / d5)) = -0.4670 rad, inside joint 4's range.
  const double q4elbow = -(std::atan(0.0825 / 0.316) + std::atan(0.0825 / 0.384));
  // The wrist singularity: with q5 = pi/2, the root in q6 of the smallest singular value of J
  // (solved numerically to round-off; tests/engine/test_real_arms.cpp checks it).
  const double q6wrist = 3.346568181582783;
  arm.poses = {
      {"ready", vec({0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4})},  // libfranka's examples' start
      {"zero", vec({0, 0, 0, 0, 0, 0, 0})},  // rank 5; q4 = 0 is just outside joint 4's range
      {"elbow_singular", vec({0, -kPi / 4, 0, q4elbow, 0, kPi / 2, kPi / 4})},
      {"wrist_singular", vec({0, -kPi / 4, 0, -3 * kPi / 4, kPi / 2, q6wrist, kPi / 4})},
  };
  arm.validate();
  return arm;
}

/// The Universal Robots UR5e.
/// Sources:
///  [UR-DH]  Universal Robots, "DH parameters for calculations of kinematics and dynamics"
///           (support article): the standard DH table a, d, alpha, the link masses, and the
///           centres of mass in DH frame i.
///  [UR-T]   Universal Robots, "Max. joint torques" (support article): 150 N m for the base,
///           shoulder and elbow, 28 N m for the three wrist joints of the UR5e.
///  [UR-M]   UR5e user manual, technical specifications: every joint +-360 deg at 180 deg/s.
///  The inertias are not published (UR's table calls them negligible for the UR5e); here each
///  link is a solid cylinder of its mass about its centre of mass: the shoulder (r 0.06 m,
///  h 0.15 m) and the wrist housings (r 0.045 m, h 0.12 m) along the next joint's axis, the upper
///  arm (r 0.054 m) and the forearm (r 0.04 m) along their length, the tool flange a disc
///  (r 0.0375 m, h 0.04 m); the radii are those measured for ROS-Industrial's ur_description.
ArmDescription ur5eArm() {
  const StandardDh dh[6] = {{0, 0.1625, kPi / 2}, {-0.425, 0, 0}, {-0.3922, 0, 0},
                            {0, 0.1333, kPi / 2}, {0, 0.0997, -kPi / 2}, {0, 0.0996, 0}};  // [UR-DH]
  const double mass[6] = {3.761, 8.058, 2.846, 1.37, 1.3, 0.365};                        // [UR-DH]
  const Vec3 com[6] = {{0, -0.02561, 0.00193}, {0.2125, 0, 0.11336}, {0.15, 0, 0.0265},
                       {0, -0.0018, 0.01634}, {0, 0.0018, 0.01634}, {0, 0, -0.001159}};  // [UR-DH]
  const Mat3 inertia[6] = {solidCylinder(mass[0], 0.06, 0.15, 2),  solidCylinder(mass[1], 0.054, 0.425, 0),
                           solidCylinder(mass[2], 0.04, 0.3922, 0), solidCylinder(mass[3], 0.045, 0.12, 2),
                           solidCylinder(mass[4], 0.045, 0.12, 2),  solidCylinder(mass[5], 0.0375, 0.04, 2)};
  const char* names[6] = {"shoulder_link", "upper_arm_link", "forearm_link",
                          "wrist_1_link",  "wrist_2_link",   "wrist_3_link"};
  const double torque[6] = {150, 150, 150, 28, 28, 28};                                   // [UR-T]
  ArmDescription arm;
  arm.name = "ur5e";
  for (int i = 0; i < 6; ++i) {
    Link l = standardDhLink(names[i], dh[i], i > 0 ? &dh[i - 1] : nullptr, mass[i], com[i], inertia[i]);
    l.lowerLimit = -2 * kPi;  // [UR-M]
    l.upperLimit = 2 * kPi;
    l.velocityLimit = kPi;
    l.torqueLimit = torque[i];
    arm.links.push_back(l);
  }
  arm.gravity = Vec3(0, 0, -9.81);
  arm.endEffector = Vec3(dh[5].a, 0, dh[5].d);  // the tool flange: the origin of DH frame 6
  arm.task = TaskSpace::Pose;
  setLengthsToNextJoint(arm);
  // Shoulder singularity: the wrist point on the axis of joint 1, a2 c2 + a3 c23 + d5 s234 = 0
  // (the horizontal reach of the wrist). Here s234 = 0 (q4 = -(q2 + q3)) and q2 = -1.8 rad, so
  // c23 = -a2 c2 / a3, on the branch q2 + q3 < 0.
  const double q2 = -1.8, q23 = -std::acos(-dh[1].a * std::cos(q2) / dh[2].a);
  arm.poses = {
      {"ready", vec({0, -kPi / 2, kPi / 2, -kPi / 2, -kPi / 2, 0})},        // tool pointing down
      {"zero", vec({0, 0, 0, 0, 0, 0})},                                    // stretched along -x: elbow and wrist singular
      {"wrist_singular", vec({0, -kPi / 2, kPi / 2, -kPi / 2, 0, 0})},      // q5 = 0: axes 4 and 6 parallel
      // q3 = 0: the arm stretched, at 45 degrees (stretched straight up the wrist centre would be on
      // the base axis too: the shoulder singularity as well, J of rank 4).
      {"elbow_singular", vec({0, -kPi / 4, 0, -kPi / 4, -kPi / 2, 0})},
      {"shoulder_singular", vec({0, q2, q23 - q2, -q23, -kPi / 2, 0})},
  };
  arm.validate();
  return arm;
}

}  // namespace osclab
