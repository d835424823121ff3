// Operational-space controllers on the Simbody plant, held to theory.md: Cartesian computed torque
// moves the tip on a straight line, Jacobian transpose and joint PD do not; example 4.2.1 exactly;
// inverse Jacobian near q2 = 0; singular poses give events, not inf; JT + gravity compensation
// converges; wrong models settle where the formulas say; null-space posture leaves the task alone.
#include <catch2/catch.hpp>
#include <cmath>

#include "engine/controllers/controllers.hpp"
#include "engine/controllers/joint_space_ik.hpp"
#include "engine/simulation.hpp"
#include "support/matchers.hpp"
#include "support/runs.hpp"

using namespace osclab;
using osclab::test::WithinAbsMatrix;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

Vec v1(double a) { return Vec::Constant(1, a); }
Vec v2(double a, double b) { return (Vec(2) << a, b).finished(); }

SimulationResult run(const SystemDescription& plant, Controller& c, const SystemDescription& model,
                     TrajectoryPtr trajectory, const Vec& q0, double duration, const Vec& qd0 = Vec(),
                     double rate = 1000) {
  SimulationOptions o;
  o.q0 = q0;
  o.qd0 = qd0.size() ? qd0 : Vec(Vec::Zero(q0.size()));
  o.duration = duration;
  o.controlRate = rate;
  o.trajectory = std::move(trajectory);
  return simulate(plant, c, model, o);
}

/// Largest distance of the recorded tip path from the straight segment start -> end.
double deviationFromLine(const Mat& x, const Vec& start, const Vec& end) {
  const Vec u = (end - start).normalized();
  double worst = 0;
  for (int k = 0; k < x.rows(); ++k) {
    const Vec d = x.row(k).transpose().head(2) - start;
    worst = std::max(worst, (d - d.dot(u) * u).norm());
  }
  return worst;
}

Vec tipAt(const ArmDescription& arm, const Vec& q) {
  Model m(arm);
  m.setState(q, Vec::Zero(q.size()));
  return m.taskPosition();
}

/// x_d(t) = x0 + v t: constant tip velocity (the situation of theory.md's joint-rate formula).
class ConstantVelocity final : public Trajectory {
 public:
  ConstantVelocity(Vec x0, Vec v) : x0_(std::move(x0)), v_(std::move(v)) {}
  int dim() const override { return static_cast<int>(x0_.size()); }
  TrajectorySpace space() const override { return TrajectorySpace::Task; }
  TrajectoryPoint at(double t) const override { return {x0_ + v_ * t, v_, Vec::Zero(dim())}; }
  double duration() const override { return 0; }
  std::string describe() const override { return "constant velocity"; }

 private:
  Vec x0_, v_;
};

ArmDescription withoutGravity(ArmDescription arm) {
  arm.gravity = Vec3::Zero();
  return arm;
}

int count(const std::vector<Event>& events, const std::string& kind) {
  int n = 0;
  for (const Event& e : events) n += e.kind == kind;
  return n;
}

}  // namespace

TEST_CASE("Cartesian computed torque from rest to a set point moves the tip on a straight line", "[cartesian_ct][theory]") {
  // With a perfect model xdd = F* = Kp (x_d - x) - Kv xdot, the same scalar gains on both axes:
  // every point of the motion lies on the segment. Under ZOH the cancellation is exact at the
  // samples only: within a period M, J, C qd move with qd, a sideways acceleration of O(T) that
  // bends the path by O(wn T) of the distance (measured: 0.014 wn T on the two-link arm, 0.04 wn T
  // on the three-link arm). 1e-4 of the distance therefore needs a 10 kHz loop at wn = 12.
  const JdotSource source = GENERATE(JdotSource::Simbody, JdotSource::FiniteDifference, JdotSource::AutoDiff);
  const ArmDescription arm = GENERATE(twoLinkArm(), threeLinkPlanarArm());
  const Vec q0 = arm.dof() == 2 ? v2(0.3, 1.2) : Vec((Vec(3) << 0.3, 0.9, 0.6).finished());
  const Vec start = tipAt(arm, q0), target = v2(0.4, 1.3);
  const double distance = (target - start).norm(), wn = std::sqrt(150.0);
  CartesianComputedTorqueGains g;
  g.kp = v1(wn * wn), g.kv = v1(2 * wn), g.jdot = source;
  auto c = makeCartesianComputedTorque(g);
  auto deviation = [&](double rate, SimulationResult& r) {
    r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, target), q0, 0.8, Vec(), rate);
    INFO(arm.name << ", Jdot source " << static_cast<int>(source) << ", " << rate << " Hz: " << r.reason);
    REQUIRE(r.status == RunStatus::Completed);
    return deviationFromLine(r.recording.matrix("x"), start, target);
  };
  SimulationResult r;
  const double dev = deviation(10000, r);
  INFO(arm.name << ", Jdot source " << static_cast<int>(source) << ": distance " << distance << " m, deviation " << dev << " m at 10 kHz");
  CHECK(dev <= 1e-4 * distance);
  // Along the line the error is the critically damped closed form |e0| (1 + wn t) exp(-wn t),
  // within wn T |e0| (the half-period lag of the hold, as for joint computed torque).
  const Mat t = r.recording.matrix("t"), e = r.recording.matrix("e");
  double worst = 0;
  for (int k = 0; k < t.rows(); ++k)
    worst = std::max(worst, std::abs(e.row(k).norm() - distance * (1 + wn * t(k, 0)) * std::exp(-wn * t(k, 0))));
  CHECK(worst <= wn * 1e-4 * distance);
  if (source == JdotSource::Simbody) {
    // The bend is the hold's: ten times the period, about ten times the deviation.
    SimulationResult slow;
    const double dev1k = deviation(1000, slow);
    INFO("deviation at 1 kHz " << dev1k << " m");
    CHECK(dev1k / dev >= 7);
    CHECK(dev1k / dev <= 13);
  }
}

