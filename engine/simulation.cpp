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

/// The per-sample recording: channels appended in this order, rows written by pointer.
struct Recorder {
  Recording rec;
  std::vector<Channel*> ch;
  void add(const std::string& name, const std::string& unit, int width, size_t rows,
           std::vector<std::string> units = {}) {
    rec.addChannel(name, unit, width);
    Channel& c = rec.channel(name);
    c.units = std::move(units);
    c.data.reserve(rows * width);
  }
};

void append(Channel& c, const Vec& v) { c.data.insert(c.data.end(), v.data(), v.data() + v.size()); }
void append(Channel& c, double v) { c.data.push_back(v); }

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
  validate(plant);
  validate(modelDescription);
  const int n = dof(plant);
  const bool plantIsSpring = std::holds_alternative<SpringMassDamper>(plant);
  if (dof(modelDescription) != n || taskDim(modelDescription) != taskDim(plant) ||
      std::holds_alternative<SpringMassDamper>(modelDescription) != plantIsSpring)
    throw std::invalid_argument(cat("simulate: the model '", name(modelDescription), "' (", dof(modelDescription),
                                    " joints, task dimension ", taskDim(modelDescription),
                                    ") does not fit the plant '", name(plant), "' (", n,
                                    " joints, task dimension ", taskDim(plant), ")"));

  // ---- Options ----
  requireFinitePositive(options.duration, "duration");
  requireFinitePositive(options.controlRate, "controlRate");
  if (options.integrator != IntegratorKind::ExplicitEuler &&
      (!std::isfinite(options.accuracy) || options.accuracy <= 0 || options.accuracy >= 1))
    throw std::invalid_argument(cat("simulate: option 'accuracy' must be in (0, 1), got ", options.accuracy));
  const double samplesD = std::round(options.duration * options.controlRate);
  if (samplesD > 1e8)
    throw std::invalid_argument(cat("simulate: options 'duration' * 'controlRate' = ", samplesD,
                                    " control samples, more than the limit of 1e8"));
  // The run covers a whole number N of control periods (duration rounded to the period).
  const long N = std::max(1L, static_cast<long>(samplesD));
  const double rate = options.controlRate, h = 1.0 / rate;
  const Vec q0 = options.q0.size() ? options.q0 : Vec::Zero(n);
  const Vec qd0 = options.qd0.size() ? options.qd0 : Vec::Zero(n);
  requireVector(q0, n, "q0");
  requireVector(qd0, n, "qd0");
  Vec limit(n);
  if (options.torqueLimit) {
    limit = *options.torqueLimit;
    if (limit.size() != n)
      throw std::invalid_argument(cat("simulate: option 'torqueLimit' must have ", n, " entries, got ", limit.size()));
    for (int i = 0; i < n; ++i)
      if (std::isnan(limit[i]) || limit[i] <= 0)
        throw std::invalid_argument(cat("simulate: option 'torqueLimit' entry ", i + 1, " must be > 0, got ", limit[i]));
  } else if (plantIsSpring) {
    limit[0] = std::get<SpringMassDamper>(plant).forceLimit;
  } else {
    const auto& arm = std::get<ArmDescription>(plant);
    for (int i = 0; i < n; ++i) limit[i] = arm.links[i].torqueLimit;
  }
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
  const int m = taskDim(plant);
  const Trajectory* traj = options.trajectory.get();
  const bool jointTraj = traj && traj->space() == TrajectorySpace::Joint;
  if (traj && traj->dim() != (jointTraj ? n : m))
    throw std::invalid_argument(cat("simulate: option 'trajectory' (", traj->describe(), ") has dimension ",
                                    traj->dim(), ", the plant's ", jointTraj ? "joint space" : "task space",
                                    " has ", jointTraj ? n : m));
  const bool pose = !plantIsSpring && std::get<ArmDescription>(plant).task == TaskSpace::Pose;

  // ---- Plant, model, integrator ----
  auto sys = detail::buildSystem(plant, /*plantForces=*/true);
  Model model(modelDescription);
  SimTK::State state = sys->system.getDefaultState();
  for (int i = 0; i < n; ++i) {
    state.updQ()[i] = q0[i];
    state.updU()[i] = qd0[i];
  }
  const IntegratorKind kind = options.integrator;
  std::unique_ptr<PlantStepper> stepper;
  const double fixedStep = options.maxStepSize > 0 ? options.maxStepSize : kFixedMaxStep;
  if (kind == IntegratorKind::RungeKutta4)
    stepper = std::make_unique<FixedStepStepper<RungeKutta4>>(*sys, state, fixedStep);
  else if (kind == IntegratorKind::RungeKuttaNystrom4)
    stepper = std::make_unique<FixedStepStepper<RungeKuttaNystrom4>>(*sys, state, fixedStep);

  else
    stepper = std::make_unique<SimbodyIntegratorStepper>(*sys, state, kind, options.accuracy, h, options.maxStepSize);

  // ---- Recording ----
  SimulationResult result;
  const size_t rows = options.record ? static_cast<size_t>(N + 1) : 0;
  const std::string qu = plantIsSpring ? "m" : "rad", qdu = plantIsSpring ? "m/s" : "rad/s",
                    tu = plantIsSpring ? "N" : "N m";
  std::vector<std::string> xUnits, xdUnits;
  std::string xu = "m", xdu = "m/s";
  if (pose) {
    xUnits = {"m", "m", "m", "rad", "rad", "rad"};
    xdUnits = {"m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"};
  }
  Recorder r;
  if (options.record) {
    r.add("t", "s", 1, rows);
    r.add("q", qu, n, rows);
    r.add("qd", qdu, n, rows);
    r.add("tau_cmd", tu, n, rows);
    r.add("tau", tu, n, rows);
    r.add("x", xu, m, rows, xUnits);
    r.add("xd", xdu, m, rows, xdUnits);
    if (traj && jointTraj) {
      r.add("q_d", qu, n, rows);
      r.add("qd_d", qdu, n, rows);
      r.add("e", qu, n, rows);
    } else if (traj) {
      r.add("x_d", xu, m, rows, xUnits);
      r.add("xd_d", xdu, m, rows, xdUnits);
      r.add("e", xu, m, rows, xUnits);
    }
    r.add("manipulability", "", 1, rows);
    r.add("condition", "", 1, rows);
  }
  auto chan = [&](const char* name) -> Channel* { return options.record ? &r.rec.channel(name) : nullptr; };
  Channel *cT = chan("t"), *cQ = chan("q"), *cQd = chan("qd"), *cTauCmd = chan("tau_cmd"),
          *cTau = chan("tau"), *cX = chan("x"), *cXd = chan("xd");
  Channel *cDes = nullptr, *cDesD = nullptr, *cE = nullptr, *cW = chan("manipulability"),
          *cCond = chan("condition");
  if (options.record && traj) {
    cDes = chan(jointTraj ? "q_d" : "x_d");
    cDesD = chan(jointTraj ? "qd_d" : "xd_d");
    cE = chan("e");
  }

  // ---- Loop state ----
  std::mt19937_64 rng(options.noise.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const bool noisy = options.noise.qStd > 0 || options.noise.qdStd > 0;
  Vec q(n), qd(n), qMeas(n), qdMeas(n), tauSat(n), tauApplied = Vec::Zero(n), tauDelayed = Vec::Zero(n);
  SimTK::Vector heldTorque(n, 0.0);
  Desired desired;
  std::vector<Event> events;
  int saturated = 0;
  double firstSat = 0, lastSat = 0;
  std::vector<int> saturatedJoints(n, 0);
  double peak = 0, effort = 0;
  Vec lastError;
  SingularityCrossingWatch crossings;
  const bool squareTask = m == n && !plantIsSpring;
  controller.reset();

  auto taskError = [&](const Vec& xDesired) -> Vec {
    // x_d - x; for a Pose the orientation rows are orientationError(R_d, R).
    Vec e = xDesired - detail::taskPosition(*sys, stepper->state());
    if (pose) {
      const Mat3 Rd = detail::rotationFromVector(xDesired.tail<3>());
      e.tail<3>() = orientationError(Rd, detail::endEffectorOrientation(*sys, stepper->state()));
    }
    return e;
  };

  long k = 0;
  for (;; ++k) {
    const double t = static_cast<double>(k) / rate;  // sample times k / rate do not drift
    const SimTK::State& s = stepper->state();
    OSCLAB_DEMAND(s.getSystemStage() >= SimTK::Stage::Velocity);
    for (int i = 0; i < n; ++i) {
      q[i] = s.getQ()[i];
      qd[i] = s.getU()[i];
    }
    result.endTime = t;

    // Divergence: a result, not an exception.
    std::string why;
    for (int i = 0; i < n && why.empty(); ++i) {
      if (!std::isfinite(q[i]) || !std::isfinite(qd[i]))
        why = cat("the state turned non-finite (q", i + 1, " = ", num(q[i]), ", qd", i + 1, " = ", num(qd[i]),
                  ") at ", atTime(t));
      else if (std::abs(qd[i]) > options.maxJointSpeed)
        why = cat("qd", i + 1, " = ", num(qd[i]), " ", qdu, " exceeds ", num(options.maxJointSpeed), " at ", atTime(t));
      else if (std::abs(q[i]) > options.maxJointAngle)
        why = cat("q", i + 1, " = ", num(q[i]), " ", qu, " exceeds ", num(options.maxJointAngle), " at ", atTime(t));
    }
    if (!why.empty()) {
      result.status = RunStatus::Diverged;
      result.reason = why;
      break;
    }

    // The controller's measurement.
    qMeas = q;
    qdMeas = qd;
    if (noisy) {
      for (int i = 0; i < n; ++i) qMeas[i] += options.noise.qStd * normal(rng);
      for (int i = 0; i < n; ++i) qdMeas[i] += options.noise.qdStd * normal(rng);
    }
    model.setState(qMeas, qdMeas);
    if (traj) {
      const TrajectoryPoint p = traj->at(t);
      if (jointTraj) {
        desired.q = p.position;
        desired.qd = p.velocity;
        desired.qdd = p.acceleration;
      } else {
        desired.x = p.position;
        desired.xd = p.velocity;
        desired.xdd = p.acceleration;
      }
    }
    ControlContext ctx{t, qMeas, qdMeas, desired, model, events, h};
    Vec tauCmd;
    try {
      tauCmd = controller.torque(ctx);
    } catch (const std::exception& e) {
      throw std::runtime_error(atTime(t) + ": " + e.what());
    }
    if (tauCmd.size() != n)
      throw std::runtime_error(cat("controller '", controller.name(), "' returned ", tauCmd.size(),
                                   " torques at ", atTime(t), ", expected ", n));
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(tauCmd[i]))
        throw std::runtime_error(cat("controller '", controller.name(), "' returned a non-finite torque (tau", i + 1,
                                     " = ", num(tauCmd[i]), ") at ", atTime(t)));

    // Saturation.
    bool clipped = false;
    for (int i = 0; i < n; ++i) {
      tauSat[i] = std::clamp(tauCmd[i], -limit[i], limit[i]);
      if (tauSat[i] != tauCmd[i]) {
        clipped = true;
        ++saturatedJoints[i];
      }
    }
    if (clipped) {
      if (saturated == 0) firstSat = t;
      lastSat = t;
      ++saturated;
    }
    if (options.computationDelay) {
      tauApplied = tauDelayed;  // computed at the previous sample
      tauDelayed = tauSat;
    } else {
      tauApplied = tauSat;
    }

    // Recording.
    const bool last = k == N;
    if (!last) {
      const double sq = tauApplied.squaredNorm();
      effort += sq * h;
    }
    peak = std::max(peak, tauApplied.cwiseAbs().maxCoeff());
    if (traj && (options.record || last))
      lastError = jointTraj ? Vec(desired.q - q) : taskError(desired.x);
    if (options.record) {
      append(*cT, t);
      append(*cQ, q);
      append(*cQd, qd);
      append(*cTauCmd, tauCmd);
      append(*cTau, tauApplied);
      append(*cX, detail::taskPosition(*sys, s));
      append(*cXd, detail::taskVelocity(*sys, s));
      if (traj) {
        append(*cDes, jointTraj ? desired.q : desired.x);
        append(*cDesD, jointTraj ? desired.qd : desired.xd);
        append(*cE, lastError);
      }
    }
    if (options.record || squareTask) {
      const Mat J = detail::jacobian(*sys, s);
      if (squareTask) crossings.observe(t, J, q, events);
      if (options.record) {
        const auto cond = detail::conditioning(J);
        append(*cW, cond.manipulability);
        append(*cCond, cond.condition);
      }
    }
    if (last) break;

    // Hold the torque (and the disturbance) over [t_k, t_k+1).
    SimTK::State& in = stepper->inputs();
    for (int i = 0; i < n; ++i) heldTorque[i] = tauApplied[i];
    sys->held.setAllMobilityForces(in, heldTorque);
    sys->held.clearAllBodyForces(in);
    for (const Disturbance& d : options.disturbances)
      if (d.start <= t && t < d.end)
        sys->held.addForceToBodyPoint(in, sys->lastBody(), sys->endEffector, detail::toSimTK(d.force));

    const double tNext = static_cast<double>(k + 1) / rate;
    const std::string failure = stepper->advance(t, tNext);
    if (!failure.empty()) {
      result.status = RunStatus::Diverged;
      result.reason = failure;
      break;
    }
  }

  // ---- Result ----
  if (saturated > 0) {
    std::string joints;
    for (int i = 0; i < n; ++i)
      if (saturatedJoints[i]) joints += cat(joints.empty() ? "" : ", ", i + 1);
    events.push_back(Event{firstSat, "saturation",
                           cat("torque clipped at ", saturated, " samples between t = ", num(firstSat),
                               " s and t = ", num(lastSat), " s (joint", joints.find(',') == std::string::npos ? " " : "s ",
                               joints, ")")});
  }
  result.events = std::move(events);
  result.saturatedSamples = saturated;
  result.finalQ = q;
  result.finalQd = qd;
  if (options.record) {
    result.recording = std::move(r.rec);
    result.metrics = computeMetrics(result.recording);
  } else {
    result.metrics.peakTorque = peak;
    result.metrics.torqueEffort = effort;
    if (lastError.size()) result.metrics.finalError = lastError.norm();
  }
  result.integrator = integratorName(kind);
  result.wallSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
  return result;
}

}  // namespace osclab
