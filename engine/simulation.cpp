// The simulation loop: a Simbody plant under a sampled controller with zero-order hold.
#include "engine/simulation.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "engine/simbody_system.hpp"

namespace osclab {

namespace {

using detail::SimbodySystem;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// "t = 0.123 s: " as the prefix of messages about a sample.
std::string atTime(double t) { return "t = " + num(t) + " s"; }

void requireFinitePositive(double v, const char* option) {
  if (!std::isfinite(v) || v <= 0)
    throw std::invalid_argument(cat("simulate: option '", option, "' must be finite and > 0, got ", v));
}

void requireVector(const Vec& v, int n, const char* option) {
  if (v.size() != n)
    throw std::invalid_argument(cat("simulate: option '", option, "' must have ", n, " entries, got ", v.size()));
  if (!v.allFinite()) throw std::invalid_argument(cat("simulate: option '", option, "' must be finite"));
}

/// The fixed-step methods' step when no maxStepSize is given: the control period, but at most
/// 1 ms (slow control rates are substepped, so the accuracy does not depend on the rate).
constexpr double kFixedMaxStep = 1e-3;

/// Advances the plant over one control period [t_k, t_k+1]. The held inputs (joint torques, the
/// disturbance) live in the state's discrete variables: write them into inputs(), then advance().
class PlantStepper {
 public:
  virtual ~PlantStepper() = default;
  /// The plant at the current sample, realized to Velocity.
  virtual const SimTK::State& state() const = 0;
  /// The state whose discrete variables hold the inputs for the next period.
  virtual SimTK::State& inputs() = 0;
  /// Integrates to tNext; an empty string on success, otherwise why the run cannot go on.
  virtual std::string advance(double t, double tNext) = 0;
};

/// One of Simbody's error-controlled integrators, restarted at every sample (the held torque is
/// a discontinuity in the right-hand side, so the integrator must not step across it).
class SimbodyIntegratorStepper final : public PlantStepper {
 public:
  SimbodyIntegratorStepper(const SimbodySystem& sys, const SimTK::State& initial, IntegratorKind kind,
                           double accuracy, double h, double maxStep) {
    switch (kind) {
      case IntegratorKind::RungeKuttaMerson: integ_ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(sys.system); break;
      case IntegratorKind::RungeKuttaFeldberg: integ_ = std::make_unique<SimTK::RungeKuttaFeldbergIntegrator>(sys.system); break;
      case IntegratorKind::RungeKutta3: integ_ = std::make_unique<SimTK::RungeKutta3Integrator>(sys.system); break;
      case IntegratorKind::SemiExplicitEuler2: integ_ = std::make_unique<SimTK::SemiExplicitEuler2Integrator>(sys.system); break;
      case IntegratorKind::ExplicitEuler: {
        // Pitfall 7: the Euler integrator is error-controlled unless given a fixed step.
        auto euler = std::make_unique<SimTK::ExplicitEulerIntegrator>(sys.system, h);
        euler->setFixedStepSize(h);
        integ_ = std::move(euler);
        break;
      }
      case IntegratorKind::RungeKutta4:
      case IntegratorKind::RungeKuttaNystrom4: break;
    }
    OSCLAB_DEMAND(integ_);
    if (kind != IntegratorKind::ExplicitEuler) {
      integ_->setAccuracy(accuracy);
      if (maxStep > 0 && maxStep < h) integ_->setMaximumStepSize(maxStep);
    }
    // A run that needs this many internal steps for one control period has blown up or is
    // hopelessly stiff: end it as diverged rather than hang.
    integ_->setInternalStepLimit(kInternalStepLimit);
    integ_->initialize(initial);
  }

  const SimTK::State& state() const override { return integ_->getState(); }
  SimTK::State& inputs() override { return integ_->updAdvancedState(); }

  std::string advance(double t, double tNext) override {
    integ_->reinitialize(SimTK::Stage::Dynamics, false);
    try {
      // After reinitialize() the first stepTo() only reports StartOfContinuousInterval.
      auto status = integ_->stepTo(tNext, tNext);
      if (status == SimTK::Integrator::StartOfContinuousInterval) status = integ_->stepTo(tNext, tNext);
      if (status == SimTK::Integrator::ReachedStepLimit)
        return cat("the integrator needed more than ", kInternalStepLimit, " steps between ", atTime(t),
                   " and t = ", num(tNext), " s (the state is blowing up or the system is too stiff)");
      if (std::abs(integ_->getTime() - tNext) > 1e-9 * (tNext - t))
        return cat("the integrator stopped at t = ", num(integ_->getTime()), " s before reaching t = ", num(tNext),
                   " s (", SimTK::Integrator::getSuccessfulStepStatusString(status), ")");
    } catch (const std::exception& e) {
      return cat("the integrator failed after ", atTime(t), ": ", e.what());
    }
    return {};
  }