TEST_CASE("Jacobian-transpose and joint-PD paths are measurably curved", "[jacobian_transpose][joint_pd][theory]") {
  const ArmDescription arm = twoLinkArm();
  const Vec q0 = v2(0.3, 1.2), start = tipAt(arm, q0), target = v2(0.4, 1.3);
  const double distance = (target - start).norm();
  JacobianTransposeGains jt;
  jt.stiffness = v1(300), jt.damping = v1(25), jt.jointDamping = v1(0.5), jt.gravityCompensation = true;
  auto c = makeJacobianTranspose(jt);
  const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, target), q0, 4.0);
  REQUIRE(r.status == RunStatus::Completed);
  const double devJT = deviationFromLine(r.recording.matrix("x"), start, target);
  CHECK(r.metrics.finalError <= 1e-3);

  JointSpaceIKGains ikg;
  ikg.kp = v1(1), ikg.kv = v1(1);
  JointSpaceIK ik(ikg);
  Model model(arm);
  bool reached = false;
  const Vec qTarget = ik.inverseKinematics(model, target, q0, reached);
  REQUIRE(reached);
  auto pd = makeJointPD({v1(100), v1(20), true});
  const SimulationResult rp = run(arm, *pd, arm, setPoint(TrajectorySpace::Joint, qTarget), q0, 4.0);
  REQUIRE(rp.status == RunStatus::Completed);
  const double devPD = deviationFromLine(rp.recording.matrix("x"), start, target);
  INFO("distance " << distance << ": JT deviation " << devJT << ", joint PD deviation " << devPD);
  CHECK(devJT >= 0.02 * distance);  // 200 times the straight-line bound
  CHECK(devPD >= 0.02 * distance);
}

TEST_CASE("example 4.2.1: Jacobian transpose at the singular pose q = (0, 0)", "[jacobian_transpose][theory]") {
  const double l1 = 1.0, l2 = 0.7, K = 300;
  const ArmDescription arm = withoutGravity(twoLinkArm(TwoLinkMass::UniformRods, l1, l2));
  JacobianTransposeGains g;
  g.stiffness = v1(K), g.damping = v1(25);
  SECTION("a command along y: tau1 = (l1 + l2) Fy, tau2 = l2 Fy") {
    const double dy = 0.2, Fy = K * dy;
    auto c = makeJacobianTranspose(g);
    const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, v2(l1 + l2 + 0.3, dy)), v2(0, 0), 0.01);
    const Mat tau = r.recording.matrix("tau_cmd");
    CHECK(tau(0, 0) == (l1 + l2) * Fy);  // exactly: J = [[0, 0], [l1 + l2, l2]] at q = 0
    CHECK(tau(0, 1) == l2 * Fy);
  }
  SECTION("a purely radial command gives zero torque and no motion") {
    auto c = makeJacobianTranspose(g);
    for (double x : {l1 + l2 + 0.5, 1.0, 0.2}) {
      const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, v2(x, 0)), v2(0, 0), 1.0);
      REQUIRE(r.status == RunStatus::Completed);
      CHECK(r.recording.matrix("tau_cmd").cwiseAbs().maxCoeff() == 0);
      CHECK(r.recording.matrix("q").cwiseAbs().maxCoeff() == 0);
    }
  }
}

