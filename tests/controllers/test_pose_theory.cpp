// Theory of operational space control on the 6-D pose task (theory.md, "Orientation"), on the
// arms after real ones with a perfect model: the position error obeys e'' + Kv e' + Kp e = 0 up to
// the zero-order hold; the rotation-vector error does so only to first order in its angle; the
// 7-joint arm's null-space posture motion leaves the pose alone; the naive Euler-angle error's
// failure at gimbal lock, measured against the rotation vector's.
#include <catch2/catch.hpp>
#include <cmath>

#include "engine/controllers/controllers.hpp"
#include "engine/orientation.hpp"
#include "engine/simulation.hpp"
#include "support/runs.hpp"

using namespace osclab;

namespace {

constexpr double kWn = 10, kKp = kWn * kWn, kKv = 2 * kWn;

Vec v1(double a) { return Vec::Constant(1, a); }

struct Start { Vec q0, qd0; };

SimulationResult runPose(const ArmDescription& arm, const CartesianComputedTorqueGains& g, const Start& s,
                         const Vec& target, double duration, double rate) {
  auto c = makeCartesianComputedTorque(g);
  SimulationOptions o;
  o.q0 = s.q0;
  o.qd0 = s.qd0.size() ? s.qd0 : Vec(Vec::Zero(s.q0.size()));
  o.duration = duration;
  o.controlRate = rate;
  o.trajectory = setPoint(TrajectorySpace::Task, target);
  return simulate(arm, *c, arm, o);
}

CartesianComputedTorqueGains criticallyDamped() {
  CartesianComputedTorqueGains g;
  g.kp = v1(kKp), g.kv = v1(kKv);
  return g;
}

/// The closed form of e'' + Kv e' + Kp e = 0 with Kp = wn^2, Kv = 2 wn:
/// e(t) = (e0 + (ed0 + wn e0) t) exp(-wn t).
Vec closedForm(const Vec& e0, const Vec& ed0, double t) { return (e0 + (ed0 + kWn * e0) * t) * std::exp(-kWn * t); }

/// Largest |rows [from, from + 3) of the recorded error - the closed form| over the run.
double deviation(const SimulationResult& r, int from, const Vec& e0, const Vec& ed0) {
  const Mat e = r.recording.matrix("e");
  const Mat t = r.recording.matrix("t");
  double worst = 0;
  for (int k = 0; k < e.rows(); ++k)
    worst = std::max(worst, (Vec(e.row(k).segment(from, 3).transpose()) - closedForm(e0, ed0, t(k, 0))).norm());
  return worst;
}

Vec poseOf(const ArmDescription& arm, const Vec& q) {
  Model m(arm);
  m.setState(q, Vec::Zero(q.size()));
  return m.taskPosition();
}

}  // namespace

TEST_CASE("pose task on the UR5e: the position error follows e'' + Kv e' + Kp e = 0 up to the hold", "[cartesian_ct][pose][theory]") {
  // The hold adds a deviation of first order in the period T (theory.md): halving T halves it.
  const ArmDescription arm = ur5eArm();
  const Vec q0 = arm.poses.at("ready");
  const Vec3 offset(0.06, -0.04, 0.05);
  Vec target = poseOf(arm, q0);
  target.head<3>() += offset;
  const Vec e0 = offset, zero = Vec::Zero(3);
  const SimulationResult r1 = runPose(arm, criticallyDamped(), {q0, {}}, target, 1.0, 1000);
  const SimulationResult r2 = runPose(arm, criticallyDamped(), {q0, {}}, target, 1.0, 2000);
  REQUIRE(r1.status == RunStatus::Completed);
  REQUIRE(r2.status == RunStatus::Completed);
  const double d1 = deviation(r1, 0, e0, zero), d2 = deviation(r2, 0, e0, zero);
  const double o1 = deviation(r1, 3, zero, zero);  // the orientation is held: its error stays ~0
  INFO("position error off the closed form by " << d1 << " m at 1 kHz, " << d2 << " m at 2 kHz; orientation " << o1 << " rad");
  CHECK(d1 <= 5e-3 * e0.norm());
  CHECK(d1 / d2 >= 1.6);
  CHECK(d1 / d2 <= 2.4);
  CHECK(o1 <= 5e-3 * e0.norm());
}

TEST_CASE("pose task on the UR5e: the rotation-vector error follows the closed form to first order in its angle", "[cartesian_ct][pose][orientation][theory]") {
  // From an orientation error of angle a about u with an angular velocity across u, the motion is
  // not about a fixed axis, and d/dt log(R_d R^T) differs from the angular-velocity error by
  // O(a |omega|). Scaling the start with a scales the linear solution with a, the difference with
  // a^2: relative to a, the deviation halves when a does. (At 4 kHz the hold's part, O(T), is small.)
  const ArmDescription arm = ur5eArm();
  const Vec q0 = arm.poses.at("ready");
  Model m(arm);
  m.setState(q0, Vec::Zero(6));
  const Mat J = m.jacobian();
  const Vec3 u = Vec3(1, 2, -1).normalized(), across = u.cross(Vec3(0, 0, 1)).normalized();
  auto relativeDeviation = [&](double a) {
    Vec target = m.taskPosition();
    target.tail<3>() = logMap(expMap(a * u) * m.endEffectorOrientation());
    Vec twist = Vec::Zero(6);
    twist.tail<3>() = a * kWn * across;  // omega(0), so e_o'(0) ~ -omega(0) for the linear law
    const Vec qd0 = J.fullPivLu().solve(twist);
    const SimulationResult r = runPose(arm, criticallyDamped(), {q0, qd0}, target, 1.0, 4000);
    REQUIRE(r.status == RunStatus::Completed);
    return deviation(r, 3, a * u, -a * kWn * across) / a;
  };
  const double r4 = relativeDeviation(0.4), r2 = relativeDeviation(0.2), r1 = relativeDeviation(0.1);
  INFO("deviation / angle: " << r4 << " at 0.4 rad, " << r2 << " at 0.2, " << r1 << " at 0.1");
  CHECK(r4 <= 0.1);
  CHECK(r4 / r2 >= 1.6);
  CHECK(r2 / r1 >= 1.6);
}