 private:
  static constexpr int kInternalStepLimit = 20000;
  std::unique_ptr<SimTK::Integrator> integ_;
};

/// One step of the classical fourth-order Runge-Kutta method on Simbody's equations of motion,
/// from the state s (time t0, realized to at least Velocity, inputs held) to t0 + dt:
///   k1 = f(t0, y), k2 = f(t0 + dt/2, y + dt/2 k1), k3 = f(t0 + dt/2, y + dt/2 k2),
///   k4 = f(t0 + dt, y + dt k3),  y(t0 + dt) = y + dt/6 (k1 + 2 k2 + 2 k3 + k4),
/// where y = (q, u) and f = (qdot, udot) comes from realizing the plant to Acceleration (Simbody's
/// forward dynamics with gravity, friction and the held forces). Over a control period the
/// right-hand side is smooth (the inputs are held), so the error is O(dt^4) without paying for
/// error control: four realizations per step, against RK Merson's five plus its restart. Explicit,
/// so stable only for dt |lambda| below about 2.8.
class RungeKutta4 {
 public:
  explicit RungeKutta4(const SimbodySystem& sys) : sys_(sys) {}

  void step(SimTK::State& s, double t1, double dt) {
    const double t0 = s.getTime();
    q0_ = s.getQ();
    u0_ = s.getU();
    derivative(s, /*setState=*/false, t0, 0.0);  // k1: q and u are already realized
    dq_ = kq_;
    du_ = ku_;
    derivative(s, true, t0 + 0.5 * dt, 0.5 * dt);
    accumulate(2.0);
    derivative(s, true, t0 + 0.5 * dt, 0.5 * dt);
    accumulate(2.0);
    derivative(s, true, t1, dt);
    accumulate(1.0);
    s.setTime(t1);
    SimTK::Vector& q = s.updQ();
    SimTK::Vector& u = s.updU();
    for (int i = 0; i < q.size(); ++i) q[i] = q0_[i] + dt / 6 * dq_[i];
    for (int i = 0; i < u.size(); ++i) u[i] = u0_[i] + dt / 6 * du_[i];
    sys_.system.realize(s, SimTK::Stage::Velocity);
  }

 private:
  /// (kq, ku) = f(time, y0 + a k) with k the previous stage's derivative (setState = false: f at s).
  void derivative(SimTK::State& s, bool setState, double time, double a) {
    if (setState) {
      s.setTime(time);
      SimTK::Vector& q = s.updQ();
      SimTK::Vector& u = s.updU();
      for (int i = 0; i < q.size(); ++i) q[i] = q0_[i] + a * kq_[i];
      for (int i = 0; i < u.size(); ++i) u[i] = u0_[i] + a * ku_[i];
    }
    sys_.system.realize(s, SimTK::Stage::Acceleration);
    kq_ = s.getQDot();
    ku_ = s.getUDot();
  }
  /// The weighted sum of the stages: (dq, du) += w (kq, ku).
  void accumulate(double w) {
    for (int i = 0; i < dq_.size(); ++i) dq_[i] += w * kq_[i];
    for (int i = 0; i < du_.size(); ++i) du_[i] += w * ku_[i];
  }

  const SimbodySystem& sys_;
  SimTK::Vector q0_, u0_, dq_, du_, kq_, ku_;
};

/// The internal step of the fixed-step methods: the control period split into equal substeps
/// of at most maxStep.
int substepsOf(double period, double maxStep) {
  return std::max(1, static_cast<int>(std::ceil(period / maxStep - 1e-9)));
}

/// One step of the Runge-Kutta-Nystrom method of order four for second-order equations
/// qdd = f(t, q, qd) (Kreyszig's form; here qd = u, which holds for the arms' pins and sliders):
///   k1 = dt/2 f(t0, q, u)                       K = dt/2 (u + k1/2)
///   k2 = dt/2 f(t0 + dt/2, q + K, u + k1)
///   k3 = dt/2 f(t0 + dt/2, q + K, u + k2)       L = dt (u + k3)
///   k4 = dt/2 f(t0 + dt, q + L, u + 2 k3)
///   q(t0 + dt) = q + dt (u + (k1 + k2 + k3) / 3),   u(t0 + dt) = u + (k1 + 2 k2 + 2 k3 + k4) / 3.
/// Four evaluations of Simbody's forward dynamics like RK4, but k2 and k3 share their positions,
/// so k3 re-realizes only Velocity onward: Simbody keeps the Position stage (kinematics, and the
/// articulated-body inertias, which it recomputes only when q changes). About 10 % cheaper than
/// RK4 per step (docs/performance.md); the same O(dt^4) accuracy (tests/engine).
class RungeKuttaNystrom4 {
 public:
  explicit RungeKuttaNystrom4(const SimbodySystem& sys) : sys_(sys) {}