TEST_CASE("inverse-Jacobian control approaching q2 = 0: the joint rates of theory.md", "[inverse_jacobian][theory]") {
  // Tip pushed along +x at v from q = (0, 1): theory.md at q1 = 0 gives
  // qd1 = v c2 / (l1 s2), qd2 = -v (1/(l2 s2) + c2/(l1 s2)); at any q, qd = J^-1 (v, 0) =
  // v / (l1 l2 s2) (l2 c12, -(l1 c1 + l2 c12)), growing as 1 / s2 towards the stretched arm.
  const double l1 = 1.0, l2 = 0.8, v = 0.1;
  const ArmDescription arm = twoLinkArm(TwoLinkMass::UniformRods, l1, l2);
  const Vec q0 = v2(0, 1.0), x0 = tipAt(arm, q0);
  auto rates = [&](const Vec& q) {
    const double s2 = std::sin(q[1]), c1 = std::cos(q[0]), c12 = std::cos(q[0] + q[1]);
    return Vec(v / (l1 * l2 * s2) * v2(l2 * c12, -(l1 * c1 + l2 * c12)));
  };
  const Vec qd0 = rates(q0);
  CHECK_THAT(qd0[0], WithinRel(v * std::cos(1.0) / (l1 * std::sin(1.0)), 1e-14));  // theory.md's form
  CHECK_THAT(qd0[1], WithinRel(-v * (1 / (l2 * std::sin(1.0)) + std::cos(1.0) / (l1 * std::sin(1.0))), 1e-14));

  InverseJacobianGains g;
  g.kp = v1(2500), g.kv = v1(100);
  auto c = makeInverseJacobian(g);
  const auto path = std::make_shared<ConstantVelocity>(x0, v2(v, 0));
  const SimulationResult r = run(arm, *c, arm, path, q0, 2.3, qd0);  // reaches full stretch at 2.37 s
  REQUIRE(r.status == RunStatus::Completed);
  const Mat q = r.recording.matrix("q"), qd = r.recording.matrix("qd");
  double worst = 0, lastS2 = 1;
  int checked = 0;
  for (int k = 0; k < q.rows(); ++k) {
    const double s2 = std::sin(q(k, 1));
    if (s2 < 0.25) continue;
    const Vec expected = rates(q.row(k).transpose());
    worst = std::max(worst, (qd.row(k).transpose() - expected).norm() / expected.norm());
    lastS2 = s2, ++checked;
  }
  INFO(checked << " samples down to sin q2 = " << lastS2 << ": worst relative rate error " << worst);
  CHECK(checked > 1000);
  CHECK(lastS2 < 0.3);
  CHECK(worst <= 0.02);
  // The rate grows as 1 / s2: four times the start's at s2 = sin(1) / 4.
  CHECK(std::abs(qd(q.rows() - 1, 1)) > 2 * std::abs(qd0[1]));
}

TEST_CASE("at the singularity the event is reported once and the torque stays finite", "[inverse_jacobian][cartesian_ct][singularity]") {
  const ArmDescription arm = twoLinkArm();
  SECTION("inverse Jacobian started at q = (0, 0)") {
    InverseJacobianGains g;
    g.kp = v1(400), g.kv = v1(40);
    auto c = makeInverseJacobian(g);
    const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, v2(1.5, 0.3)), v2(0, 0), 0.5);
    REQUIRE(r.status == RunStatus::Completed);
    CHECK(count(r.events, "singularity") == 1);
    CHECK(r.events.front().t == 0);
    CHECK_THAT(r.events.front().detail, Contains("singular"));
    CHECK(r.recording.matrix("tau_cmd").allFinite());
    // docs/lua_api.md: the J^-1 terms are zero, tau = g(q) holds the arm where it is, whatever
    // the target, and the event says so; it never bends, so no singular pose is crossed.
    CHECK_THAT(r.events.front().detail, Contains("so tau = g(q): the arm does not move towards the target"));
    CHECK(r.recording.matrix("q").cwiseAbs().maxCoeff() <= 1e-12);
    CHECK(count(r.events, "singularity_crossed") == 0);
  }
  SECTION("Cartesian computed torque started at q = (0, 0)") {
    CartesianComputedTorqueGains g;
    g.kp = v1(150), g.kv = v1(25);
    auto c = makeCartesianComputedTorque(g);
    const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, v2(1.5, 0.3)), v2(0, 0), 0.5);
    REQUIRE(r.status == RunStatus::Completed);
    CHECK(count(r.events, "singularity") == 1);
    CHECK(r.recording.matrix("tau_cmd").allFinite());
    // Lambda = 0 there: tau = C qd + g holds the arm exactly where it is.
    CHECK(r.recording.matrix("q").cwiseAbs().maxCoeff() <= 1e-12);
  }
  SECTION("once per entry into the singular region") {
    InverseJacobianGains g;
    g.kp = v1(400), g.kv = v1(40);
    g.singularity.method = SingularityHandling::Method::DampedLeastSquares;
    auto c = makeInverseJacobian(g);
    Model model(arm);
    std::vector<Event> events;
    Desired d;
    d.x = v2(1.5, 0.3);
    const Vec zero = Vec::Zero(2);
    // In, in, out, in, out, out, in: three entries (w = l1 l2 |s2| < 0.05 is "in").
    int k = 0;
    for (double q2 : {0.0, 0.01, 0.5, -0.02, 0.4, 1.0, 0.001}) {
      const Vec q = v2(0.2, q2);
      model.setState(q, zero);
      ControlContext ctx{0.001 * k++, q, zero, d, model, events};
      CHECK(c->torque(ctx).allFinite());
    }
    CHECK(count(events, "singularity") == 3);
  }
}

