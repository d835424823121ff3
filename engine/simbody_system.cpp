// The one builder of Simbody systems (plant and controller model) and the dynamics queries on it.
#include "engine/simbody_system.hpp"

#include <cmath>
#include <limits>

namespace osclab::detail {

namespace {

/// Joint damping and smoothed Coulomb friction of every joint of the plant:
/// tau_i = -b_i qd_i - Fc_i tanh(qd_i / coulombVelocityScale).
class JointFriction : public SimTK::Force::Custom::Implementation {
 public:
  struct Joint {
    SimTK::MobilizedBody body;
    double damping, coulomb;
  };
  explicit JointFriction(std::vector<Joint> joints) : joints_(std::move(joints)) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>&,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector& mobilityForces) const override {
    for (const Joint& j : joints_) {
      const double u = j.body.getOneU(s, SimTK::MobilizerUIndex(0));
      const double tau = -j.damping * u - j.coulomb * std::tanh(u / coulombVelocityScale);
      j.body.applyOneMobilityForce(s, SimTK::MobilizerUIndex(0), tau, mobilityForces);
    }
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

 private:
  std::vector<Joint> joints_;
};

/// The spring-mass-damper's own force on its slider (lecture notes, section 1):
/// f = -b xd - q x^3, potential energy V = q x^4 / 4.
class SpringDamperForce : public SimTK::Force::Custom::Implementation {
 public:
  SpringDamperForce(SimTK::MobilizedBody body, double b, double q) : body_(body), b_(b), q_(q) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>&,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector& mobilityForces) const override {
    const double x = body_.getOneQ(s, SimTK::MobilizerQIndex(0));
    const double xd = body_.getOneU(s, SimTK::MobilizerUIndex(0));
    body_.applyOneMobilityForce(s, SimTK::MobilizerUIndex(0), -b_ * xd - q_ * x * x * x,
                                mobilityForces);
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State& s) const override {
    const double x = body_.getOneQ(s, SimTK::MobilizerQIndex(0));
    return 0.25 * q_ * x * x * x * x;
  }

 private:
  SimTK::MobilizedBody body_;
  double b_, q_;
};

void buildArm(SimbodySystem& sys, const ArmDescription& arm, bool plantForces) {
  SimTK::MobilizedBody parent = sys.matter.updGround();
  std::vector<JointFriction::Joint> friction;
  for (const Link& link : arm.links) {
    // Pitfall 6: a Pin turns about the common z axis of F and M; rotate both frames by Ra
    // (Ra z = axis) so it turns about link.axis. At q = 0 the body frame is then
    // parentRotation, placed at parentOffset, as arm.hpp specifies.
    const SimTK::Rotation Ra(SimTK::UnitVec3(toSimTK(link.axis)), SimTK::ZAxis);
    const SimTK::Rotation Rp(toSimTK(link.parentRotation));  // orthonormal: checked by validate()
    // Pitfall 2: MassProperties wants the inertia about the body origin.
    const Mat3& I = link.inertia;
    const SimTK::Inertia Icom(SimTK::Vec3(I(0, 0), I(1, 1), I(2, 2)),
                              SimTK::Vec3(I(0, 1), I(0, 2), I(1, 2)));
    const SimTK::Vec3 com = toSimTK(link.com);
    const SimTK::Body::Rigid body(
        SimTK::MassProperties(link.mass, com, Icom.shiftFromMassCenter(com, link.mass)));
    SimTK::MobilizedBody::Pin pin(parent, SimTK::Transform(Rp * Ra, toSimTK(link.parentOffset)),
                                  body, SimTK::Transform(Ra, SimTK::Vec3(0)));
    sys.bodies.push_back(pin);
    if (link.damping > 0 || link.coulombFriction > 0)
      friction.push_back({pin, link.damping, link.coulombFriction});
    parent = pin;
  }
  sys.endEffector = toSimTK(arm.endEffector);
  sys.gravity = SimTK::Force::Gravity(sys.forces, sys.matter, toSimTK(arm.gravity));
  if (plantForces && !friction.empty())
    SimTK::Force::Custom(sys.forces, new JointFriction(std::move(friction)));
}

void buildSpring(SimbodySystem& sys, const SpringMassDamper& smd, bool plantForces) {
  // A point mass sliding along ground x; gravity is zero (it would act across the slider anyway).
  const SimTK::Body::Rigid body(SimTK::MassProperties(smd.mass, SimTK::Vec3(0), SimTK::Inertia(0)));
  SimTK::MobilizedBody::Slider slider(sys.matter.updGround(), SimTK::Transform(), body,
                                      SimTK::Transform());
  sys.bodies.push_back(slider);
  sys.endEffector = SimTK::Vec3(0);
  sys.gravity = SimTK::Force::Gravity(sys.forces, sys.matter, SimTK::Vec3(0));
  if (plantForces)
    SimTK::Force::Custom(sys.forces,
                         new SpringDamperForce(slider, smd.damping, smd.cubicStiffness));
}

}  // namespace

