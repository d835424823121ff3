// Pose tasks on the arms after real ones: task-direction selection equals a smaller task, the
// orientation-error variants in the controller, the condition-number clamp of the task-space
// inertia against its closed form, and a pose trajectory against its own derivatives.
#include <catch2/catch.hpp>
#include <cmath>

#include "engine/controllers/controller_support.hpp"
#include "engine/controllers/controllers.hpp"
#include "engine/orientation.hpp"
#include "engine/simulation.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using osclab::test::WithinAbsMatrix;

namespace {

Vec v1(double a) { return Vec::Constant(1, a); }

Vec torqueAt(Controller& c, const Model& model, const Desired& d) {
  std::vector<Event> events;
  const ControlContext ctx{0.0, model.q(), model.qd(), d, model, events};
  return c.torque(ctx);
}

SimulationResult run(const ArmDescription& arm, Controller& c, TrajectoryPtr trajectory, const Vec& q0, double duration) {
  SimulationOptions o;
  o.q0 = q0;
  o.qd0 = Vec::Zero(q0.size());
  o.duration = duration;
  o.trajectory = std::move(trajectory);
  return simulate(arm, c, arm, o);
}

int count(const std::vector<Event>& events, const std::string& kind) {
  int n = 0;
  for (const Event& e : events) n += e.kind == kind;
  return n;
}

}  // namespace

TEST_CASE("task-direction selection: the position rows of a pose task are the position task", "[cartesian_ct][pose][selection]") {
  // S = the first three rows: S J, S F*, S Jdot qd and (S J M^-1 J^T S^T)^-1 are the position
  // task's own J, F*, Jdot qd and Lambda, and its null space holds the posture: the torques agree.
  ArmDescription pose = pandaArm(), position = pandaArm();
  position.task = TaskSpace::Position;
  CartesianComputedTorqueGains g;
  g.kp = v1(100), g.kv = v1(20);
  g.posture = pose.poses.at("ready"), g.posturekp = v1(25), g.posturekv = v1(10);
  CartesianComputedTorqueGains selected = g;
  selected.directions = (Vec(6) << 1, 1, 1, 0, 0, 0).finished();
  auto a = makeCartesianComputedTorque(selected), b = makeCartesianComputedTorque(g);
  Model mp(pose), mx(position);
  const Vec q = pose.poses.at("ready") + Vec::LinSpaced(7, -0.2, 0.3), qd = Vec::LinSpaced(7, 0.5, -0.4);
  mp.setState(q, qd);
  mx.setState(q, qd);
  Desired dp, dx;
  dx.x = mx.taskPosition() + Vec3(0.05, -0.02, 0.03), dx.xd = Vec3(0.1, 0, -0.1), dx.xdd = Vec3(0, 0.2, 0);
  dp.x = (Vec(6) << dx.x, 0.3, -0.2, 0.1).finished();  // an orientation the selection ignores
  dp.xd = (Vec(6) << dx.xd, 1, 2, 3).finished();
  dp.xdd = (Vec(6) << dx.xdd, -1, 0, 1).finished();
  CHECK_THAT(Mat(torqueAt(*a, mp, dp)), WithinAbsMatrix(torqueAt(*b, mx, dx), 1e-9));
  // Bad masks are errors that say what was expected.
  selected.directions = (Vec(6) << 1, 1, 1, 0, 0, 2).finished();
  CHECK_THROWS_WITH(makeCartesianComputedTorque(selected),
                    Catch::Matchers::Contains("must hold 0 (free) or 1 (controlled), got 2 at index 6"));
  selected.directions = Vec::Zero(6);
  CHECK_THROWS_WITH(makeCartesianComputedTorque(selected), Catch::Matchers::Contains("controls no task row"));
  selected.directions = (Vec(3) << 1, 1, 1).finished();  // a mask for the position task on the pose task
  auto wrongLength = makeCartesianComputedTorque(selected);
  CHECK_THROWS_WITH(torqueAt(*wrongLength, mp, dp), Catch::Matchers::Contains("'directions' has 3 entries, expected 6"));
}