TEST_CASE("the damped inverse stays bounded where the plain inverse explodes", "[inverse_jacobian][singularity]") {
  // The tip is sent along +x to a point 5 cm beyond the reach l1 + l2: the arm must stretch into
  // q2 = 0. The plain inverse asks for joint errors ~ |ex| / sigma_min, unbounded; the damped one
  // at most |ex| / (2 lambda_max) (the peak of sigma / (sigma^2 + lambda^2)), truncation drops
  // the direction outright.
  const double l1 = 1.0, l2 = 0.8;
  const ArmDescription arm = twoLinkArm(TwoLinkMass::UniformRods, l1, l2);
  const Vec q0 = v2(0, 1.0), x0 = tipAt(arm, q0);
  const Vec beyond = v2(std::sqrt((l1 + l2) * (l1 + l2) - x0[1] * x0[1]) + 0.05, x0[1]);
  auto runWith = [&](SingularityHandling::Method method) {
    InverseJacobianGains g;
    g.kp = v1(400), g.kv = v1(40);
    g.singularity.method = method;
    g.singularity.maxDamping = 0.1, g.singularity.threshold = 0.1, g.singularity.eigenvalueFloor = 1e-2;
    auto c = makeInverseJacobian(g);
    return run(arm, *c, arm, straightLine(x0, beyond, 2.0), q0, 4.0);
  };
  const SimulationResult plain = runWith(SingularityHandling::Method::None);
  const SimulationResult damped = runWith(SingularityHandling::Method::DampedLeastSquares);
  const SimulationResult truncated = runWith(SingularityHandling::Method::Truncation);
  auto peak = [](const SimulationResult& r, const char* channel) { return r.recording.matrix(channel).cwiseAbs().maxCoeff(); };
  INFO("peak |qd|: plain " << peak(plain, "qd") << " (" << (plain.status == RunStatus::Diverged ? plain.reason : "completed")
                           << "), damped " << peak(damped, "qd") << ", truncated " << peak(truncated, "qd")
                           << "; peak |tau|: plain " << peak(plain, "tau_cmd") << ", damped " << peak(damped, "tau_cmd")
                           << ", truncated " << peak(truncated, "tau_cmd"));
  REQUIRE(damped.status == RunStatus::Completed);
  CHECK(count(damped.events, "singularity") >= 1);
  // Joint errors <= |ex| / (2 lambda) ~ 0.3 rad: torques of Kp 0.3 plus gravity, about 150 N m.
  CHECK(peak(damped, "tau_cmd") <= 150.0);
  CHECK((plain.status == RunStatus::Diverged || peak(plain, "tau_cmd") > 100 * peak(damped, "tau_cmd")));
  CHECK((plain.status == RunStatus::Diverged || peak(plain, "qd") > 50 * peak(damped, "qd")));
  // Damped: it ends stretched towards the target, q2 -> 0, the tip |x_d| - (l1 + l2) short of it.
  CHECK(std::abs(damped.finalQ[1]) <= 0.05);
  CHECK_THAT(damped.metrics.finalError, WithinAbs(beyond.norm() - (l1 + l2), 0.005));
  // Truncated: the direction with sigma^2 < floor is dropped, so the arm stops short of the
  // stretch (one jump in torque where it is dropped, finite, far below the plain inverse's).
  REQUIRE(truncated.status == RunStatus::Completed);
  CHECK(truncated.recording.matrix("tau_cmd").allFinite());
  CHECK((plain.status == RunStatus::Diverged || peak(plain, "tau_cmd") > 100 * peak(truncated, "tau_cmd")));
  CHECK(count(truncated.events, "singularity") >= 1);
}

TEST_CASE("Jacobian transpose with gravity compensation converges to set points away from singularities", "[jacobian_transpose][theory]") {
  // Takegaki and Arimoto: V = 1/2 qd^T M qd + 1/2 xe^T K xe decreases while anything moves.
  const Vec target = GENERATE(v2(1.2, 0.8), v2(0.5, 1.3), v2(-0.8, 1.0), v2(1.5, -0.5), v2(0.2, -1.1));
  const ArmDescription arm = twoLinkArm();
  JacobianTransposeGains g;
  g.stiffness = v1(300), g.damping = v1(25), g.jointDamping = v1(0.5), g.gravityCompensation = true;
  auto c = makeJacobianTranspose(g);
  const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, target), v2(0.4, 1.0), 8.0);
  REQUIRE(r.status == RunStatus::Completed);
  INFO("target " << target.transpose() << ": final error " << r.metrics.finalError);
  CHECK(r.metrics.finalError <= 1e-4);
  CHECK(r.finalQd.norm() <= 1e-3);
}