  void step(SimTK::State& s, double t1, double dt) {
    const double t0 = s.getTime(), tm = t0 + 0.5 * dt;
    const int n = s.getNU();
    OSCLAB_DEMAND(s.getNQ() == n);  // qdot = u: pins and sliders only
    q0_ = s.getQ();
    u0_ = s.getU();
    k1_ = udot(s);  // at the state already realized: only Dynamics and Acceleration are new
    k1_ *= 0.5 * dt;
    s.setTime(tm);
    {
      SimTK::Vector& q = s.updQ();
      SimTK::Vector& u = s.updU();
      for (int i = 0; i < n; ++i) {
        q[i] = q0_[i] + 0.5 * dt * (u0_[i] + 0.5 * k1_[i]);  // q + K
        u[i] = u0_[i] + k1_[i];
      }
    }
    k2_ = udot(s);
    k2_ *= 0.5 * dt;
    {
      SimTK::Vector& u = s.updU();  // same q: the Position stage stays valid
      for (int i = 0; i < n; ++i) u[i] = u0_[i] + k2_[i];
    }
    k3_ = udot(s);
    k3_ *= 0.5 * dt;
    s.setTime(t1);
    {
      SimTK::Vector& q = s.updQ();
      SimTK::Vector& u = s.updU();
      for (int i = 0; i < n; ++i) {
        q[i] = q0_[i] + dt * (u0_[i] + k3_[i]);  // q + L
        u[i] = u0_[i] + 2 * k3_[i];
      }
    }
    k4_ = udot(s);
    k4_ *= 0.5 * dt;
    SimTK::Vector& q = s.updQ();
    SimTK::Vector& u = s.updU();
    for (int i = 0; i < n; ++i) {
      q[i] = q0_[i] + dt * (u0_[i] + (k1_[i] + k2_[i] + k3_[i]) / 3);
      u[i] = u0_[i] + (k1_[i] + 2 * k2_[i] + 2 * k3_[i] + k4_[i]) / 3;
    }
    sys_.system.realize(s, SimTK::Stage::Velocity);
  }

 private:
  const SimTK::Vector& udot(SimTK::State& s) {
    sys_.system.realize(s, SimTK::Stage::Acceleration);
    return s.getUDot();
  }

  const SimbodySystem& sys_;
  SimTK::Vector q0_, u0_, k1_, k2_, k3_, k4_;
};

/// A fixed-step one-step method (RungeKutta4 or RungeKuttaNystrom4) over each control period.
template <class Method>
class FixedStepStepper final : public PlantStepper {
 public:
  FixedStepStepper(const SimbodySystem& sys, const SimTK::State& initial, double maxStep)
      : sys_(sys), s_(initial), maxStep_(maxStep), method_(sys) {
    sys_.system.realize(s_, SimTK::Stage::Velocity);
  }

  const SimTK::State& state() const override { return s_; }
  SimTK::State& inputs() override { return s_; }

  std::string advance(double t, double tNext) override {
    const int substeps = substepsOf(tNext - t, maxStep_);
    const double dt = (tNext - t) / substeps;
    try {
      for (int j = 0; j < substeps; ++j) method_.step(s_, j + 1 == substeps ? tNext : t + (j + 1) * dt, dt);
    } catch (const std::exception& e) {
      return cat("the integrator failed after ", atTime(t), ": ", e.what());
    }
    return {};
  }

 private:
  const SimbodySystem& sys_;
  SimTK::State s_;
  double maxStep_;
  Method method_;
};

}  // namespace

namespace {
constexpr std::pair<IntegratorKind, const char*> kIntegratorNames[] = {
    {IntegratorKind::RungeKuttaMerson, "runge_kutta_merson"},
    {IntegratorKind::RungeKutta4, "runge_kutta4"},
    {IntegratorKind::RungeKuttaNystrom4, "runge_kutta_nystrom4"},
    {IntegratorKind::RungeKuttaFeldberg, "runge_kutta_feldberg"},
    {IntegratorKind::RungeKutta3, "runge_kutta3"},
    {IntegratorKind::SemiExplicitEuler2, "semi_explicit_euler2"},
    {IntegratorKind::ExplicitEuler, "explicit_euler"},
};
}  // namespace

const char* integratorName(IntegratorKind kind) {
  for (const auto& [k, name] : kIntegratorNames)
    if (k == kind) return name;
  OSCLAB_DEMAND(false);
}

std::optional<IntegratorKind> integratorFromName(const std::string& name) {
  for (const auto& [k, n] : kIntegratorNames)
    if (name == n) return k;
  return std::nullopt;
}

const std::vector<std::string>& integratorNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& entry : kIntegratorNames) v.push_back(entry.second);
    return v;
  }();
  return names;
}

/// Watches det J of a square task Jacobian (n = m) from sample to sample. det J is continuous
/// in q, so a change of sign between two samples means the arm passed through a singular pose
/// (det J = 0) in between, which a controller that only sees the samples may never notice (it
/// sees a well-conditioned J on both sides). Each crossing is one event at the time where the
/// straight line through the two values of det J is zero. |det J| at or below 1e-10 times the
/// product of J's column norms (its largest possible value, Hadamard) counts as zero, with no
/// sign: the same ratio below which the controllers treat J as singular.
class SingularityCrossingWatch {
 public:
  void observe(double t, const Mat& J, const Vec& q, std::vector<Event>& events) {
    if (J.rows() != J.cols() || J.rows() == 0) return;
    const double det = J.determinant(), bound = J.colwise().norm().prod();
    const int sign = std::abs(det) > kZeroRatio * bound ? (det > 0 ? 1 : -1) : 0;
    if (sign == 0) return;  // judged from the next sample with a sign
    if (sign_ != 0 && sign != sign_) {
      ++crossings_;
      if (crossings_ <= kMaxReported) events.push_back(crossing(t, det, q));
      else if (crossings_ == kMaxReported + 1)
        events.push_back(Event{t, "singularity_crossed",
                               cat("more than ", kMaxReported, " crossings of a singular pose: the later ones are not listed")});
    }
    sign_ = sign;
    tLast_ = t;
    detLast_ = det;
    qLast_ = q;
  }

