// The plant's own force elements: viscous damping and smoothed Coulomb friction against their
// closed-form solutions, and the recorded desired/error channels of a task-space run.
#include <cmath>

#include "engine/model.hpp"
#include "engine/simulation.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using Catch::Matchers::WithinAbs;

namespace {

/// One link turning about z in a horizontal plane (no gravity torque): I qdd = -b qd - Fc tanh(qd/eps).
ArmDescription wheel(double damping, double coulomb) {
  ArmDescription arm;
  arm.name = "wheel";
  Link l;
  l.name = "disc";
  l.mass = 2.0;
  l.com = Vec3::Zero();
  l.inertia = Vec3(0.25, 0.25, 0.5).asDiagonal();  // I_zz = 0.5 kg m^2
  l.damping = damping;
  l.coulombFriction = coulomb;
  arm.links = {l};
  arm.gravity = Vec3(0, 0, -9.81);  // along the axis: no torque
  arm.endEffector = Vec3(0.1, 0, 0);
  return arm;
}

}  // namespace

TEST_CASE("viscous joint damping: qd(t) = qd0 exp(-b t / I)", "[simulation][friction]") {
  const ArmDescription arm = wheel(0.8, 0.0);
  ZeroTorque none;
  SimulationOptions opt;
  opt.qd0 = Vec::Constant(1, 3.0);
  opt.duration = 2.0;
  const SimulationResult r = simulate(arm, none, arm, opt);
  REQUIRE(r.status == RunStatus::Completed);
  const Mat t = r.recording.matrix("t"), qd = r.recording.matrix("qd"), q = r.recording.matrix("q");
  for (int k = 0; k < t.rows(); k += 50) {
    const double tk = t(k, 0);
    CHECK_THAT(qd(k, 0), WithinAbs(3.0 * std::exp(-0.8 * tk / 0.5), 1e-7));
    CHECK_THAT(q(k, 0), WithinAbs(3.0 * 0.5 / 0.8 * (1 - std::exp(-0.8 * tk / 0.5)), 1e-7));
  }
  // The model knows the damping: frictionTorque = -b qd.
  Model model(arm);
  model.setState(Vec::Zero(1), Vec::Constant(1, 2.0));
  CHECK_THAT(model.frictionTorque()[0], WithinAbs(-0.8 * 2.0 - 0.0, 1e-15));
}

TEST_CASE("Coulomb friction decelerates at Fc / I and stops the joint", "[simulation][friction]") {
  const double Fc = 0.4, I = 0.5, qd0 = 2.0;
  const ArmDescription arm = wheel(0.0, Fc);
  ZeroTorque none;
  SimulationOptions opt;
  opt.qd0 = Vec::Constant(1, qd0);
  opt.duration = 4.0;
  const SimulationResult r = simulate(arm, none, arm, opt);
  REQUIRE(r.status == RunStatus::Completed);
  const Mat t = r.recording.matrix("t"), qd = r.recording.matrix("qd");
  // Coulomb's law holds while |qd| >> 1e-3 rad/s (tanh within 1e-8 of 1 above 0.01 rad/s):
  // qd = qd0 - Fc t / I until the stop at t* = I qd0 / Fc = 2.5 s.
  const double tStop = I * qd0 / Fc;
  for (int k = 0; k < t.rows(); ++k) {
    const double tk = t(k, 0);
    if (tk < tStop - 0.02) CHECK_THAT(qd(k, 0), WithinAbs(qd0 - Fc * tk / I, 1e-7));
    if (tk > tStop + 0.05) CHECK(std::abs(qd(k, 0)) < 1e-3);  // held (nearly) still afterwards
  }
  Model model(arm);
  model.setState(Vec::Zero(1), Vec::Constant(1, -0.5));
  CHECK_THAT(model.frictionTorque()[0], WithinAbs(Fc * std::tanh(0.5 / 1e-3), 1e-15));
}

TEST_CASE("a task-space set point records x_d and e = x_d - x with the orientation error", "[simulation][recording]") {
  const ArmDescription arm = spatialArm();
  Model model(arm);
  model.setState(arm.poses.at("home"), Vec::Zero(6));
  const Vec target = model.taskPosition();
  const Vec3 pHome = model.endEffectorPosition();
  const Mat3 Rhome = model.endEffectorOrientation();
  model.setState(arm.poses.at("ready"), Vec::Zero(6));
  const Vec3 pReady = model.endEffectorPosition();
  const Mat3 Rready = model.endEffectorOrientation();

  ZeroTorque none;
  SimulationOptions opt;
  opt.q0 = arm.poses.at("ready");
  opt.duration = 0.01;
  opt.trajectory = setPoint(TrajectorySpace::Task, target);
  const SimulationResult r = simulate(arm, none, arm, opt);
  REQUIRE(r.status == RunStatus::Completed);
  const Mat e = r.recording.matrix("e"), xd = r.recording.matrix("x_d");
  CHECK_THAT(Mat(xd.row(0).transpose()), test::WithinAbsMatrix(target, 1e-15));
  Vec expected(6);
  expected << pHome - pReady, orientationError(Rhome, Rready);
  CHECK_THAT(Mat(e.row(0).transpose()), test::WithinAbsMatrix(expected, 1e-12));
  CHECK_THAT(r.metrics.maxError, WithinAbs(e.rowwise().norm().maxCoeff(), 1e-15));
  for (const char* ch : {"t", "q", "qd", "tau_cmd", "tau", "x", "xd", "x_d", "xd_d", "e", "manipulability", "condition"})
    CHECK(r.recording.has(ch));
  CHECK(r.recording.channel("x").units == std::vector<std::string>{"m", "m", "m", "rad", "rad", "rad"});
}