TEST_CASE("Jacobian transpose with a wrong gravity model settles at ex = K^-1 J^-T (g - ghat)", "[jacobian_transpose][model_error]") {
  const ArmDescription model = twoLinkArm();
  const ArmDescription plant = withPayload(model, 0.6);
  const Vec K = v2(400, 300), target = v2(1.1, 0.9);
  JacobianTransposeGains g;
  g.stiffness = K, g.damping = v1(30), g.jointDamping = v1(0.5), g.gravityCompensation = true;
  auto c = makeJacobianTranspose(g);
  const SimulationResult r = run(plant, *c, model, setPoint(TrajectorySpace::Task, target), v2(0.4, 1.0), 10.0);
  REQUIRE(r.status == RunStatus::Completed);
  Model truth(plant), hat(model);
  truth.setState(r.finalQ, Vec::Zero(2)), hat.setState(r.finalQ, Vec::Zero(2));
  const Vec dg = truth.gravityTorque() - hat.gravityTorque();
  const Vec formula = hat.jacobian().transpose().lu().solve(dg).cwiseQuotient(K);
  const Vec ex = target - truth.taskPosition();
  INFO("measured ex = " << ex.transpose() << ", formula " << formula.transpose());
  CHECK(ex.norm() > 0.005);
  CHECK((ex - formula).norm() <= 0.02 * formula.norm());
}

TEST_CASE("Cartesian computed torque with a wrong model settles at ex = Kp^-1 J Mhat^-1 (g - ghat)", "[cartesian_ct][model_error]") {
  const ArmDescription plant = twoLinkArm();
  ModelError err;
  err.links = {LinkError{1, 1.2, 1.2}, LinkError{2, 0.75, 0.75}};
  const ArmDescription model = perturbed(plant, err);
  const Vec kp = v2(150, 200), target = v2(1.1, 0.9);
  CartesianComputedTorqueGains g;
  g.kp = kp, g.kv = v2(2 * std::sqrt(150.0), 2 * std::sqrt(200.0));
  auto c = makeCartesianComputedTorque(g);
  const SimulationResult r = run(plant, *c, model, setPoint(TrajectorySpace::Task, target), v2(0.4, 1.0), 5.0);
  REQUIRE(r.status == RunStatus::Completed);
  Model truth(plant), hat(model);
  truth.setState(r.finalQ, Vec::Zero(2)), hat.setState(r.finalQ, Vec::Zero(2));
  const Vec dg = truth.gravityTorque() - hat.gravityTorque();
  const Vec formula = (hat.jacobian() * hat.massMatrix().ldlt().solve(dg)).cwiseQuotient(kp);
  const Vec ex = target - truth.taskPosition();
  INFO("measured ex = " << ex.transpose() << ", formula " << formula.transpose());
  CHECK(ex.norm() > 0.005);
  CHECK((ex - formula).norm() <= 0.02 * formula.norm());
}

TEST_CASE("null-space posture motion on the redundant arm leaves the tip task undisturbed", "[cartesian_ct][redundancy][theory]") {
  // J M^-1 N^T = 0: tau0 never accelerates the tip. The hold is exact at the samples; between
  // them M and J drift by O(T |qd|), a leak of O(T) of the null-space torque into the task.
  const ArmDescription arm = threeLinkPlanarArm();
  const Vec target = v2(1.2, 0.9);
  JointSpaceIKGains ikg;
  ikg.kp = v1(1), ikg.kv = v1(1);
  JointSpaceIK ik(ikg);
  Model model(arm);
  bool reached = false;
  const Vec q0 = ik.inverseKinematics(model, target, arm.poses.at("ready"), reached);
  REQUIRE(reached);
  CartesianComputedTorqueGains g;
  g.kp = v1(150), g.kv = v1(25);
  g.posture = q0 + Vec((Vec(3) << 0.6, -0.6, 0.6).finished());  // a posture the task cannot reach
  g.posturekp = v1(25), g.posturekv = v1(10);
  auto c = makeCartesianComputedTorque(g);
  auto posture = [&](double rate, double& moved, SimulationResult& r) {
    r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, target), q0, 3.0, Vec(), rate);
    REQUIRE(r.status == RunStatus::Completed);
    const osclab::test::TaskHold h = osclab::test::taskHold(r);
    moved = h.moved;
    return h.worstError;
  };
  double moved = 0, moved4 = 0;
  SimulationResult r, r4;
  const double worst = posture(1000, moved, r), worst4 = posture(4000, moved4, r4);
  INFO("joints moved by up to " << moved << " rad; tip off its target by at most " << worst
                                << " m at 1 kHz, " << worst4 << " m at 4 kHz");
  CHECK(moved >= 1.0);
  CHECK(worst <= 1e-4);
  CHECK(worst / worst4 >= 3);  // the leak is the hold's, O(T): a quarter of the period, ~1/4
  CHECK(worst / worst4 <= 5.5);
  CHECK(r.finalQd.norm() <= 1e-3);  // the posture settles: no null-space gravity left
}

