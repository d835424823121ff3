// Joint-space controllers on the Simbody plant, held to theory.md: alpha-beta and computed torque
// with a perfect model follow e'' + Kv e' + Kp e = 0; with a wrong model they settle where the
// formulas say; the zero-order-hold stability bound; the joint-based architecture with IK.
#include <catch2/catch.hpp>
#include <cmath>

#include "engine/controllers/controllers.hpp"
#include "engine/controllers/joint_space_ik.hpp"
#include "engine/simulation.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using osclab::test::WithinAbsMatrix;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

Vec v1(double a) { return Vec::Constant(1, a); }
Vec v2(double a, double b) { return (Vec(2) << a, b).finished(); }

/// e(t) = (e0 + (ed0 + wn e0) t) exp(-wn t): critically damped e'' + 2 wn e' + wn^2 e = 0.
double criticallyDamped(double e0, double ed0, double wn, double t) {
  return (e0 + (ed0 + wn * e0) * t) * std::exp(-wn * t);
}

/// The same error under zero-order hold: the acceleration u_k = -(Kp e_k + Kv ed_k) held over
/// each period T, exactly integrated (the double integrator's discretisation). Returns e_k.
std::vector<double> zeroOrderHoldErrors(double e0, double ed0, double kp, double kv, double T, int N) {
  std::vector<double> e{e0};
  double x = e0, v = ed0;
  for (int k = 0; k < N; ++k) {
    const double u = -(kp * x + kv * v);
    x += T * v + 0.5 * T * T * u;
    v += T * u;
    e.push_back(x);
  }
  return e;
}

SimulationResult run(const SystemDescription& plant, Controller& c, const SystemDescription& model,
                     TrajectoryPtr trajectory, const Vec& q0, double duration, double rate = 1000,
                     const Vec& qd0 = Vec()) {
  SimulationOptions o;
  o.q0 = q0;
  o.qd0 = qd0.size() ? qd0 : Vec(Vec::Zero(q0.size()));
  o.duration = duration;
  o.controlRate = rate;
  o.trajectory = std::move(trajectory);
  return simulate(plant, c, model, o);
}

}  // namespace

TEST_CASE("alpha-beta, perfect model: the spring's error is the critically damped closed form",
          "[alpha_beta][theory]") {
  // Why the tolerance: the force is held over T = 1 ms, so the loop sees the error half a period
  // late on average; the largest deviation from the continuous solution is about
  // (T / 2) max|e'| = (T / 2) wn |e0| / e = 0.18 wn T |e0|. We allow wn T |e0| = 1% of the step.
  SpringMassDamper smd;
  smd.mass = 2.0, smd.damping = 0.8, smd.cubicStiffness = 3.0;
  const double wn = 10, x0 = 0.1, xd = 0.6, T = 1e-3;
  auto c = makeAlphaBeta({wn * wn, 2 * wn});
  const SimulationResult r = run(smd, *c, smd, setPoint(TrajectorySpace::Joint, v1(xd)), v1(x0), 1.5);
  INFO("status reason: " << r.reason);
  REQUIRE(r.status == RunStatus::Completed);
  const Mat t = r.recording.matrix("t"), e = r.recording.matrix("e");
  const std::vector<double> zoh = zeroOrderHoldErrors(xd - x0, 0, wn * wn, 2 * wn, T, static_cast<int>(t.rows()));
  double worst = 0, worstZoh = 0, minE = 1e9;
  for (int k = 0; k < t.rows(); ++k) {
    worst = std::max(worst, std::abs(e(k, 0) - criticallyDamped(xd - x0, 0, wn, t(k, 0))));
    worstZoh = std::max(worstZoh, std::abs(e(k, 0) - zoh[k]));
    minE = std::min(minE, e(k, 0));
  }
  INFO("max |e - closed form| = " << worst << ", max |e - ZOH recursion| = " << worstZoh);
  CHECK(worst <= wn * T * (xd - x0));
  // Against the exact sampled-data recursion: beta is cancelled at t_k only and moves by
  // O(T |xd|) within the period, an O(T)-relative acceleration disturbance: allow T |e0| [1/s].
  CHECK(worstZoh <= T * (xd - x0));
  CHECK(minE >= -1e-9);  // critically damped: no overshoot
}