TEST_CASE("orientation errors in the pose task: rotation vector and quaternion reach the pose on the UR5e", "[cartesian_ct][pose][orientation]") {
  const ArmDescription arm = ur5eArm();
  const Vec q0 = arm.poses.at("ready");
  Model m(arm);
  m.setState(q0 + Vec::Constant(6, 0.25), Vec::Zero(6));
  const Vec target = m.taskPosition();  // a pose 0.25 rad per joint away
  const OrientationError kind = GENERATE(OrientationError::RotationVector, OrientationError::Quaternion);
  CartesianComputedTorqueGains g;
  g.kp = v1(100), g.kv = v1(20), g.orientation = kind;
  auto c = makeCartesianComputedTorque(g);
  const SimulationResult r = run(arm, *c, setPoint(TrajectorySpace::Task, target), q0, 2.0);
  INFO(orientationErrorName(kind) << ": " << r.reason << ", final error " << r.metrics.finalError);
  REQUIRE(r.status == RunStatus::Completed);
  CHECK(r.metrics.finalError <= 1e-6);
}

TEST_CASE("condition-number clamp: Lambda = V diag(1 / max(e_i, e_max / kappa)) V^T, and it reports when it acts", "[singularity][clamp]") {
  // A = V diag(e) V^T with known eigenvalues, one of them tiny (a near-singular direction).
  const Mat3 V = expMap(Vec3(0.3, -0.5, 0.8));
  const Vec3 e(1e-9, 0.05, 2.0);
  const Mat A = V * e.asDiagonal() * V.transpose();
  SingularityHandling h;
  h.method = SingularityHandling::Method::ConditionClamp;
  h.maxCondition = 100;
  const detail::RobustTaskInertia L = detail::invertTaskInertia(A, 0.0, h);
  const Vec3 clamped(1 / 0.02, 1 / 0.05, 1 / 2.0);  // 1e-9 raised to 2 / 100 = 0.02
  CHECK_THAT(L.Lambda, WithinAbsMatrix(V * clamped.asDiagonal() * V.transpose(), 1e-9));
  CHECK(L.singular);
  CHECK_THAT(L.detail, Catch::Matchers::Contains("1 eigenvalue(s) raised"));
  // Well conditioned: the exact inverse, and no report.
  const Mat B = V * Vec3(0.5, 1.0, 2.0).asDiagonal() * V.transpose();
  const detail::RobustTaskInertia LB = detail::invertTaskInertia(B, 0.0, h);
  CHECK_THAT(LB.Lambda, WithinAbsMatrix(B.inverse(), 1e-12));
  CHECK_FALSE(LB.singular);
  // The same clamp on J's singular values for the inverse-Jacobian family.
  const Mat J = V * Vec3(1e-8, 0.5, 1.0).asDiagonal();  // U = V, singular values 1, 0.5, 1e-8
  const detail::RobustInverse Ji = detail::invertJacobian(J, h);
  const Mat3 expected = Vec3(1 / 0.01, 1 / 0.5, 1.0).asDiagonal();  // sigma_min raised to 1 / 100
  CHECK_THAT(Ji.inverse, WithinAbsMatrix(expected * V.transpose(), 1e-9));
  CHECK(Ji.singular);
}