TEST_CASE("a posture trajectory changes the posture mid-run with the tip held", "[cartesian_ct][redundancy][posture]") {
  // Two self-motion poses of the three-link arm with the tip at the same target; the posture
  // goes from the first to the second along a joint quintic from t = 0.5 s to 2 s:
  // tau0 = M (qdd_p + Kp0 (q_p - q) + Kv0 (qd_p - qd)) + C qd + g. Before 0.5 s the arm stays at
  // qA, after the move it settles at qB (consistent with the task, so reachable), and the tip
  // stays on the target throughout (the null space, up to the hold's O(T) leak).
  const ArmDescription arm = threeLinkPlanarArm();
  const Vec target = v2(1.2, 0.9);
  JointSpaceIKGains ikg;
  ikg.kp = v1(1), ikg.kv = v1(1);
  JointSpaceIK ik(ikg);
  Model model(arm);
  bool reachedA = false, reachedB = false;
  const Vec qA = ik.inverseKinematics(model, target, arm.poses.at("ready"), reachedA);
  const Vec qB = ik.inverseKinematics(model, target, qA + Vec((Vec(3) << 0.5, -0.9, 0.6).finished()), reachedB);
  REQUIRE(reachedA);
  REQUIRE(reachedB);
  REQUIRE((qB - qA).norm() > 0.5);
  CartesianComputedTorqueGains g;
  g.kp = v1(150), g.kv = v1(25);
  g.postureTrajectory = quintic(TrajectorySpace::Joint, qA, qB, 1.5, 0.5);
  g.posturekp = v1(25), g.posturekv = v1(10);
  auto c = makeCartesianComputedTorque(g);
  const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, target), qA, 4.0);
  REQUIRE(r.status == RunStatus::Completed);
  const osclab::test::TaskHold h = osclab::test::taskHold(r);
  const Mat q = r.recording.matrix("q"), t = r.recording.matrix("t");
  double before = 0;
  for (int k = 0; k < q.rows() && t(k, 0) <= 0.5; ++k) before = std::max(before, (q.row(k).transpose() - qA).norm());
  INFO("|qB - qA| = " << (qB - qA).norm() << "; before the move q strays " << before << " from qA; at the end "
                      << (r.finalQ - qB).norm() << " from qB; tip off by at most " << h.worstError << " m");
  CHECK(before <= 1e-6);
  CHECK((r.finalQ - qB).norm() <= 1e-3);
  CHECK(h.worstError <= 1e-4);
  // The same gains with the posture as a fixed vector, qB from the start: one run cannot change it mid-run.
  CartesianComputedTorqueGains both = g;
  both.posture = qB;
  CHECK_THROWS_WITH(makeCartesianComputedTorque(both), Contains("not both"));
}

TEST_CASE("Cartesian computed torque's singularity-robust variants leave the singular pose", "[cartesian_ct][singularity]") {
  const auto method = GENERATE(SingularityHandling::Method::DampedLeastSquares, SingularityHandling::Method::Truncation);
  const ArmDescription arm = twoLinkArm();
  CartesianComputedTorqueGains g;
  g.kp = v1(150), g.kv = v1(25);
  g.singularity.method = method;
  g.singularity.eigenvalueFloor = 1e-3;
  auto c = makeCartesianComputedTorque(g);
  const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, v2(1.2, 0.8)), v2(0, 0), 4.0);
  INFO("method " << static_cast<int>(method) << ": " << r.reason << ", final error " << r.metrics.finalError);
  REQUIRE(r.status == RunStatus::Completed);
  CHECK(count(r.events, "singularity") >= 1);
  CHECK(r.recording.matrix("tau_cmd").allFinite());
  CHECK(r.metrics.finalError <= 1e-4);
}