std::unique_ptr<SimbodySystem> buildSystem(const SystemDescription& description, bool plantForces) {
  validate(description);
  auto sys = std::make_unique<SimbodySystem>();
  sys->description = description;
  if (const auto* arm = std::get_if<ArmDescription>(&description)) {
    buildArm(*sys, *arm, plantForces);
  } else {
    sys->isSpring = true;
    buildSpring(*sys, std::get<SpringMassDamper>(description), plantForces);
  }
  if (plantForces) {
    sys->held = SimTK::Force::DiscreteForces(sys->forces, sys->matter);
    sys->hasHeldForces = true;
  }
  sys->n = osclab::dof(description);
  sys->m = osclab::taskDim(description);
  sys->system.realizeTopology();
  return sys;
}

// ---- Queries ---------------------------------------------------------------------------------

namespace {
const SpringMassDamper& spring(const SimbodySystem& sys) {
  return std::get<SpringMassDamper>(sys.description);
}
TaskSpace task(const SimbodySystem& sys) {
  return std::get<ArmDescription>(sys.description).task;
}
double springX(const SimTK::State& s) { return s.getQ()[0]; }
double springXd(const SimTK::State& s) { return s.getU()[0]; }
}  // namespace

Mat massMatrix(const SimbodySystem& sys, const SimTK::State& s) {
  SimTK::Matrix M;
  sys.matter.calcM(s, M);
  return toEigen(M);
}

Vec coriolisTimesQdot(const SimbodySystem& sys, const SimTK::State& s) {
  SimTK::Vector Cu;
  sys.matter.calcResidualForceIgnoringConstraints(s, SimTK::Vector(),
                                                  SimTK::Vector_<SimTK::SpatialVec>(),
                                                  SimTK::Vector(), Cu);
  Vec out = toEigen(Cu);
  if (sys.isSpring) out[0] += spring(sys).damping * springXd(s);  // C qd = b xd
  return out;
}

Vec gravityTorque(const SimbodySystem& sys, const SimTK::State& s) {
  // Pitfall 4: gravity is an applied force; the torque that holds the arm is its negative.
  SimTK::Vector f;
  sys.matter.multiplyBySystemJacobianTranspose(s, sys.gravity.getBodyForces(s), f);
  Vec out = -toEigen(f);
  if (sys.isSpring) {
    const double x = springX(s);
    out[0] += spring(sys).cubicStiffness * x * x * x;  // g = q x^3
  }
  return out;
}

Vec inverseDynamics(const SimbodySystem& sys, const SimTK::State& s, const Vec& qdd) {
  SimTK::Vector udot, residual;
  toSimTK(qdd, udot);
  // residual = M qdd + C qd - (applied gravity) = M qdd + C qd + g
  sys.matter.calcResidualForceIgnoringConstraints(s, SimTK::Vector(), sys.gravity.getBodyForces(s),
                                                  udot, residual);
  Vec out = toEigen(residual);
  if (sys.isSpring) {
    const double x = springX(s);
    out[0] += spring(sys).damping * springXd(s) + spring(sys).cubicStiffness * x * x * x;
  }
  return out;
}

Vec forwardDynamics(const SimbodySystem& sys, const SimTK::State& s, const Vec& tau) {
  const Vec rhs = tau - inverseDynamics(sys, s, Vec::Zero(sys.n));  // tau - C qd - g
  SimTK::Vector v, qdd;
  toSimTK(rhs, v);
  sys.matter.multiplyByMInv(s, v, qdd);
  return toEigen(qdd);
}

Vec frictionTorque(const SimbodySystem& sys, const SimTK::State& s) {
  Vec out = Vec::Zero(sys.n);
  // The spring-mass-damper's damping b xd is part of its C qd (see coriolisTimesQdot).
  if (sys.isSpring) return out;
  const auto& arm = std::get<ArmDescription>(sys.description);
  const SimTK::Vector& u = s.getU();
  for (int i = 0; i < sys.n; ++i) {
    const Link& l = arm.links[i];
    out[i] = -l.damping * u[i] - l.coulombFriction * std::tanh(u[i] / coulombVelocityScale);
  }
  return out;
}

Vec3 endEffectorPosition(const SimbodySystem& sys, const SimTK::State& s) {
  return toEigen(sys.lastBody().findStationLocationInGround(s, sys.endEffector));
}