TEST_CASE("alpha-beta with a wrong model settles at e = (q - qhat) x^3 / (mhat kp)", "[alpha_beta][model_error]") {
  SpringMassDamper plant;
  plant.mass = 1.0, plant.damping = 0.5, plant.cubicStiffness = 40.0;
  SpringMassDamper model = plant;
  model.mass = 1.5, model.cubicStiffness = 10.0, model.damping = 0.2;
  const double kp = 100, xd = 0.8;
  auto c = makeAlphaBeta({kp, 20});
  const SimulationResult r = run(plant, *c, model, setPoint(TrajectorySpace::Task, v1(xd)), v1(0), 6.0);
  INFO("status reason: " << r.reason);
  REQUIRE(r.status == RunStatus::Completed);
  const double x = r.finalQ[0], e = xd - x;
  const double formula = (plant.cubicStiffness - model.cubicStiffness) * x * x * x / (model.mass * kp);
  INFO("measured e = " << e << ", formula " << formula);
  CHECK(e > 0.05);  // a visible error, so 2% means something
  CHECK_THAT(e, WithinRel(formula, 0.02));
}

TEST_CASE("computed torque, perfect model: each joint's error is the closed form", "[computed_torque][theory]") {
  // Same tolerance argument as alpha-beta: wn T |e0| for the continuous solution; against the ZOH
  // recursion only the change of M, C qd, g within a period remains (O(T |qd|)): T |e0| [1/s].
  const ArmDescription arm = twoLinkArm();
  const double wn = 10, T = 1e-3;
  const Vec q0 = v2(0.2, 0.4), qd = v2(0.9, -0.5);
  auto c = makeComputedTorque({Vec::Constant(1, wn * wn), Vec::Constant(1, 2 * wn)});
  const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Joint, qd), q0, 1.5);
  INFO("status reason: " << r.reason);
  REQUIRE(r.status == RunStatus::Completed);
  const Mat t = r.recording.matrix("t"), e = r.recording.matrix("e");
  for (int j = 0; j < 2; ++j) {
    const double e0 = qd[j] - q0[j];
    const auto zoh = zeroOrderHoldErrors(e0, 0, wn * wn, 2 * wn, T, static_cast<int>(t.rows()));
    double worst = 0, worstZoh = 0, wrongSign = 0;
    for (int k = 0; k < t.rows(); ++k) {
      worst = std::max(worst, std::abs(e(k, j) - criticallyDamped(e0, 0, wn, t(k, 0))));
      worstZoh = std::max(worstZoh, std::abs(e(k, j) - zoh[k]));
      wrongSign = std::max(wrongSign, -e(k, j) * (e0 > 0 ? 1 : -1));
    }
    INFO("joint " << j + 1 << ": max |e - closed form| = " << worst << ", vs ZOH recursion " << worstZoh);
    CHECK(worst <= wn * T * std::abs(e0));
    CHECK(worstZoh <= T * std::abs(e0));
    CHECK(wrongSign <= 1e-9);  // no overshoot
  }
}

TEST_CASE("computed torque cancels the friction its model knows of, and only that", "[computed_torque][model_error]") {
  // E(q, qd) of eq. 2 includes the joint friction: known, it is cancelled and the closed form
  // holds as without friction; unknown (ModelError::knowsFriction = false) it slows the response.
  ArmDescription plant = twoLinkArm();
  for (Link& l : plant.links) l.damping = 0.8, l.coulombFriction = 0.3;
  ModelError unaware;
  unaware.knowsFriction = false;
  const double wn = 10, T = 1e-3;
  const Vec q0 = v2(0.2, 0.4), qd = v2(0.9, -0.5);
  auto worstDeviation = [&](const ArmDescription& model) {
    auto c = makeComputedTorque({Vec::Constant(1, wn * wn), Vec::Constant(1, 2 * wn)});
    const SimulationResult r = run(plant, *c, model, setPoint(TrajectorySpace::Joint, qd), q0, 1.5);
    REQUIRE(r.status == RunStatus::Completed);
    const Mat t = r.recording.matrix("t"), e = r.recording.matrix("e");
    double worst = 0;
    for (int k = 0; k < t.rows(); ++k)
      for (int j = 0; j < 2; ++j)
        worst = std::max(worst, std::abs(e(k, j) - criticallyDamped(qd[j] - q0[j], 0, wn, t(k, 0))) / std::abs(qd[j] - q0[j]));
    return worst;
  };
  const double known = worstDeviation(plant), unknown = worstDeviation(perturbed(plant, unaware));
  INFO("relative deviation from the closed form: friction known " << known << ", unknown " << unknown);
  // Smoothed Coulomb friction (tanh) changes fast near qd = 0, within a period: allow 2 wn T.
  CHECK(known <= 2 * wn * T);
  CHECK(unknown >= 5 * known);
}