TEST_CASE("task-space controllers check their gains", "[gains]") {
  JacobianTransposeGains jt;
  jt.stiffness = v1(-3), jt.damping = v1(1);
  CHECK_THROWS_WITH(makeJacobianTranspose(jt), "JacobianTranspose: 'stiffness' must be finite and >= 0, got -3 at index 1");
  CartesianComputedTorqueGains cct;
  cct.kp = v1(100), cct.kv = v1(20);
  cct.singularity.method = SingularityHandling::Method::DampedLeastSquares;
  cct.singularity.maxDamping = 0;
  CHECK_THROWS_WITH(makeCartesianComputedTorque(cct),
                    "CartesianComputedTorque: 'singularity.maxDamping' must be finite and > 0, got 0");
  cct.singularity = SingularityHandling{};
  cct.posturekp = v1(1);
  CHECK_THROWS_WITH(makeCartesianComputedTorque(cct), Contains("given without a 'posture'"));
  InverseJacobianGains ij;
  ij.kp = v1(1), ij.kv = v1(1), ij.jointDamping = v2(0.5, NAN);
  CHECK_THROWS_WITH(makeInverseJacobian(ij), "InverseJacobian: 'jointDamping' must be finite and >= 0, got nan at index 2");
  // Sizes against the task dimension, at the first sample.
  jt.stiffness = Vec::Constant(3, 100);
  auto c = makeJacobianTranspose(jt);
  CHECK_THROWS_WITH(run(twoLinkArm(), *c, twoLinkArm(), setPoint(TrajectorySpace::Task, v2(1, 1)), v2(0.3, 0.3), 0.1),
                    Contains("JacobianTranspose: 'stiffness' has 3 values, expected 1 or 2 (the task dimension)"));
  cct = CartesianComputedTorqueGains{};
  cct.kp = v1(100), cct.kv = v1(20), cct.posture = v2(0, 0), cct.posturekp = v1(1), cct.posturekv = v1(1);
  auto c2 = makeCartesianComputedTorque(cct);
  CHECK_THROWS_WITH(run(threeLinkPlanarArm(), *c2, threeLinkPlanarArm(), setPoint(TrajectorySpace::Task, v2(1, 1)),
                        Vec::Constant(3, 0.3), 0.1),
                    Contains("'posture' has 2 values, expected 3 (the arm's dof)"));
  jt.stiffness = v1(100);
  auto c3 = makeJacobianTranspose(jt);
  CHECK_THROWS_WITH(run(twoLinkArm(), *c3, twoLinkArm(), setPoint(TrajectorySpace::Joint, v2(1, 1)), v2(0.3, 0.3), 0.1),
                    Contains("JacobianTranspose: needs a task-space trajectory (desired x), got a joint-space one"));
}

TEST_CASE("pose tasks on the spatial arm: Cartesian computed torque and the joint-based architecture reach a pose", "[cartesian_ct][joint_space_ik][pose]") {
  // Position rows: x_d - x; orientation rows: the rotation vector of R_d R^T. With a perfect model
  // both controllers drive the 6-D error to zero (the error dynamics are linear for the position
  // rows; for the orientation rows the rotation-vector error is asymptotically stable for small
  // angles, here 0.2 rad per joint).
  const ArmDescription arm = spatialArm();
  const Vec q0 = arm.poses.at("ready");
  const Vec qTarget = q0 + Vec::Constant(arm.dof(), 0.2);
  const Vec xTarget = tipAt(arm, qTarget);  // position and rotation vector
  REQUIRE(xTarget.size() == 6);
  SECTION("Cartesian computed torque, Jdot qd by automatic differentiation") {
    CartesianComputedTorqueGains g;
    g.kp = v1(100), g.kv = v1(20), g.jdot = JdotSource::AutoDiff;
    auto c = makeCartesianComputedTorque(g);
    const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, xTarget), q0, 2.0);
    INFO(r.reason);
    REQUIRE(r.status == RunStatus::Completed);
    INFO("final 6-D error " << r.metrics.finalError);
    CHECK(r.metrics.finalError <= 1e-6);
    CHECK(count(r.events, "singularity") == 0);
  }
  SECTION("joint-based architecture with damped least-squares IK") {
    JointSpaceIKGains g;
    g.kp = v1(100), g.kv = v1(20);
    auto c = makeJointSpaceIK(g);
    const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Task, xTarget), q0, 2.0);
    INFO(r.reason);
    REQUIRE(r.status == RunStatus::Completed);
    INFO("final 6-D error " << r.metrics.finalError);
    CHECK(r.metrics.finalError <= 1e-6);
    CHECK(count(r.events, "ik_failed") == 0);
  }
}

namespace {

/// The times at which sin q2 changes sign in the recorded q channel, by linear interpolation of
/// q2 between the two samples: a second reading of the crossings, from the joint angles alone
/// (det J = l1 l2 sin q2 on the two-link arm, so these are its singular poses).
std::vector<double> elbowCrossings(const SimulationResult& r) {
  const Mat q = r.recording.matrix("q"), t = r.recording.matrix("t");
  std::vector<double> out;
  for (int k = 1; k < q.rows(); ++k) {
    const double a = std::sin(q(k - 1, 1)), b = std::sin(q(k, 1));
    if (a * b < 0) out.push_back(t(k - 1, 0) + (t(k, 0) - t(k - 1, 0)) * a / (a - b));
  }
  return out;
}

std::vector<const Event*> crossingEvents(const SimulationResult& r) {
  std::vector<const Event*> out;
  for (const Event& e : r.events)
    if (e.kind == "singularity_crossed") out.push_back(&e);
  return out;
}

}  // namespace

