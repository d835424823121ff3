// The simulation loop against independent integrations written here (classic RK4 of the closed
// forms): zero-order hold, computation delay, saturation, the spring-mass-damper's free response,
// energy conservation, disturbances, noise, and divergence reported as a result.
#include <cmath>
#include <functional>

#include "engine/model.hpp"
#include "engine/simulation.hpp"
#include "kinematics_oracle.hpp"
#include "support/matchers.hpp"
#include "two_link_oracle.hpp"

using namespace osclab;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using osclab::test::TwoLinkClosedForm;
using osclab::test::WithinAbsMatrix;

namespace {

Vec v2(double a, double b) {
  Vec v(2);
  v << a, b;
  return v;
}

/// A controller given by a function of (t, q, qd): for tests that need an exact control law.
class LambdaController final : public Controller {
 public:
  using Law = std::function<Vec(double, const Vec&, const Vec&)>;
  explicit LambdaController(Law law, std::string name = "test_law") : law_(std::move(law)), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  Vec torque(const ControlContext& ctx) override { return law_(ctx.t, ctx.q, ctx.qd); }

 private:
  Law law_;
  std::string name_;
};

/// Classic RK4 of x' = f(x) over [0, T] with `steps` equal steps.
template <typename F>
Vec rk4(const F& f, Vec x, double T, int steps) {
  const double h = T / steps;
  for (int i = 0; i < steps; ++i) {
    const Vec k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

/// The two-link arm under a sampled law with the torque held between samples (optionally
/// delayed by one sample, optionally clipped), integrated with RK4 of the closed form.
/// Returns the state [q; qd] at every sample (rows).
Mat heldTorqueReference(const TwoLinkClosedForm& cf, const LambdaController::Law& law, const Vec& x0, double rate,
                        int samples, bool delay, double limit = INFINITY, int substeps = 50) {
  Mat out(samples + 1, 4);
  Vec x = x0, pending = Vec::Zero(2);
  for (int k = 0; k <= samples; ++k) {
    out.row(k) = x.transpose();
    const double t = k / rate;
    Vec tau = law(t, x.head(2), x.tail(2)).cwiseMax(-limit).cwiseMin(limit);
    if (delay) std::swap(tau, pending);  // apply the previous sample's torque
    auto f = [&](const Vec& s) {
      Vec d(4);
      d << s.tail(2), cf.qdd(s.head(2), s.tail(2), tau);
      return d;
    };
    x = rk4(f, x, 1.0 / rate, substeps);
  }
  return out;
}

Mat stateRows(const SimulationResult& r) {
  Mat out(r.recording.rows(), 4);
  out << r.recording.matrix("q"), r.recording.matrix("qd");
  return out;
}

}  // namespace

TEST_CASE("zero-order hold: the state matches an RK4 integration of the held-torque equations",
          "[simulation][zoh]") {
  const bool delay = GENERATE(false, true);
  CAPTURE(delay);
  const ArmDescription arm = twoLinkArm();
  const TwoLinkClosedForm cf(TwoLinkMass::UniformRods, 1, 1, 1, 1);
  // A state- and time-dependent law: a held torque differs visibly from a continuous one.
  const LambdaController::Law law = [](double t, const Vec& q, const Vec& qd) {
    return Vec(v2(15 + 3 * std::sin(5 * t) - 20 * (q[0] - 0.4) - 8 * qd[0],
                  5 + 2 * std::cos(3 * t) - 10 * (q[1] + 0.3) - 3 * qd[1]));
  };
  const double rate = 20;  // slow sampling: the hold matters
  const int samples = 40;  // 2 s
  LambdaController controller(law);
  SimulationOptions opt;
  opt.q0 = v2(0.1, 0.2);
  opt.qd0 = v2(0.0, -0.5);
  opt.duration = samples / rate;
  opt.controlRate = rate;
  opt.computationDelay = delay;
  opt.accuracy = GENERATE(1e-8, 1e-10);
  CAPTURE(opt.accuracy);
  const SimulationResult r = simulate(arm, controller, arm, opt);
  REQUIRE(r.status == RunStatus::Completed);
  REQUIRE(r.recording.rows() == samples + 1);
  Vec x0(4);
  x0 << opt.q0, opt.qd0;
  const Mat ref = heldTorqueReference(cf, law, x0, rate, samples, delay, INFINITY, 500);
  // The global error of the error-controlled plant is a small multiple of its accuracy times
  // the state's size (measured: 1.7 accuracy |x|max, at 1e-8 and 1e-10); RK4 with 500 substeps
  // per period is good to 2e-10.
  const double tol = 5 * opt.accuracy * ref.cwiseAbs().maxCoeff() + 1e-9;
  CAPTURE((stateRows(r) - ref).cwiseAbs().maxCoeff(), tol);
  CHECK_THAT(stateRows(r), WithinAbsMatrix(ref, tol));

  // The applied torque is the commanded one, held (and with delay one sample late, 0 at first).
  const Mat tau = r.recording.matrix("tau"), cmd = r.recording.matrix("tau_cmd");
  if (!delay) {
    CHECK_THAT(tau, WithinAbsMatrix(cmd, 0));
  } else {
    CHECK_THAT(Mat(tau.row(0)), WithinAbsMatrix(Mat::Zero(1, 2), 0));
    CHECK_THAT(Mat(tau.bottomRows(samples)), WithinAbsMatrix(Mat(cmd.topRows(samples)), 0));
  }

  // The same law applied continuously (no hold) ends far away: the hold is real.
  auto continuous = [&](const Vec& xs, double t0, double T, int steps) {
    Vec xc = xs;
    const double hc = T / steps;
    for (int i = 0; i < steps; ++i) {
      const double t = t0 + i * hc;
      auto f = [&](double tt, const Vec& z) {
        Vec d(4);
        d << z.tail(2), cf.qdd(z.head(2), z.tail(2), law(tt, z.head(2), z.tail(2)));
        return d;
      };
      const Vec k1 = f(t, xc), k2 = f(t + hc / 2, xc + hc / 2 * k1), k3 = f(t + hc / 2, xc + hc / 2 * k2),
                k4 = f(t + hc, xc + hc * k3);
      xc += hc / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return xc;
  };
  const Vec xContinuous = continuous(x0, 0.0, samples / rate, 20000);
  CHECK((ref.row(samples).transpose() - xContinuous).norm() > 1e-2);
}

TEST_CASE("fixed-step RK4 and Runge-Kutta-Nystrom converge at fourth order to the held-torque reference",
          "[simulation][zoh][integrator]") {
  const IntegratorKind kind = GENERATE(IntegratorKind::RungeKutta4, IntegratorKind::RungeKuttaNystrom4);
  CAPTURE(static_cast<int>(kind));
  const ArmDescription arm = twoLinkArm();
  const TwoLinkClosedForm cf(TwoLinkMass::UniformRods, 1, 1, 1, 1);
  const LambdaController::Law law = [](double t, const Vec& q, const Vec& qd) {
    return Vec(v2(15 + 3 * std::sin(5 * t) - 20 * (q[0] - 0.4) - 8 * qd[0],
                  5 + 2 * std::cos(3 * t) - 10 * (q[1] + 0.3) - 3 * qd[1]));
  };
  const double rate = 20;
  const int samples = 40;
  Vec x0(4);
  x0 << 0.1, 0.2, 0.0, -0.5;
  const Mat ref = heldTorqueReference(cf, law, x0, rate, samples, false, INFINITY, 500);
  // Internal steps of 1, 0.5 and 0.25 ms: each halving divides a fourth-order method's global
  // error by 2^4 = 16 (asymptotically: accept 12..20; the last ratio also carries the
  // reference's own error of ~2e-10, so only > 10 is asked of it).
  std::vector<double> err;
  for (int m : {50, 100, 200}) {
    LambdaController controller(law);
    SimulationOptions opt;
    opt.q0 = x0.head(2);
    opt.qd0 = x0.tail(2);
    opt.duration = samples / rate;
    opt.controlRate = rate;
    opt.integrator = kind;
    opt.maxStepSize = 1 / rate / m;
    const SimulationResult r = simulate(arm, controller, arm, opt);
    REQUIRE(r.status == RunStatus::Completed);
    err.push_back((stateRows(r) - ref).cwiseAbs().maxCoeff());
  }
  CAPTURE(err[0], err[1], err[2]);
  CHECK(err[0] / err[1] > 12);
  CHECK(err[0] / err[1] < 20);
  CHECK(err[1] / err[2] > 10);
  CHECK(err[1] > 1e-8);  // well above the reference's own error (2e-10): the ratios are the methods'
  // Without error control the fixed step is the whole story: this swing under a torque held at
  // 20 Hz ends about 2e-6 off at 1 ms steps (RK Merson at its default accuracy: ~5e-7).
  CHECK(err[0] < 1e-5);
}

TEST_CASE("fixed-step RK4 and Runge-Kutta-Nystrom at 1 kHz under computed torque: within 1e-8 of an accurate run",
          "[simulation][integrator]") {
  // The case the fixed-step integrators are for (issue 7): a closed loop sampled at 1 kHz, one
  // step per control period. The reference is RK Merson at accuracy 1e-12 with steps <= 0.1 ms.
  const IntegratorKind kind = GENERATE(IntegratorKind::RungeKutta4, IntegratorKind::RungeKuttaNystrom4);
  const ArmDescription arm = twoLinkArm();
  const TwoLinkClosedForm cf(TwoLinkMass::UniformRods, 1, 1, 1, 1);
  // Computed torque from the closed form toward a moving target: M (qdd_d + Kv ed + Kp e) + C qd + g.
  const LambdaController::Law law = [&](double t, const Vec& q, const Vec& qd) {
    const Vec qdes = v2(0.5 * std::sin(2 * t), 1.0 - 0.5 * std::cos(3 * t));
    const Vec qddes = v2(std::cos(2 * t), 1.5 * std::sin(3 * t));
    const Vec qdddes = v2(-2 * std::sin(2 * t), 4.5 * std::cos(3 * t));
    const Vec a = qdddes + 20 * (qddes - qd) + 100 * (qdes - q);
    return Vec(cf.M(q) * a + cf.Cqd(q, qd) + cf.gq(q));
  };
  SimulationOptions opt;
  opt.q0 = v2(0.2, 0.4);
  opt.duration = 5;
  opt.integrator = kind;
  LambdaController c1(law), c2(law);
  const SimulationResult fast = simulate(arm, c1, arm, opt);
  CHECK(fast.integrator == integratorName(kind));
  opt.integrator = IntegratorKind::RungeKuttaMerson;
  opt.accuracy = 1e-12;
  opt.maxStepSize = 1e-4;
  const SimulationResult ref = simulate(arm, c2, arm, opt);
  CHECK(ref.integrator == "runge_kutta_merson");
  REQUIRE(fast.status == RunStatus::Completed);
  REQUIRE(ref.status == RunStatus::Completed);
  CAPTURE((stateRows(fast) - stateRows(ref)).cwiseAbs().maxCoeff());
  CHECK_THAT(stateRows(fast), WithinAbsMatrix(stateRows(ref), 1e-8));
}

TEST_CASE("integrator names round-trip and the default is RK Merson", "[simulation][integrator]") {
  for (const std::string& name : integratorNames()) {
    const auto kind = integratorFromName(name);
    REQUIRE(kind);
    CHECK(integratorName(*kind) == name);
  }
  CHECK(integratorNames().front() == "runge_kutta_merson");
  CHECK(SimulationOptions().integrator == IntegratorKind::RungeKuttaMerson);
  CHECK_FALSE(integratorFromName("rk4"));
}

TEST_CASE("zero-order hold at 1 kHz with saturation matches the clipped held-torque reference",
          "[simulation][zoh][saturation]") {
  const ArmDescription arm = twoLinkArm();
  const TwoLinkClosedForm cf(TwoLinkMass::UniformRods, 1, 1, 1, 1);
  const LambdaController::Law law = [](double, const Vec& q, const Vec& qd) {
    return Vec(v2(-60 * (q[0] - 1.0) - 10 * qd[0], -60 * (q[1] + 0.5) - 10 * qd[1]));
  };
  LambdaController controller(law);
  SimulationOptions opt;
  opt.duration = 1.0;
  opt.torqueLimit = v2(25, 25);
  const SimulationResult r = simulate(arm, controller, arm, opt);
  REQUIRE(r.status == RunStatus::Completed);
  const Mat ref = heldTorqueReference(cf, law, Vec::Zero(4), 1000, 1000, false, 25, 4);
  CHECK_THAT(stateRows(r), WithinAbsMatrix(ref, 1e-7));

  // Saturation: clipped torques, counted per sample, reported once.
  const Mat tau = r.recording.matrix("tau"), cmd = r.recording.matrix("tau_cmd");
  int expected = 0;
  for (int k = 0; k < tau.rows(); ++k) {
    if ((cmd.row(k).array().abs() > 25).any()) ++expected;
    for (int i = 0; i < 2; ++i) CHECK(tau(k, i) == std::clamp(cmd(k, i), -25.0, 25.0));
  }
  REQUIRE(expected > 0);
  CHECK(r.saturatedSamples == expected);
  int saturationEvents = 0;
  for (const Event& e : r.events)
    if (e.kind == "saturation") {
      ++saturationEvents;
      CHECK(e.t == 0.0);  // the first sample already asks for 60 N m
      CHECK_THAT(e.detail, Contains(std::to_string(expected) + " samples"));
    }
  CHECK(saturationEvents == 1);
  CHECK_THAT(r.metrics.peakTorque, WithinAbs(25, 0));
}

TEST_CASE("energy is conserved by the undamped, unforced arms over 10 s", "[simulation][energy]") {
  struct Case {
    std::string label;
    ArmDescription arm;
    Vec q0;
  };
  auto c = GENERATE(as<Case>{}, Case{"two_link", twoLinkArm(), v2(0.3, 0.5)},
                    Case{"two_link_point", twoLinkArm(TwoLinkMass::PointMasses), v2(-0.5, 1.0)},
                    Case{"three_link", threeLinkPlanarArm(), threeLinkPlanarArm().poses.at("ready")},
                    Case{"spatial", spatialArm(), spatialArm().poses.at("ready")});
  CAPTURE(c.label);
  ZeroTorque none;
  SimulationOptions opt;
  opt.q0 = c.q0;
  opt.duration = 10.0;
  opt.controlRate = 100;  // the held torque is zero: the rate only sets the recording
  const SimulationResult r = simulate(c.arm, none, c.arm, opt);
  REQUIRE(r.status == RunStatus::Completed);
  Model model(c.arm);
  const Mat q = r.recording.matrix("q"), qd = r.recording.matrix("qd");
  auto energy = [&](int k) {
    model.setState(q.row(k).transpose(), qd.row(k).transpose());
    return 0.5 * qd.row(k).dot(model.massMatrix() * qd.row(k).transpose()) +
           test::potentialEnergy(c.arm, q.row(k).transpose());
  };
  const double E0 = energy(0);
  double worst = 0, maxKinetic = 0;
  for (int k = 0; k < q.rows(); ++k) {
    worst = std::max(worst, std::abs(energy(k) - E0));
    model.setState(q.row(k).transpose(), qd.row(k).transpose());
    maxKinetic = std::max(maxKinetic, 0.5 * qd.row(k).dot(model.massMatrix() * qd.row(k).transpose()));
  }
  CAPTURE(E0, worst, maxKinetic);
  REQUIRE(maxKinetic > 0.5);  // the arm really moved (energy is exchanged)
  // Error control at relative accuracy 1e-8 per step: over 10 s the drift stays well below 1e-6
  // of the energy exchanged.
  CHECK(worst < 1e-6 * maxKinetic);
}

TEST_CASE("spring-mass-damper free response matches an RK4 solution of m xdd + b xd + q x^3 = 0",
          "[simulation][spring]") {
  SpringMassDamper smd;
  smd.mass = 2.0;
  smd.damping = 0.3;
  smd.cubicStiffness = 4.0;
  ZeroTorque none;
  SimulationOptions opt;
  opt.q0 = Vec::Constant(1, 1.2);
  opt.qd0 = Vec::Constant(1, -0.5);
  opt.duration = 10.0;
  opt.controlRate = 100;
  const SimulationResult r = simulate(smd, none, smd, opt);
  REQUIRE(r.status == RunStatus::Completed);
  const Mat x = r.recording.matrix("q"), xd = r.recording.matrix("qd");
  auto f = [&](const Vec& s) {
    Vec d(2);
    d << s[1], -(smd.damping * s[1] + smd.cubicStiffness * s[0] * s[0] * s[0]) / smd.mass;
    return d;
  };
  Vec s = v2(1.2, -0.5);
  double worst = 0;
  for (int k = 0; k < x.rows(); ++k) {
    worst = std::max({worst, std::abs(x(k, 0) - s[0]), std::abs(xd(k, 0) - s[1])});
    s = rk4(f, s, 0.01, 100);
  }
  CAPTURE(worst);
  CHECK(worst < 1e-7);
  // It oscillates and decays: the reference is not trivial.
  CHECK(x.col(0).minCoeff() < -0.5);
  CHECK(std::abs(x(x.rows() - 1, 0)) < 1.2);
}

TEST_CASE("the spring-mass-damper as a Model: M = m, C qd = b xd, g = q x^3, J = 1", "[model][spring]") {
  SpringMassDamper smd;
  smd.mass = 1.5;
  smd.damping = 0.7;
  smd.cubicStiffness = 3.0;
  Model model(smd);
  model.setState(Vec::Constant(1, 0.8), Vec::Constant(1, -1.1));
  CHECK_THAT(model.massMatrix()(0, 0), WithinAbs(1.5, 1e-14));
  CHECK_THAT(model.coriolisTimesQdot()[0], WithinAbs(0.7 * -1.1, 1e-14));
  CHECK_THAT(model.gravityTorque()[0], WithinAbs(3.0 * 0.8 * 0.8 * 0.8, 1e-14));
  CHECK_THAT(model.inverseDynamics(Vec::Constant(1, 2.0))[0], WithinAbs(1.5 * 2 + 0.7 * -1.1 + 3.0 * 0.512, 1e-13));
  CHECK_THAT(model.forwardDynamics(Vec::Constant(1, 1.0))[0], WithinAbs((1.0 + 0.77 - 1.536) / 1.5, 1e-13));
  CHECK(model.jacobian() == Mat::Ones(1, 1));
  CHECK(model.taskPosition()[0] == 0.8);
  CHECK(model.taskVelocity()[0] == -1.1);
  CHECK(model.jacobianDotTimesQdot()[0] == 0.0);
}

TEST_CASE("a disturbance force acts on the end effector over its window", "[simulation][disturbance]") {
  // A free mass (no spring, no damping): the velocity gain is the impulse over the mass.
  SpringMassDamper smd;
  smd.mass = 2.0;
  smd.damping = 0;
  smd.cubicStiffness = 0;
  ZeroTorque none;
  SimulationOptions opt;
  opt.duration = 0.5;
  opt.disturbances = {Disturbance{Vec3(3, 0, 0), 0.1, 0.3}};
  const SimulationResult r = simulate(smd, none, smd, opt);
  REQUIRE(r.status == RunStatus::Completed);
  // Sampled window: intervals [t_k, t_k+1) with 0.1 <= t_k < 0.3 (200 of 1 ms): impulse 0.6 N s.
  CHECK_THAT(r.finalQd[0], WithinAbs(0.3, 1e-9));
  // x(T) = 1/2 a (0.2)^2 + v (0.5 - 0.3), a = 1.5 m/s^2
  CHECK_THAT(r.finalQ[0], WithinAbs(0.5 * 1.5 * 0.04 + 0.3 * 0.2, 1e-9));
}

TEST_CASE("sensor noise is seeded and reaches only the controller's measurement", "[simulation][noise]") {
  const ArmDescription arm = twoLinkArm();
  std::vector<double> seen;
  const Vec qTrue0 = v2(0.3, -0.2);
  LambdaController probe([&](double t, const Vec& q, const Vec&) {
    if (t == 0) seen.push_back(q[0] - qTrue0[0]);
    return Vec(Vec::Zero(2));
  });
  SimulationOptions opt;
  opt.q0 = qTrue0;
  opt.duration = 0.2;
  const SimulationResult clean = simulate(arm, probe, arm, opt);
  opt.noise = SensorNoise{0.01, 0.1, 7};
  const SimulationResult noisy = simulate(arm, probe, arm, opt);
  const SimulationResult again = simulate(arm, probe, arm, opt);
  opt.noise.seed = 8;
  const SimulationResult other = simulate(arm, probe, arm, opt);
  // Zero torque whatever is measured: the plant's motion is the same with and without noise.
  CHECK_THAT(noisy.recording.matrix("q"), WithinAbsMatrix(clean.recording.matrix("q"), 0));
  REQUIRE(seen.size() == 4);
  CHECK(seen[0] == 0.0);
  CHECK(seen[1] != 0.0);
  CHECK(seen[1] == seen[2]);  // same seed, same noise
  CHECK(seen[3] != seen[1]);

  // The measured noise has the stated standard deviation (10001 samples: within 5 %).
  std::vector<double> dq;
  LambdaController sampler([&](double t, const Vec& q, const Vec&) {
    (void)t;
    dq.push_back(q[1]);
    return Vec(Vec::Zero(2));
  });
  SimulationOptions still;
  still.q0 = v2(-1.5707963267948966, 0);  // hanging straight down: stays at rest
  still.duration = 10;
  still.noise = SensorNoise{0.01, 0, 3};
  simulate(arm, sampler, arm, still);
  double mean = 0, var = 0;
  for (double v : dq) mean += v;
  mean /= dq.size();
  for (double v : dq) var += (v - mean) * (v - mean);
  var /= dq.size() - 1;
  CHECK_THAT(std::sqrt(var), WithinAbs(0.01, 5e-4));
}

TEST_CASE("divergence is a result with its time and reason", "[simulation][divergence]") {
  SpringMassDamper freeMass;
  freeMass.mass = 1.0;
  freeMass.damping = 0;
  freeMass.cubicStiffness = 0;

  SECTION("speed bound: a constant force of 1000 N passes 100.5 m/s at t = 0.1005 s") {
    LambdaController push([](double, const Vec&, const Vec&) { return Vec(Vec::Constant(1, 1000.0)); });
    SimulationOptions opt;
    opt.duration = 1.0;
    opt.maxJointSpeed = 100.5;
    const SimulationResult r = simulate(freeMass, push, freeMass, opt);
    CHECK(r.status == RunStatus::Diverged);
    CHECK_THAT(r.endTime, WithinAbs(0.101, 1e-12));  // the first sample after the crossing
    CHECK_THAT(r.reason, Contains("qd1 = 101 m/s exceeds 100.5 at t = 0.101 s"));
    CHECK(r.recording.rows() == 101);  // samples 0 .. 0.100 were recorded
  }
  SECTION("angle bound: 10 m/s passes 5.055 m at t = 0.5055 s") {
    ZeroTorque none;
    SimulationOptions opt;
    opt.qd0 = Vec::Constant(1, 10.0);
    opt.duration = 1.0;
    opt.maxJointAngle = 5.055;
    const SimulationResult r = simulate(freeMass, none, freeMass, opt);
    CHECK(r.status == RunStatus::Diverged);
    CHECK_THAT(r.endTime, WithinAbs(0.506, 1e-12));
    CHECK_THAT(r.reason, Contains("q1 = 5.06 m exceeds 5.055 at t = 0.506 s"));
  }
  SECTION("an exploding arm under positive feedback ends as diverged, never throws or hangs") {
    const ArmDescription arm = twoLinkArm();
    LambdaController unstable([](double, const Vec& q, const Vec& qd) { return Vec(1e6 * q + 1e3 * qd); });
    SimulationOptions opt;
    opt.q0 = v2(0.01, 0.0);
    opt.duration = 5.0;
    opt.maxJointSpeed = INFINITY;
    opt.maxJointAngle = INFINITY;
    const IntegratorKind kind = GENERATE(IntegratorKind::RungeKuttaMerson, IntegratorKind::ExplicitEuler,
                                         IntegratorKind::RungeKutta4, IntegratorKind::RungeKuttaNystrom4);
    opt.integrator = kind;
    SimulationResult r;
    REQUIRE_NOTHROW(r = simulate(arm, unstable, arm, opt));
    CHECK(r.status == RunStatus::Diverged);
    CHECK(r.endTime < 5.0);
    CHECK_FALSE(r.reason.empty());
  }
}

TEST_CASE("controller failures are errors naming the controller and the sample time", "[simulation][errors]") {
  const ArmDescription arm = twoLinkArm();
  SimulationOptions opt;
  opt.duration = 0.1;
  SECTION("a throwing controller") {
    LambdaController c([](double t, const Vec&, const Vec&) -> Vec {
      if (t >= 0.0125) throw std::runtime_error("boom");
      return Vec::Zero(2);
    });
    CHECK_THROWS_WITH(simulate(arm, c, arm, opt), "t = 0.013 s: boom");
  }
  SECTION("wrong size") {
    LambdaController c([](double, const Vec&, const Vec&) { return Vec(Vec::Zero(3)); }, "three_out");
    CHECK_THROWS_WITH(simulate(arm, c, arm, opt), Contains("controller 'three_out' returned 3 torques at t = 0 s"));
  }
  SECTION("non-finite torque") {
    LambdaController c([](double t, const Vec&, const Vec&) { return Vec(v2(0, t > 0.05 ? NAN : 0.0)); }, "nan_out");
    CHECK_THROWS_WITH(simulate(arm, c, arm, opt),
                      Contains("controller 'nan_out' returned a non-finite torque (tau2 = nan) at t = 0.051 s"));
  }
}

TEST_CASE("bad simulation options are refused naming the option", "[simulation][errors]") {
  const ArmDescription arm = twoLinkArm();
  ZeroTorque none;
  auto refuse = [&](const std::function<void(SimulationOptions&)>& change, const std::string& what) {
    SimulationOptions opt;
    change(opt);
    CHECK_THROWS_WITH(simulate(arm, none, arm, opt), Contains(what));
  };
  refuse([](SimulationOptions& o) { o.duration = -1; }, "option 'duration' must be finite and > 0, got -1");
  refuse([](SimulationOptions& o) { o.controlRate = 0; }, "option 'controlRate'");
  refuse([](SimulationOptions& o) { o.q0 = Vec::Zero(3); }, "option 'q0' must have 2 entries, got 3");
  refuse([](SimulationOptions& o) { o.qd0 = v2(0, NAN); }, "option 'qd0' must be finite");
  refuse([](SimulationOptions& o) { o.accuracy = 0; }, "option 'accuracy'");
  refuse([](SimulationOptions& o) { o.torqueLimit = v2(1, -1); }, "option 'torqueLimit' entry 2 must be > 0, got -1");
  refuse([](SimulationOptions& o) { o.noise.qStd = -0.1; }, "option 'noise.qStd'");
  refuse([](SimulationOptions& o) { o.disturbances = {Disturbance{Vec3(1, 0, 0), 1.0, 0.5}}; }, "disturbance 1");
  CHECK_THROWS_WITH(simulate(arm, none, threeLinkPlanarArm(), SimulationOptions{}),
                    Contains("does not fit the plant 'two_link'"));
}