TEST_CASE("computed torque tracks a quintic with the closed-form error", "[computed_torque][theory]") {
  // Starting on the trajectory with an offset: the error ignores the trajectory entirely.
  const ArmDescription arm = threeLinkPlanarArm();
  const double wn = 15;
  Vec from(3), to(3), offset(3);
  from << 0.1, 0.5, -0.4;
  to << 1.2, -0.3, 0.6;
  offset << 0.05, -0.03, 0.02;
  auto c = makeComputedTorque({Vec::Constant(3, wn * wn), Vec::Constant(1, 2 * wn)});
  const SimulationResult r = run(arm, *c, arm, quintic(TrajectorySpace::Joint, from, to, 1.0), from - offset, 1.5);
  INFO("status reason: " << r.reason);
  REQUIRE(r.status == RunStatus::Completed);
  const Mat t = r.recording.matrix("t"), e = r.recording.matrix("e");
  double worst = 0;
  for (int k = 0; k < t.rows(); ++k)
    for (int j = 0; j < 3; ++j)
      worst = std::max(worst, std::abs(e(k, j) - criticallyDamped(offset[j], 0, wn, t(k, 0))));
  INFO("max deviation " << worst);
  // The ZOH half-period lag now also acts on the trajectory's own jerk: T/2 |qddd_d| <= 0.5e-3 * 60.
  CHECK(worst <= wn * 1e-3 * offset.cwiseAbs().maxCoeff() + 0.5e-3 * 60 / (wn * wn));
}

TEST_CASE("computed torque with a wrong model settles at e = Kp^-1 Mhat^-1 (g - ghat)", "[computed_torque][model_error]") {
  const ArmDescription model = twoLinkArm();
  const ArmDescription plant = withPayload(model, 0.8);  // a payload the model does not know of
  const Vec kp = v2(100, 60), qd = v2(0.4, 0.7);
  auto c = makeComputedTorque({kp, v2(20, 16)});
  const SimulationResult r = run(plant, *c, model, setPoint(TrajectorySpace::Joint, qd), v2(0, 0), 6.0);
  INFO("status reason: " << r.reason);
  REQUIRE(r.status == RunStatus::Completed);
  Model truth(plant), hat(model);
  const Vec zero = Vec::Zero(2);
  truth.setState(r.finalQ, zero), hat.setState(r.finalQ, zero);
  const Vec dg = truth.gravityTorque() - hat.gravityTorque();
  const Vec formula = kp.cwiseInverse().asDiagonal() * hat.massMatrix().ldlt().solve(dg);
  const Vec e = qd - r.finalQ;
  INFO("measured e = " << e.transpose() << ", formula " << formula.transpose());
  CHECK(e.norm() > 0.01);
  CHECK((e - formula).norm() <= 0.02 * formula.norm());
}

TEST_CASE("joint PD with a wrong gravity model settles at Kp e = g - ghat", "[joint_pd][model_error]") {
  const ArmDescription plant = twoLinkArm();
  ModelError err;
  err.links = {LinkError{1, 0.7, 0.7}, LinkError{2, 1.25, 1.25}};
  const ArmDescription model = perturbed(plant, err);
  const Vec kp = v2(200, 150), qd = v2(0.6, -0.4);
  auto c = makeJointPD({kp, v2(30, 20), true});
  const SimulationResult r = run(plant, *c, model, setPoint(TrajectorySpace::Joint, qd), v2(0, 0), 8.0);
  INFO("status reason: " << r.reason);
  REQUIRE(r.status == RunStatus::Completed);
  Model truth(plant), hat(model);
  truth.setState(r.finalQ, Vec::Zero(2)), hat.setState(r.finalQ, Vec::Zero(2));
  const Vec formula = (truth.gravityTorque() - hat.gravityTorque()).cwiseQuotient(kp);
  const Vec e = qd - r.finalQ;
  INFO("measured e = " << e.transpose() << ", formula " << formula.transpose());
  CHECK(e.norm() > 0.005);
  CHECK((e - formula).norm() <= 0.02 * formula.norm());
  // And without gravity compensation the plant's whole g is the error: Kp e = g(q).
  auto bare = makeJointPD({kp, v2(30, 20), false});
  const SimulationResult rb = run(plant, *bare, plant, setPoint(TrajectorySpace::Joint, qd), v2(0, 0), 8.0);
  truth.setState(rb.finalQ, Vec::Zero(2));
  const Vec eb = qd - rb.finalQ, fb = truth.gravityTorque().cwiseQuotient(kp);
  CHECK((eb - fb).norm() <= 0.02 * fb.norm());
}