TEST_CASE("condition-number clamp on the UR5e: from the wrist singularity to a pose, events recorded", "[cartesian_ct][singularity][clamp]") {
  // A pose task's J M^-1 J^T mixes m/kg (position rows) with 1/(kg m^2) (orientation rows), so
  // even a regular pose is ill-conditioned: the clamp must sit above the target's own condition
  // number, or it slows the task there too (the clamped directions get e_i / (e_max / kappa) of
  // the commanded acceleration). Here kappa is 10 x the target's: it acts only near the start.
  const ArmDescription arm = ur5eArm();
  const Vec q0 = arm.poses.at("wrist_singular");
  Model m(arm);
  m.setState(arm.poses.at("ready"), Vec::Zero(6));
  const Mat J = m.jacobian();
  const Vec eig = Eigen::SelfAdjointEigenSolver<Mat>(J * m.massMatrix().llt().solve(J.transpose())).eigenvalues();
  CartesianComputedTorqueGains g;
  g.kp = v1(100), g.kv = v1(20);
  g.singularity.method = SingularityHandling::Method::ConditionClamp;
  g.singularity.maxCondition = 10 * eig.maxCoeff() / eig.minCoeff();
  auto c = makeCartesianComputedTorque(g);
  const SimulationResult r = run(arm, *c, setPoint(TrajectorySpace::Task, m.taskPosition()), q0, 3.0);
  INFO(r.reason << ", final error " << r.metrics.finalError << ", kappa " << g.singularity.maxCondition);
  REQUIRE(r.status == RunStatus::Completed);
  CHECK(count(r.events, "singularity") >= 1);
  CHECK(r.recording.matrix("tau_cmd").allFinite());
  CHECK(r.metrics.finalError <= 1e-4);
}

TEST_CASE("pose trajectory: the path's position, slerp's orientation, and omega = d/dt of the orientation", "[trajectory][pose]") {
  const Mat3 R0 = expMap(Vec3(0.2, -0.4, 0.1)), R1 = expMap(Vec3(-1.0, 0.5, 2.0));
  const TrajectoryPtr line = straightLine(Vec3(0.3, 0, 0.5), Vec3(0.4, 0.2, 0.3), 2.0);
  const TrajectoryPtr pose = poseTrajectory(line, R0, R1, 1.5, 0.25);
  REQUIRE(pose->dim() == 6);
  CHECK(pose->duration() == 2.0);
  const Vec3 w = logMap(R1 * R0.transpose());
  for (double t : {0.0, 0.25, 0.6, 1.0, 1.3, 1.75, 2.5}) {
    CAPTURE(t);
    const TrajectoryPoint p = pose->at(t), l = line->at(t);
    CHECK_THAT(Mat(p.position.head<3>()), WithinAbsMatrix(l.position, 0));
    const double tau = std::clamp((t - 0.25) / 1.5, 0.0, 1.0), s = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
    CHECK_THAT(expMap(p.position.tail<3>()), WithinAbsMatrix(slerp(R0, R1, s), 1e-13));
    // omega from central differences of R(t): log(R(t + h) R(t - h)^T) / 2h, truncation O(h^2).
    const double h = 1e-5;
    const Mat3 Rp = expMap(pose->at(t + h).position.tail<3>()), Rm = expMap(pose->at(t - h).position.tail<3>());
    CHECK_THAT(Mat(p.velocity.tail<3>()), WithinAbsMatrix(logMap(Rp * Rm.transpose()) / (2 * h), 1e-8));
    // alpha by central differences of omega, away from the slerp's ends (where s''' jumps, so the
    // difference is off by O(h s''')).
    if (std::abs(t - 0.25) > h && std::abs(t - 1.75) > h)
      CHECK_THAT(Mat(p.acceleration.tail<3>()),
                 WithinAbsMatrix((pose->at(t + h).velocity.tail<3>() - pose->at(t - h).velocity.tail<3>()) / (2 * h), 1e-6));
    // omega = s' w and alpha = s'' w, s' = 30 tau^2 (1 - tau)^2 / T, s'' = 60 tau (1 - tau)(1 - 2 tau) / T^2:
    // about one axis, fixed in ground.
    CHECK_THAT(Mat(p.velocity.tail<3>()), WithinAbsMatrix(30 * tau * tau * (1 - tau) * (1 - tau) / 1.5 * w, 1e-14));
    CHECK_THAT(Mat(p.acceleration.tail<3>()),
               WithinAbsMatrix(60 * tau * (1 - tau) * (1 - 2 * tau) / (1.5 * 1.5) * w, 1e-13));
  }
  CHECK_THROWS_WITH(poseTrajectory(setPoint(TrajectorySpace::Task, Vec::Zero(2)), R0, R1, 1.0),
                    Catch::Matchers::Contains("'path' must be a 3-D task-space trajectory, got 2-D task"));
}