 private:
  static constexpr double kZeroRatio = 1e-10;
  static constexpr int kMaxReported = 20;

  /// The event for a crossing between the last sample with a sign and this one.
  Event crossing(double t, double det, const Vec& q) const {
    const double tZero = tLast_ + (t - tLast_) * detLast_ / (detLast_ - det);
    // Joints whose sine changed sign went through 0 or pi: on the planar arms those are the
    // elbow (det J = l1 l2 sin q2 on the two-link arm), on spatial arms the elbow or the wrist.
    std::string joints;
    for (int i = 0; i < q.size(); ++i)
      if (std::sin(qLast_[i]) * std::sin(q[i]) <= 0 && q[i] != qLast_[i])
        joints += cat(joints.empty() ? "" : ", ", "q", i + 1, " went through ",
                      std::cos(q[i]) > 0 ? "0" : "pi");
    return Event{tZero, "singularity_crossed",
                 cat("the arm passed through a singular pose at t = ", num(tZero), " s (det J went from ",
                     num(detLast_), " at t = ", num(tLast_), " s to ", num(det), " at t = ", num(t), " s",
                     joints.empty() ? "" : "; " + joints,
                     "): J has no inverse there, and the arm came out with its elbow (or wrist) bent the "
                     "other way")};
  }

  int sign_ = 0, crossings_ = 0;
  double tLast_ = 0, detLast_ = 0;
  Vec qLast_;
};