TEST_CASE("zero-order hold: critically damped computed torque is stable iff wn T < 1", "[computed_torque][zoh][theory]") {
  // theory.md: ZOH on the exactly linearised double integrator is stable iff Kv T < 2 and
  // Kp T < 2 Kv; with Kp = wn^2, Kv = 2 wn that is wn T < 1. The closed-loop map per period has
  // trace 2 - Kv T - Kp T^2 / 2 and determinant 1 - Kv T + Kp T^2 / 2. The simulated error must
  // follow the sampled-data recursion while it is small (the linear range: |e| <= 0.05 rad).
  const ArmDescription arm = twoLinkArm();
  const double rate = 100, T = 1 / rate;
  const Vec q0 = v2(0.3, 0.5), qd = v2(0.301, 0.499);
  for (double wnT : {0.5, 0.9, 1.1, 1.2}) {
    INFO("wn T = " << wnT);
    const double wn = wnT / T;
    const double tr = 2 - 2 * wnT - wnT * wnT / 2, det = 1 - 2 * wnT + wnT * wnT / 2;
    const double disc = tr * tr - 4 * det;
    const double spectralRadius = std::max(std::abs((tr + std::sqrt(disc)) / 2), std::abs((tr - std::sqrt(disc)) / 2));
    CHECK((spectralRadius < 1) == (wnT < 1));
    auto c = makeComputedTorque({Vec::Constant(1, wn * wn), Vec::Constant(1, 2 * wn)});
    const SimulationResult r = run(arm, *c, arm, setPoint(TrajectorySpace::Joint, qd), q0, 1.0, rate);
    const Mat e = r.recording.matrix("e");
    const int K = 8;
    REQUIRE(e.rows() > K);
    const auto zoh = zeroOrderHoldErrors(qd[0] - q0[0], 0, wn * wn, 2 * wn, T, K);
    double worst = 0, size = 0;
    for (int k = 0; k <= K; ++k) worst = std::max(worst, std::abs(e(k, 0) - zoh[k])), size = std::max(size, std::abs(zoh[k]));
    INFO("first " << K << " samples: max |e - recursion| = " << worst << " of max |e| = " << size);
    // Per period the plant moves M, C qd, g by O(T |qd|): a relative disturbance of ~1e-3 per
    // sample, which the unstable cases amplify by |lambda|^k (about 30 over 8 samples).
    CHECK(worst <= (wnT < 1 ? 0.01 : 0.05) * size);
    if (wnT < 1) {
      CHECK(r.status == RunStatus::Completed);
      CHECK(std::abs(e(e.rows() - 1, 0)) <= 1e-6 * std::abs(qd[0] - q0[0]));
    } else {
      const double last = std::abs(e(e.rows() - 1, 0));
      CHECK((r.status == RunStatus::Diverged || last > 1.0));
    }
  }
}

TEST_CASE("two-link analytic IK: both elbow branches round-trip through the forward kinematics", "[joint_space_ik][ik]") {
  const ArmDescription arm = twoLinkArm(TwoLinkMass::UniformRods, 1.0, 0.7);
  Model model(arm);
  for (bool elbowUp : {true, false}) {
    JointSpaceIKGains g;
    g.kp = v1(100), g.kv = v1(20), g.elbowUp = elbowUp;
    JointSpaceIK ik(g);
    for (const Vec& x : {v2(1.2, 0.5), v2(-0.4, 1.1), v2(0.2, -1.5), v2(0.35, 0.05)}) {
      bool reached = false;
      const Vec q = ik.inverseKinematics(model, x, v2(0, 0), reached);
      CAPTURE(elbowUp, x.transpose(), q.transpose());
      CHECK(reached);
      CHECK((elbowUp ? q[1] < 0 : q[1] > 0));
      model.setState(q, Vec::Zero(2));
      CHECK_THAT(Mat(model.taskPosition()), WithinAbsMatrix(x, 1e-12));
    }
    bool reached = true;
    ik.inverseKinematics(model, v2(2.0, 0.5), v2(0, 0), reached);
    CHECK_FALSE(reached);
  }
}