TEST_CASE("Panda: the null-space posture moves the joints and leaves the 6-D pose undisturbed", "[cartesian_ct][pose][redundancy][theory]") {
  // J M^-1 N^T = 0: tau0 never accelerates the pose; between samples M and J drift by O(T |qd|),
  // a leak of O(T) of the null-space torque into the task.
  const ArmDescription arm = pandaArm();
  const Vec q0 = arm.poses.at("ready");
  const Vec target = poseOf(arm, q0);
  // The posture 0.8 rad along the self-motion (the kernel of J at q0): the pose stays where it is
  // only if the joints move along the curved self-motion manifold, which the task keeps them on.
  Model m(arm);
  m.setState(q0, Vec::Zero(7));
  const Vec kernel = Eigen::FullPivLU<Mat>(m.jacobian()).kernel().col(0).normalized();
  CartesianComputedTorqueGains g = criticallyDamped();
  g.posture = q0 + 0.8 * kernel;
  g.posturekp = v1(25), g.posturekv = v1(10);
  auto measure = [&](double rate, double& moved) {
    const SimulationResult r = runPose(arm, g, {q0, {}}, target, 2.0, rate);
    REQUIRE(r.status == RunStatus::Completed);
    const osclab::test::TaskHold h = osclab::test::taskHold(r);
    moved = h.moved;
    return h.worstError;
  };
  double moved1 = 0, moved4 = 0;
  const double w1 = measure(1000, moved1), w4 = measure(4000, moved4);
  INFO("joints moved by up to " << moved1 << " rad; pose off its target by at most " << w1 << " at 1 kHz, " << w4 << " at 4 kHz");
  CHECK(moved1 >= 0.4);
  CHECK(w1 <= 1e-3);
  CHECK(w1 / w4 >= 3);  // O(T): a quarter of the period, about a quarter of the leak
}

TEST_CASE("the naive ZYX Euler error near gimbal lock, measured against the rotation vector", "[cartesian_ct][pose][orientation][theory]") {
  // A target at pitch = pi/2 - 0.05: the Euler-angle difference is not the rotation to the target
  // (its rates are nearly singular there), so its error leaves the closed form that the rotation
  // vector follows; both runs start from the same pose (the ready pose, pitch 0).
  const ArmDescription arm = ur5eArm();
  const Vec q0 = arm.poses.at("ready");
  Model m(arm);
  m.setState(q0, Vec::Zero(6));
  const Mat3 R0 = m.endEffectorOrientation();
  const Vec3 rpy0 = eulerZyx(R0);
  // R_d: yaw and roll as at the start, pitch near +pi/2.
  const Mat3 Rd = (Eigen::AngleAxisd(rpy0[2], Vec3::UnitZ()) * Eigen::AngleAxisd(M_PI / 2 - 0.05, Vec3::UnitY()) *
                   Eigen::AngleAxisd(rpy0[0], Vec3::UnitX())).toRotationMatrix();
  Vec target = m.taskPosition();
  target.tail<3>() = logMap(Rd);
  const Vec3 e0 = logMap(Rd * R0.transpose());
  auto angleDeviation = [&](OrientationError kind, double& finalAngle) {
    CartesianComputedTorqueGains g = criticallyDamped();
    g.orientation = kind;
    const SimulationResult r = runPose(arm, g, {q0, {}}, target, 1.5, 1000);
    REQUIRE(r.status == RunStatus::Completed);
    Model mf(arm);
    mf.setState(r.finalQ, Vec::Zero(6));
    finalAngle = logMap(Rd * mf.endEffectorOrientation().transpose()).norm();
    return deviation(r, 3, e0, Vec::Zero(3));
  };
  double finalVector = 0, finalEuler = 0;
  const double dVector = angleDeviation(OrientationError::RotationVector, finalVector);
  const double dEuler = angleDeviation(OrientationError::EulerZyx, finalEuler);
  INFO("start " << e0.norm() << " rad from the target (pitch " << rpy0[1] << " -> " << M_PI / 2 - 0.05 << "); off the closed form by "
                << dVector << " rad (rotation vector) and " << dEuler << " rad (Euler); final angle " << finalVector << " and "
                << finalEuler << " rad");
  CHECK(dVector <= 1e-2 * e0.norm());
  CHECK(dEuler >= 10 * dVector);
}