namespace {

// ---- Validation -----------------------------------------------------------------------------

/// What the loop needs from the options, checked once: sizes, limits, the trajectory's space.
struct RunPlan {
  int n = 0, m = 0;          // joints, task dimension
  long N = 1;                // control periods: samples k = 0..N
  double rate = 0, h = 0;    // control rate [Hz], period [s]
  bool spring = false;       // a SpringMassDamper plant (units m, N)
  bool pose = false;         // a 6-D pose task (orientation rows are rotation vectors)
  const Trajectory* traj = nullptr;
  bool jointTraj = false;    // traj is in joint space (q_d) rather than task space (x_d)
  Vec q0, qd0, limit;        // (n x 1) each
  std::string qUnit, qdUnit, tauUnit;
};

void checkModelFits(const SystemDescription& plant, const SystemDescription& model) {
  validate(plant);
  validate(model);
  const bool plantIsSpring = std::holds_alternative<SpringMassDamper>(plant);
  if (dof(model) != dof(plant) || taskDim(model) != taskDim(plant) ||
      std::holds_alternative<SpringMassDamper>(model) != plantIsSpring)
    throw std::invalid_argument(cat("simulate: the model '", name(model), "' (", dof(model), " joints, task dimension ",
                                    taskDim(model), ") does not fit the plant '", name(plant), "' (", dof(plant),
                                    " joints, task dimension ", taskDim(plant), ")"));
}

/// The number N of control periods: the duration rounded to a whole number of periods.
long controlPeriods(const SimulationOptions& options) {
  requireFinitePositive(options.duration, "duration");
  requireFinitePositive(options.controlRate, "controlRate");
  if (options.integrator != IntegratorKind::ExplicitEuler &&
      (!std::isfinite(options.accuracy) || options.accuracy <= 0 || options.accuracy >= 1))
    throw std::invalid_argument(cat("simulate: option 'accuracy' must be in (0, 1), got ", options.accuracy));
  const double samplesD = std::round(options.duration * options.controlRate);
  if (samplesD > 1e8)
    throw std::invalid_argument(cat("simulate: options 'duration' * 'controlRate' = ", samplesD,
                                    " control samples, more than the limit of 1e8"));
  return std::max(1L, static_cast<long>(samplesD));
}

/// |tau_i| <= limit_i: the option's, else the description's (a link's torqueLimit, the spring's forceLimit).
Vec torqueLimits(const SystemDescription& plant, const SimulationOptions& options, int n) {
  Vec limit(n);
  if (options.torqueLimit) {
    limit = *options.torqueLimit;
    if (limit.size() != n)
      throw std::invalid_argument(cat("simulate: option 'torqueLimit' must have ", n, " entries, got ", limit.size()));
    for (int i = 0; i < n; ++i)
      if (std::isnan(limit[i]) || limit[i] <= 0)
        throw std::invalid_argument(cat("simulate: option 'torqueLimit' entry ", i + 1, " must be > 0, got ", limit[i]));
  } else if (std::holds_alternative<SpringMassDamper>(plant)) {
    limit[0] = std::get<SpringMassDamper>(plant).forceLimit;
  } else {
    const auto& arm = std::get<ArmDescription>(plant);
    for (int i = 0; i < n; ++i) limit[i] = arm.links[i].torqueLimit;
  }
  return limit;
}

/// Noise, disturbances, the integrator's step cap and the divergence bounds.
void checkPerturbationsAndBounds(const SimulationOptions& options) {
  if (!std::isfinite(options.noise.qStd) || options.noise.qStd < 0)
    throw std::invalid_argument(cat("simulate: option 'noise.qStd' must be finite and >= 0, got ", options.noise.qStd));
  if (!std::isfinite(options.noise.qdStd) || options.noise.qdStd < 0)
    throw std::invalid_argument(cat("simulate: option 'noise.qdStd' must be finite and >= 0, got ", options.noise.qdStd));
  for (size_t i = 0; i < options.disturbances.size(); ++i) {
    const Disturbance& d = options.disturbances[i];
    if (!d.force.allFinite() || !std::isfinite(d.start) || !std::isfinite(d.end) || d.end < d.start)
      throw std::invalid_argument(cat("simulate: disturbance ", i + 1,
                                      " needs a finite force and start <= end, got start ", d.start, ", end ", d.end));
  }
  if (!std::isfinite(options.maxStepSize) || options.maxStepSize < 0)
    throw std::invalid_argument(cat("simulate: option 'maxStepSize' must be finite and >= 0, got ", options.maxStepSize));
  if (!(options.maxJointSpeed > 0)) requireFinitePositive(options.maxJointSpeed, "maxJointSpeed");
  if (!(options.maxJointAngle > 0)) requireFinitePositive(options.maxJointAngle, "maxJointAngle");
}

/// Every check of simulate()'s arguments, and what the loop derives from them.
RunPlan planRun(const SystemDescription& plant, const SystemDescription& model, const SimulationOptions& options) {
  checkModelFits(plant, model);
  RunPlan p;
  p.n = dof(plant);
  p.m = taskDim(plant);
  p.spring = std::holds_alternative<SpringMassDamper>(plant);
  p.N = controlPeriods(options);
  p.rate = options.controlRate;
  p.h = 1.0 / p.rate;
  p.q0 = options.q0.size() ? options.q0 : Vec::Zero(p.n);
  p.qd0 = options.qd0.size() ? options.qd0 : Vec::Zero(p.n);
  requireVector(p.q0, p.n, "q0");
  requireVector(p.qd0, p.n, "qd0");
  p.limit = torqueLimits(plant, options, p.n);
  checkPerturbationsAndBounds(options);
  p.traj = options.trajectory.get();
  p.jointTraj = p.traj && p.traj->space() == TrajectorySpace::Joint;
  if (p.traj && p.traj->dim() != (p.jointTraj ? p.n : p.m))
    throw std::invalid_argument(cat("simulate: option 'trajectory' (", p.traj->describe(), ") has dimension ",
                                    p.traj->dim(), ", the plant's ", p.jointTraj ? "joint space" : "task space",
                                    " has ", p.jointTraj ? p.n : p.m));
  p.pose = !p.spring && std::get<ArmDescription>(plant).task == TaskSpace::Pose;
  p.qUnit = p.spring ? "m" : "rad";
  p.qdUnit = p.spring ? "m/s" : "rad/s";
  p.tauUnit = p.spring ? "N" : "N m";
  return p;
}

// ---- Set-up ---------------------------------------------------------------------------------

/// The integrator chosen by the options, started at (q0, qd0).
std::unique_ptr<PlantStepper> makeStepper(const SimbodySystem& sys, const RunPlan& plan,
                                          const SimulationOptions& options) {
  SimTK::State state = sys.system.getDefaultState();
  for (int i = 0; i < plan.n; ++i) {
    state.updQ()[i] = plan.q0[i];
    state.updU()[i] = plan.qd0[i];
  }
  const double fixedStep = options.maxStepSize > 0 ? options.maxStepSize : kFixedMaxStep;
  if (options.integrator == IntegratorKind::RungeKutta4)
    return std::make_unique<FixedStepStepper<RungeKutta4>>(sys, state, fixedStep);
  if (options.integrator == IntegratorKind::RungeKuttaNystrom4)
    return std::make_unique<FixedStepStepper<RungeKuttaNystrom4>>(sys, state, fixedStep);
  return std::make_unique<SimbodyIntegratorStepper>(sys, state, options.integrator, options.accuracy, plan.h,
                                                    options.maxStepSize);
}

/// One row of the recording: the sample's values, by channel.
struct Sample {
  double t;
  const Vec &q, &qd, &tauCmd, &tau, &x, &xd;
  const Vec *desired, *desiredRate, *error;  // with a trajectory only
  double manipulability, condition;
};

/// The per-sample recording: its channels in the order a CSV shows them (t, q, qd, tau_cmd,
/// tau, x, xd, then q_d/x_d, its rate and e with a trajectory, then manipulability, condition).
class RunRecorder {
 public:
  RunRecorder(const RunPlan& p) {
    const size_t rows = static_cast<size_t>(p.N + 1);
    const std::string xu = "m", xdu = "m/s";
    std::vector<std::string> xUnits, xdUnits;
    if (p.pose) {
      xUnits = {"m", "m", "m", "rad", "rad", "rad"};
      xdUnits = {"m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"};
    }
    add("t", "s", 1, rows);
    add("q", p.qUnit, p.n, rows);
    add("qd", p.qdUnit, p.n, rows);
    add("tau_cmd", p.tauUnit, p.n, rows);
    add("tau", p.tauUnit, p.n, rows);
    add("x", xu, p.m, rows, xUnits);
    add("xd", xdu, p.m, rows, xdUnits);
    if (p.traj && p.jointTraj) {
      add("q_d", p.qUnit, p.n, rows);
      add("qd_d", p.qdUnit, p.n, rows);
      add("e", p.qUnit, p.n, rows);
    } else if (p.traj) {
      add("x_d", xu, p.m, rows, xUnits);
      add("xd_d", xdu, p.m, rows, xdUnits);
      add("e", xu, p.m, rows, xUnits);
    }
    add("manipulability", "", 1, rows);
    add("condition", "", 1, rows);
    for (const Channel& c : rec_.channels()) ch_.push_back(&rec_.channel(c.name));
  }