TEST_CASE("damped least-squares IK round-trips on the redundant and the spatial arm", "[joint_space_ik][ik]") {
  JointSpaceIKGains g;
  g.kp = v1(100), g.kv = v1(20);
  JointSpaceIK ik(g);
  {
    Model model(threeLinkPlanarArm());
    bool reached = false;
    const Vec x = v2(1.2, 0.9);
    const Vec q = ik.inverseKinematics(model, x, threeLinkPlanarArm().poses.at("ready"), reached);
    CHECK(reached);
    model.setState(q, Vec::Zero(3));
    CHECK_THAT(Mat(model.taskPosition()), WithinAbsMatrix(x, 1e-11));
  }
  {
    const ArmDescription arm = spatialArm();
    Model model(arm);
    Vec qTrue = arm.poses.at("ready");
    qTrue += Vec::Constant(arm.dof(), 0.15);
    model.setState(qTrue, Vec::Zero(arm.dof()));
    const Vec x = model.taskPosition();  // position and rotation vector
    bool reached = false;
    const Vec q = ik.inverseKinematics(model, x, arm.poses.at("ready"), reached);
    CHECK(reached);
    model.setState(q, Vec::Zero(arm.dof()));
    CHECK_THAT(Mat(model.endEffectorPosition()), WithinAbsMatrix(x.head<3>(), 1e-10));
    CHECK(orientationError(Eigen::AngleAxisd(x.tail<3>().norm(), x.tail<3>().normalized()).toRotationMatrix(),
                           model.endEffectorOrientation()).norm() <= 1e-10);
  }
}

TEST_CASE("joint-based architecture tracks a Cartesian circle (analytic and differenced qdd_d)", "[joint_space_ik][theory]") {
  // Perfect model and the exact q_d(t) from IK: computed torque leaves only the ZOH lag on the
  // feedforward, an acceleration error of about (T/2) |qddd_d|, i.e. a tip error of about
  // (T/2) |xddd_d| / Kp = 0.5e-3 * 0.3 pi^3 / 400 = 1.2e-5 m; we allow 1e-4 m (J^-1's scaling).
  // The backward difference lags qdd_d by another half period and a period's worth of
  // start-up (qdd_d = 0 at the first sample): allow 1e-3 m.
  const ArmDescription arm = twoLinkArm();
  const Vec centre = v2(1.2, 0.4);
  const double radius = 0.3, period = 2.0;
  const TrajectoryPtr path = circle(centre, radius, period);
  const TrajectoryPoint p0 = path->at(0);
  Model model(arm);
  for (bool elbowUp : {true, false}) {
    for (auto acc : {JointSpaceIKGains::Acceleration::Analytic, JointSpaceIKGains::Acceleration::NumericalDifference}) {
      JointSpaceIKGains g;
      g.kp = v1(400), g.kv = v1(40), g.elbowUp = elbowUp, g.acceleration = acc;
      JointSpaceIK c(g);
      bool reached = false;
      const Vec q0 = c.inverseKinematics(model, p0.position, v2(0, 0), reached);
      model.setState(q0, Vec::Zero(2));
      const Vec qd0 = model.jacobian().lu().solve(p0.velocity);
      const SimulationResult r = run(arm, c, arm, path, q0, period, 1000, qd0);
      INFO("status reason: " << r.reason);
      REQUIRE(r.status == RunStatus::Completed);
      const Mat e = r.recording.matrix("e"), q = r.recording.matrix("q");
      double worst = 0;
      for (int k = 0; k < e.rows(); ++k) worst = std::max(worst, e.row(k).norm());
      CAPTURE(elbowUp, static_cast<int>(acc), worst);
      CHECK(worst <= (acc == JointSpaceIKGains::Acceleration::Analytic ? 1e-4 : 1e-3));
      CHECK((elbowUp ? q.col(1).maxCoeff() < 0 : q.col(1).minCoeff() > 0));  // the branch is kept
      // reset() clears the differencing memory: a second run is the same run.
      const SimulationResult again = run(arm, c, arm, path, q0, period, 1000, qd0);
      CHECK_THAT(again.recording.matrix("tau_cmd"), WithinAbsMatrix(r.recording.matrix("tau_cmd"), 0));
    }
  }
}