Mat3 endEffectorOrientation(const SimbodySystem& sys, const SimTK::State& s) {
  if (sys.isSpring) return Mat3::Identity();
  return toEigen(sys.lastBody().getBodyRotation(s).asMat33());
}

Vec taskPosition(const SimbodySystem& sys, const SimTK::State& s) {
  if (sys.isSpring) return Vec::Constant(1, springX(s));
  const Vec3 p = endEffectorPosition(sys, s);
  switch (task(sys)) {
    case TaskSpace::Planar: return p.head<2>();
    case TaskSpace::Position: return p;
    case TaskSpace::Pose: {
      Vec x(6);
      x << p, rotationVector(endEffectorOrientation(sys, s));
      return x;
    }
  }
  OSCLAB_DEMAND(false);
}

Vec taskVelocity(const SimbodySystem& sys, const SimTK::State& s) {
  if (sys.isSpring) return Vec::Constant(1, springXd(s));
  const Vec3 v = toEigen(sys.lastBody().findStationVelocityInGround(s, sys.endEffector));
  switch (task(sys)) {
    case TaskSpace::Planar: return v.head<2>();
    case TaskSpace::Position: return v;
    case TaskSpace::Pose: {
      Vec xd(6);
      xd << v, toEigen(sys.lastBody().getBodyAngularVelocity(s));
      return xd;
    }
  }
  OSCLAB_DEMAND(false);
}

Mat jacobian(const SimbodySystem& sys, const SimTK::State& s) {
  if (sys.isSpring) return Mat::Ones(1, 1);
  const SimTK::MobilizedBodyIndex body = sys.lastBody().getMobilizedBodyIndex();
  if (task(sys) == TaskSpace::Pose) {
    SimTK::Matrix JF;  // 6 x n, angular rows first (pitfall 5)
    sys.matter.calcFrameJacobian(s, body, sys.endEffector, JF);
    const Mat J = toEigen(JF);
    Mat out(6, sys.n);
    out << J.bottomRows(3), J.topRows(3);  // osclab: linear rows first
    return out;
  }
  SimTK::Matrix JS;  // 3 x n
  sys.matter.calcStationJacobian(s, body, sys.endEffector, JS);
  const Mat J = toEigen(JS);
  return task(sys) == TaskSpace::Planar ? Mat(J.topRows(2)) : J;
}

Vec jacobianDotTimesQdot(const SimbodySystem& sys, const SimTK::State& s) {
  if (sys.isSpring) return Vec::Zero(1);
  const SimTK::MobilizedBodyIndex body = sys.lastBody().getMobilizedBodyIndex();
  if (task(sys) == TaskSpace::Pose) {
    const SimTK::SpatialVec b = sys.matter.calcBiasForFrameJacobian(s, body, sys.endEffector);
    Vec out(6);
    out << toEigen(b[1]), toEigen(b[0]);
    return out;
  }
  const Vec3 b = toEigen(sys.matter.calcBiasForStationJacobian(s, body, sys.endEffector));
  return task(sys) == TaskSpace::Planar ? Vec(b.head<2>()) : Vec(b);
}

std::vector<Vec3> jointPositions(const SimbodySystem& sys, const SimTK::State& s) {
  std::vector<Vec3> out;
  if (sys.isSpring) out.push_back(Vec3::Zero());  // the spring's anchor
  for (const auto& b : sys.bodies) out.push_back(toEigen(b.getBodyOriginLocation(s)));
  if (!sys.isSpring) out.push_back(endEffectorPosition(sys, s));
  return out;
}

JacobianConditioning conditioning(const Mat& J) {
  JacobianConditioning c;
  if (J.rows() > J.cols()) {  // fewer joints than task rows: J J^T is singular
    c.manipulability = 0;
    c.condition = std::numeric_limits<double>::infinity();
    return c;
  }
  const Eigen::JacobiSVD<Mat> svd(J);
  const Vec& sigma = svd.singularValues();  // descending
  c.manipulability = sigma.prod();           // sqrt(det(J J^T)) = product of singular values
  const double smax = sigma[0], smin = sigma[sigma.size() - 1];
  // Below rounding level sigma_min is noise: report the singularity as an infinite condition.
  const double floor = smax * std::numeric_limits<double>::epsilon() * 10 * J.cols();
  c.condition = smin <= floor ? std::numeric_limits<double>::infinity() : smax / smin;
  return c;
}

Vec3 rotationVector(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Mat3 rotationFromVector(const Vec3& v) {
  const double angle = v.norm();
  if (angle == 0) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

}  // namespace osclab::detail