  void append(const Sample& s) {
    size_t i = 0;
    put(i++, s.t);
    for (const Vec* v : {&s.q, &s.qd, &s.tauCmd, &s.tau, &s.x, &s.xd}) put(i++, *v);
    if (s.desired) {
      put(i++, *s.desired);
      put(i++, *s.desiredRate);
      put(i++, *s.error);
    }
    put(i++, s.manipulability);
    put(i++, s.condition);
  }

  Recording take() { return std::move(rec_); }

 private:
  void add(const std::string& name, const std::string& unit, int width, size_t rows,
           std::vector<std::string> units = {}) {
    rec_.addChannel(name, unit, width);
    Channel& c = rec_.channel(name);
    c.units = std::move(units);
    c.data.reserve(rows * width);
  }
  void put(size_t i, const Vec& v) { ch_[i]->data.insert(ch_[i]->data.end(), v.data(), v.data() + v.size()); }
  void put(size_t i, double v) { ch_[i]->data.push_back(v); }

  Recording rec_;
  std::vector<Channel*> ch_;  // rec_'s channels, in the order append() writes them
};

// ---- The loop's steps -----------------------------------------------------------------------

/// Why the run cannot go on at sample time t (a non-finite state, or one past the bounds), or "".
std::string divergence(const Vec& q, const Vec& qd, double t, const SimulationOptions& options, const RunPlan& p) {
  for (int i = 0; i < p.n; ++i) {
    if (!std::isfinite(q[i]) || !std::isfinite(qd[i]))
      return cat("the state turned non-finite (q", i + 1, " = ", num(q[i]), ", qd", i + 1, " = ", num(qd[i]),
                 ") at ", atTime(t));
    if (std::abs(qd[i]) > options.maxJointSpeed)
      return cat("qd", i + 1, " = ", num(qd[i]), " ", p.qdUnit, " exceeds ", num(options.maxJointSpeed), " at ",
                 atTime(t));
    if (std::abs(q[i]) > options.maxJointAngle)
      return cat("q", i + 1, " = ", num(q[i]), " ", p.qUnit, " exceeds ", num(options.maxJointAngle), " at ", atTime(t));
  }
  return {};
}

/// The controller's measurement: (q, qd) + seeded Gaussian noise (all of q's draws, then qd's).
class Sensor {
 public:
  explicit Sensor(const SensorNoise& noise) : noise_(noise), rng_(noise.seed) {}
  void measure(const Vec& q, const Vec& qd, Vec& qMeas, Vec& qdMeas) {
    qMeas = q;
    qdMeas = qd;
    if (noise_.qStd <= 0 && noise_.qdStd <= 0) return;
    for (int i = 0; i < q.size(); ++i) qMeas[i] += noise_.qStd * normal_(rng_);
    for (int i = 0; i < qd.size(); ++i) qdMeas[i] += noise_.qdStd * normal_(rng_);
  }

 private:
  SensorNoise noise_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// The trajectory's point at t into the joint-space or the task-space fields of `desired`.
void setDesired(const RunPlan& p, double t, Desired& desired) {
  if (!p.traj) return;
  const TrajectoryPoint point = p.traj->at(t);
  if (p.jointTraj) {
    desired.q = point.position;
    desired.qd = point.velocity;
    desired.qdd = point.acceleration;
  } else {
    desired.x = point.position;
    desired.xd = point.velocity;
    desired.xdd = point.acceleration;
  }
}

/// tau_cmd = controller(ctx), checked: n finite torques. What the controller throws gets the time.
Vec commandedTorque(Controller& controller, const ControlContext& ctx, int n) {
  Vec tauCmd;
  try {
    tauCmd = controller.torque(ctx);
  } catch (const std::exception& e) {
    throw std::runtime_error(atTime(ctx.t) + ": " + e.what());
  }
  if (tauCmd.size() != n)
    throw std::runtime_error(cat("controller '", controller.name(), "' returned ", tauCmd.size(), " torques at ",
                                 atTime(ctx.t), ", expected ", n));
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(tauCmd[i]))
      throw std::runtime_error(cat("controller '", controller.name(), "' returned a non-finite torque (tau", i + 1,
                                   " = ", num(tauCmd[i]), ") at ", atTime(ctx.t)));
  return tauCmd;
}

/// tau = clip(tau_cmd, -limit, limit), counting the samples and joints clipped for the
/// "saturation" event.
class Saturation {
 public:
  explicit Saturation(const Vec& limit) : limit_(limit), joints_(limit.size(), 0) {}