TEST_CASE("joint-based architecture with DLS IK on the redundant arm", "[joint_space_ik]") {
  const ArmDescription arm = threeLinkPlanarArm();
  const TrajectoryPtr path = circle(v2(1.2, 0.6), 0.3, 2.0);
  JointSpaceIKGains g;
  g.kp = v1(400), g.kv = v1(40);
  JointSpaceIK c(g);
  Model model(arm);
  bool reached = false;
  const Vec q0 = c.inverseKinematics(model, path->at(0).position, arm.poses.at("ready"), reached);
  REQUIRE(reached);
  const SimulationResult r = run(arm, c, arm, path, q0, 2.0);
  INFO("status reason: " << r.reason);
  REQUIRE(r.status == RunStatus::Completed);
  const Mat e = r.recording.matrix("e");
  double worst = 0;
  for (int k = 0; k < e.rows(); ++k) worst = std::max(worst, e.row(k).norm());
  INFO("worst tip error " << worst);
  // From rest onto a moving circle: the start transient is bounded by the circle's speed / wn.
  CHECK(worst <= 0.3 * M_PI / 20);
  CHECK(e.row(e.rows() - 1).norm() <= 1e-4);
  for (const Event& ev : r.events) CHECK(ev.kind != "ik_failed");
}

TEST_CASE("joint controllers check their gains", "[gains]") {
  CHECK_THROWS_WITH(makeComputedTorque({v2(100, -1), v2(20, 20)}),
                    "JointComputedTorque: 'kp' must be finite and >= 0, got -1 at index 2");
  CHECK_THROWS_WITH(makeJointPD({Vec(), v1(1)}), "JointPD: 'kp' must have at least 1 value, got 0");
  CHECK_THROWS_WITH(makeAlphaBeta({NAN, 1}), Contains("'kp' must be finite"));
  JointSpaceIKGains g;
  g.kp = v1(1), g.kv = v1(1), g.ikIterations = 0;
  CHECK_THROWS_WITH(makeJointSpaceIK(g), "JointSpaceIK: 'ikIterations' must be >= 1, got 0");
  // Sizes are known at the first sample.
  auto c = makeComputedTorque({Vec::Constant(3, 100), v1(20)});
  CHECK_THROWS_WITH(run(twoLinkArm(), *c, twoLinkArm(), setPoint(TrajectorySpace::Joint, v2(0, 0)), v2(0, 0), 0.1),
                    Contains("JointComputedTorque: 'kp' has 3 values, expected 1 or 2 (the arm's dof)"));
  auto pd = makeJointPD({v1(1), v1(1)});
  CHECK_THROWS_WITH(run(twoLinkArm(), *pd, twoLinkArm(), setPoint(TrajectorySpace::Task, v2(1, 1)), v2(0, 0), 0.1),
                    Contains("JointPD: needs a joint-space trajectory (desired q), got a task-space one"));
}

TEST_CASE("joint-based architecture: an unreachable x_d is reported once per excursion", "[joint_space_ik][singularity]") {
  // The path leaves the workspace (|x| > l1 + l2 = 2) twice. Outside, IK points the stretched arm
  // at x_d (q2 = 0, where J is singular too): one "ik_failed" and one "singularity" per excursion,
  // finite torques throughout. Re-entering from the stretch, q2_d(t) ~ sqrt(t) has an unbounded
  // rate (qd_d = J^-1 xd_d): the damped inverse keeps qd_d finite there.
  const ArmDescription arm = twoLinkArm();
  const TrajectoryPtr path = viaPoints(TrajectorySpace::Task, {v2(1.2, 0.6), v2(2.2, 0.3), v2(1.2, 0.6), v2(2.3, 0.0), v2(1.3, 0.4)},
                                       {0.0, 1.0, 2.0, 3.0, 4.0});
  JointSpaceIKGains g;
  g.kp = v1(100), g.kv = v1(20);
  g.singularity.method = SingularityHandling::Method::DampedLeastSquares;
  JointSpaceIK c(g);
  Model model(arm);
  bool reached = false;
  const Vec q0 = c.inverseKinematics(model, v2(1.2, 0.6), v2(0, 0), reached);
  REQUIRE(reached);
  const SimulationResult r = run(arm, c, arm, path, q0, 5.0);
  INFO("status reason: " << r.reason);
  REQUIRE(r.status == RunStatus::Completed);
  int ikFailed = 0, singular = 0;
  for (const Event& e : r.events) ikFailed += e.kind == "ik_failed", singular += e.kind == "singularity";
  CHECK(ikFailed == 2);
  CHECK(singular == 2);
  CHECK(r.recording.matrix("tau_cmd").allFinite());
  CHECK(r.metrics.finalError <= 1e-3);  // back inside, it tracks again
}