TEST_CASE("a singular pose crossed between two samples is an event at the time q2 crosses 0", "[singularity][crossing][theory]") {
  const ArmDescription arm = twoLinkArm();
  const double h = 1e-3;  // the control period of run()
  SECTION("computed torque along a joint quintic through q2 = 0: once, at T / 2") {
    // q2_d goes from 0.6 to -0.6 with minimum-jerk timing, symmetric about T/2 (s(1/2) = 1/2),
    // so q2_d = 0 at T/2; with the exact model and e(0) = 0 the arm follows q_d.
    ComputedTorqueGains g;
    g.kp = v1(400), g.kv = v1(40);
    auto c = makeComputedTorque(g);
    const double T = 1.0;
    const SimulationResult r = run(arm, *c, arm, quintic(TrajectorySpace::Joint, v2(0.3, 0.6), v2(0.8, -0.6), T),
                                   v2(0.3, 0.6), 1.5);
    REQUIRE(r.status == RunStatus::Completed);
    const auto events = crossingEvents(r);
    REQUIRE(events.size() == 1);
    CHECK_THAT(events[0]->t, WithinAbs(T / 2, h));
    CHECK_THAT(events[0]->detail, Contains("singular pose") && Contains("q2 went through 0"));
    REQUIRE(elbowCrossings(r).size() == 1);
    CHECK_THAT(events[0]->t, WithinAbs(elbowCrossings(r)[0], h));
  }
  // Lab 04's line out of reach: from (1.2, 0.3) to (2.05, 0.3) in 1.5 s (quintic). The target
  // leaves the reach l1 + l2 = 2 when x_d = sqrt(4 - 0.3^2), at the t* solved for here; an arm
  // that follows the line straightens there and swings through q2 = 0 to the other elbow.
  const double x1 = 1.2, x2 = 2.05, y = 0.3, T = 1.5;
  const double sEdge = (std::sqrt(4 - y * y) - x1) / (x2 - x1);
  double lo = 0, hi = 1;  // s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 is increasing on [0, 1]
  for (int i = 0; i < 60; ++i) {
    const double tau = (lo + hi) / 2, s = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
    (s < sEdge ? lo : hi) = tau;
  }
  const double tEdge = lo * T;
  const double c2 = (x1 * x1 + y * y - 2) / 2, q2 = std::acos(c2);
  const Vec q0 = v2(std::atan2(y, x1) - std::atan2(std::sin(q2), 1 + c2), q2);
  REQUIRE_THAT((tipAt(arm, q0) - v2(x1, y)).norm(), WithinAbs(0, 1e-12));
  SECTION("Cartesian computed torque along the line out of reach: the first crossing when the target leaves reach") {
    // With the exact model and e(0) = 0 the tip is on the line until t*, where q2 reaches 0 only
    // with an unbounded q2 rate: the sampled law arrives there a little late (1.1 to 2 samples
    // at 1 to 4 kHz and kp = 100 to 1600; 1.3 here). After that the run may diverge.
    CartesianComputedTorqueGains g;
    g.kp = v1(400), g.kv = v1(40);
    auto c = makeCartesianComputedTorque(g);
    const SimulationResult r = run(arm, *c, arm, straightLine(v2(x1, y), v2(x2, y), T), q0, 2.0);
    const auto events = crossingEvents(r);
    REQUIRE(!events.empty());
    INFO("t* = " << tEdge << " s, first crossing " << events[0]->t << " s");
    CHECK(events[0]->t >= tEdge);
    CHECK(events[0]->t <= tEdge + 2 * h);
    REQUIRE(!elbowCrossings(r).empty());
    CHECK_THAT(events[0]->t, WithinAbs(elbowCrossings(r)[0], h));
  }
  SECTION("inverse Jacobian along the line out of reach: each crossing, once") {
    InverseJacobianGains g;
    g.kp = v1(400), g.kv = v1(40), g.jointDamping = v1(2);
    auto c = makeInverseJacobian(g);
    const SimulationResult r = run(arm, *c, arm, straightLine(v2(x1, y), v2(x2, y), T), q0, 2.5);
    const auto events = crossingEvents(r);
    const std::vector<double> reference = elbowCrossings(r);
    INFO("t* = " << tEdge << " s; " << events.size() << " events, " << reference.size() << " crossings of q2; "
                 << (r.status == RunStatus::Completed ? "completed" : r.reason));
    REQUIRE(!events.empty());
    REQUIRE(events.size() == std::min<std::size_t>(reference.size(), 20) + (reference.size() > 20));
    for (std::size_t i = 0; i < std::min<std::size_t>(reference.size(), 20); ++i)
      CHECK_THAT(events[i]->t, WithinAbs(reference[i], h));
    // Not before the target leaves reach: the arm is bent while it can follow the line (this law
    // lags it: 8 ms here).
    CHECK(events[0]->t >= tEdge);
  }
  SECTION("a run that stays bent records none") {
    InverseJacobianGains g;
    g.kp = v1(400), g.kv = v1(40);
    auto c = makeInverseJacobian(g);
    const Vec q0 = v2(0.4, 1.4);
    const SimulationResult r = run(arm, *c, arm, straightLine(tipAt(arm, q0), v2(1.3, 0.2), 1.0), q0, 1.5);
    REQUIRE(r.status == RunStatus::Completed);
    REQUIRE(r.recording.matrix("q").col(1).minCoeff() > 0.1);  // bent all along
    CHECK(crossingEvents(r).empty());
  }
}