  void clip(double t, const Vec& tauCmd, Vec& tau) {
    bool clipped = false;
    for (int i = 0; i < limit_.size(); ++i) {
      tau[i] = std::clamp(tauCmd[i], -limit_[i], limit_[i]);
      if (tau[i] != tauCmd[i]) {
        clipped = true;
        ++joints_[i];
      }
    }
    if (!clipped) return;
    if (samples_ == 0) first_ = t;
    last_ = t;
    ++samples_;
  }

  int samples() const { return samples_; }

  /// The one event summing up the clipping, if there was any.
  void report(std::vector<Event>& events) const {
    if (samples_ == 0) return;
    std::string joints;
    for (size_t i = 0; i < joints_.size(); ++i)
      if (joints_[i]) joints += cat(joints.empty() ? "" : ", ", i + 1);
    events.push_back(Event{first_, "saturation",
                           cat("torque clipped at ", samples_, " samples between t = ", num(first_), " s and t = ",
                               num(last_), " s (joint", joints.find(',') == std::string::npos ? " " : "s ", joints,
                               ")")});
  }

 private:
  Vec limit_;
  std::vector<int> joints_;  // samples at which joint i was clipped
  int samples_ = 0;
  double first_ = 0, last_ = 0;
};

/// The task error x_d - x at the stepper's state; for a Pose the orientation rows are
/// orientationError(R_d, R) = log(R_d R^T).
Vec taskError(const SimbodySystem& sys, const SimTK::State& s, const Vec& xDesired, bool pose) {
  Vec e = xDesired - detail::taskPosition(sys, s);
  if (pose) {
    const Mat3 Rd = detail::rotationFromVector(xDesired.tail<3>());
    e.tail<3>() = orientationError(Rd, detail::endEffectorOrientation(sys, s));
  }
  return e;
}

/// Holds tau (and each disturbance F acting at t, applied at the end effector) over [t_k, t_k+1).
void holdInputs(SimbodySystem& sys, PlantStepper& stepper, const Vec& tau, double t,
                const std::vector<Disturbance>& disturbances, SimTK::Vector& heldTorque) {
  SimTK::State& in = stepper.inputs();
  for (int i = 0; i < tau.size(); ++i) heldTorque[i] = tau[i];
  sys.held.setAllMobilityForces(in, heldTorque);
  sys.held.clearAllBodyForces(in);
  for (const Disturbance& d : disturbances)
    if (d.start <= t && t < d.end)
      sys.held.addForceToBodyPoint(in, sys.lastBody(), sys.endEffector, detail::toSimTK(d.force));
}

/// What a run without a recording still reports: peak |tau|, sum |tau|^2 h, the last error.
struct RunningMetrics {
  double peak = 0, effort = 0;
  Vec lastError;
};

/// One sampled run: the plant, the controller's model, and the state the loop carries from one
/// sample to the next.
class SampledRun {
 public:
  SampledRun(const SystemDescription& plant, const SystemDescription& modelDescription, Controller& controller,
             const SimulationOptions& options, const RunPlan& plan)
      : options_(options), p_(plan), sys_(detail::buildSystem(plant, /*plantForces=*/true)),
        model_(modelDescription), controller_(controller), stepper_(makeStepper(*sys_, plan, options)),
        sensor_(options.noise), saturation_(plan.limit), q_(plan.n), qd_(plan.n), qMeas_(plan.n),
        qdMeas_(plan.n), tau_(plan.n), tauApplied_(Vec::Zero(plan.n)), tauDelayed_(Vec::Zero(plan.n)), heldTorque_(plan.n, 0.0) {
    if (options.record) recorder_.emplace(plan);
  }

  /// for k = 0..N: read the state, stop if it diverged, control, record, hold, integrate.
  SimulationResult run() {
    SimulationResult result;
    controller_.reset();
    for (long k = 0;; ++k) {
      const double t = static_cast<double>(k) / p_.rate;  // sample times k / rate do not drift
      readState();
      result.endTime = t;
      if (std::string why = divergence(q_, qd_, t, options_, p_); !why.empty()) {
        result.status = RunStatus::Diverged;
        result.reason = why;
        break;
      }
      const Vec tauCmd = control(t);
      const bool last = k == p_.N;
      record(t, tauCmd, last);
      if (last) break;
      holdInputs(*sys_, *stepper_, tauApplied_, t, options_.disturbances, heldTorque_);
      if (std::string failure = stepper_->advance(t, static_cast<double>(k + 1) / p_.rate); !failure.empty()) {
        result.status = RunStatus::Diverged;
        result.reason = failure;
        break;
      }
    }
    finish(result);
    return result;
  }

 private:
  void readState() {
    const SimTK::State& s = stepper_->state();
    OSCLAB_DEMAND(s.getSystemStage() >= SimTK::Stage::Velocity);
    for (int i = 0; i < p_.n; ++i) {
      q_[i] = s.getQ()[i];
      qd_[i] = s.getU()[i];
    }
  }

  /// tau_cmd,k = controller(t_k, measured q, qd, desired(t_k), model); tau_k its clipped value,
  /// applied now or (computationDelay) from the next sample. Returns tau_cmd,k.
  Vec control(double t) {
    sensor_.measure(q_, qd_, qMeas_, qdMeas_);
    model_.setState(qMeas_, qdMeas_);
    setDesired(p_, t, desired_);
    ControlContext ctx{t, qMeas_, qdMeas_, desired_, model_, events_, p_.h};
    Vec tauCmd = commandedTorque(controller_, ctx, p_.n);
    saturation_.clip(t, tauCmd, tau_);
    if (options_.computationDelay) {
      tauApplied_ = tauDelayed_;  // computed at the previous sample
      tauDelayed_ = tau_;
    } else {
      tauApplied_ = tau_;
    }
    return tauCmd;
  }

  /// The sample's metrics, its row of the recording, and the singularity watch (square tasks).
  void record(double t, const Vec& tauCmd, bool last) {
    const SimTK::State& s = stepper_->state();
    if (!last) metrics_.effort += tauApplied_.squaredNorm() * p_.h;
    metrics_.peak = std::max(metrics_.peak, tauApplied_.cwiseAbs().maxCoeff());
    if (p_.traj && (recorder_ || last))
      metrics_.lastError = p_.jointTraj ? Vec(desired_.q - q_) : taskError(*sys_, s, desired_.x, p_.pose);
    const bool squareTask = p_.m == p_.n && !p_.spring;
    if (!recorder_ && !squareTask) return;
    const Mat J = detail::jacobian(*sys_, s);
    if (squareTask) crossings_.observe(t, J, q_, events_);
    if (!recorder_) return;
    const auto cond = detail::conditioning(J);
    const Vec x = detail::taskPosition(*sys_, s), xd = detail::taskVelocity(*sys_, s);
    const bool joint = p_.jointTraj;
    recorder_->append(Sample{t, q_, qd_, tauCmd, tauApplied_, x, xd, p_.traj ? (joint ? &desired_.q : &desired_.x) : nullptr,
                             p_.traj ? (joint ? &desired_.qd : &desired_.xd) : nullptr,
                             p_.traj ? &metrics_.lastError : nullptr, cond.manipulability, cond.condition});
  }

  void finish(SimulationResult& result) {
    saturation_.report(events_);
    result.events = std::move(events_);
    result.saturatedSamples = saturation_.samples();
    result.finalQ = q_;
    result.finalQd = qd_;
    if (recorder_) {
      result.recording = recorder_->take();
      result.metrics = computeMetrics(result.recording);
    } else {
      result.metrics.peakTorque = metrics_.peak;
      result.metrics.torqueEffort = metrics_.effort;
      if (metrics_.lastError.size()) result.metrics.finalError = metrics_.lastError.norm();
    }
    result.integrator = integratorName(options_.integrator);
  }

  const SimulationOptions& options_;
  const RunPlan& p_;
  std::unique_ptr<SimbodySystem> sys_;
  Model model_;
  Controller& controller_;
  std::unique_ptr<PlantStepper> stepper_;
  std::optional<RunRecorder> recorder_;
  Sensor sensor_;
  Saturation saturation_;
  SingularityCrossingWatch crossings_;
  Desired desired_;
  std::vector<Event> events_;
  RunningMetrics metrics_;
  Vec q_, qd_, qMeas_, qdMeas_, tau_, tauApplied_, tauDelayed_;  // (n x 1) each
  SimTK::Vector heldTorque_;  // tauApplied_ as Simbody's held mobility forces
};

}  // namespace

/// The loop (one Simbody System and one integrator for the whole run):
///   for k = 0..N:  t_k = k / rate
///     measure (q, qd) (+ seeded Gaussian noise), set the controller's Model to it,
///     tau_cmd,k = controller(t_k, q, qd, desired(t_k), model)
///     tau_k = clip(tau_cmd,k, -limit, limit); applied over [t_k, t_k+1) (zero-order hold),
///     or over [t_k+1, t_k+2) with computationDelay
///     integrate the plant M qdd + C qd + g = tau_applied + tau_friction + J^T F_disturbance
/// Disturbances are sampled at the control rate: a force acts over [t_k, t_k+1) when
/// start <= t_k < end.
SimulationResult simulate(const SystemDescription& plant, Controller& controller,
                          const SystemDescription& modelDescription, const SimulationOptions& options) {
  const auto wallStart = std::chrono::steady_clock::now();
  const RunPlan plan = planRun(plant, modelDescription, options);
  SampledRun run(plant, modelDescription, controller, options, plan);
  SimulationResult result = run.run();
  result.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
  return result;
}

}  // namespace osclab
