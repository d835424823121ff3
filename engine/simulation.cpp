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

std::unique_ptr<SimTK::Integrator> makeIntegrator(const SimbodySystem& sys, IntegratorKind kind,
                                                  double accuracy, double h, double maxStep) {
  std::unique_ptr<SimTK::Integrator> integ;
  switch (kind) {
    case IntegratorKind::RungeKuttaMerson: integ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(sys.system); break;
    case IntegratorKind::RungeKuttaFeldberg: integ = std::make_unique<SimTK::RungeKuttaFeldbergIntegrator>(sys.system); break;
    case IntegratorKind::RungeKutta3: integ = std::make_unique<SimTK::RungeKutta3Integrator>(sys.system); break;
    case IntegratorKind::SemiExplicitEuler2: integ = std::make_unique<SimTK::SemiExplicitEuler2Integrator>(sys.system); break;
    case IntegratorKind::ExplicitEuler: {
      // Pitfall 7: the Euler integrator is error-controlled unless given a fixed step.
      auto euler = std::make_unique<SimTK::ExplicitEulerIntegrator>(sys.system, h);
      euler->setFixedStepSize(h);
      integ = std::move(euler);
      break;
    }
  }
  OSCLAB_DEMAND(integ);
  if (kind != IntegratorKind::ExplicitEuler) {
    integ->setAccuracy(accuracy);
    if (maxStep > 0 && maxStep < h) integ->setMaximumStepSize(maxStep);
  }
  // A run that needs this many internal steps for one control period has blown up or is
  // hopelessly stiff: end it as diverged rather than hang.
  integ->setInternalStepLimit(20000);
  return integ;
}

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
  auto integ = makeIntegrator(*sys, options.integrator, options.accuracy, h, options.maxStepSize);
  integ->initialize(state);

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
  controller.reset();

  auto taskError = [&](const Vec& xDesired) -> Vec {
    // x_d - x; for a Pose the orientation rows are orientationError(R_d, R).
    Vec e = xDesired - detail::taskPosition(*sys, integ->getState());
    if (pose) {
      const Mat3 Rd = detail::rotationFromVector(xDesired.tail<3>());
      e.tail<3>() = orientationError(Rd, detail::endEffectorOrientation(*sys, integ->getState()));
    }
    return e;
  };

  long k = 0;
  for (;; ++k) {
    const double t = static_cast<double>(k) / rate;  // sample times k / rate do not drift
    const SimTK::State& s = integ->getState();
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
    ControlContext ctx{t, qMeas, qdMeas, desired, model, events};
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
      const auto cond = detail::conditioning(detail::jacobian(*sys, s));
      append(*cW, cond.manipulability);
      append(*cCond, cond.condition);
    }
    if (last) break;

    // Hold the torque (and the disturbance) over [t_k, t_k+1).
    SimTK::State& adv = integ->updAdvancedState();
    for (int i = 0; i < n; ++i) heldTorque[i] = tauApplied[i];
    sys->held.setAllMobilityForces(adv, heldTorque);
    sys->held.clearAllBodyForces(adv);
    for (const Disturbance& d : options.disturbances)
      if (d.start <= t && t < d.end)
        sys->held.addForceToBodyPoint(adv, sys->lastBody(), sys->endEffector, detail::toSimTK(d.force));
    integ->reinitialize(SimTK::Stage::Dynamics, false);

    const double tNext = static_cast<double>(k + 1) / rate;
    std::string failure;
    try {
      // After reinitialize() the first stepTo() only reports StartOfContinuousInterval.
      auto status = integ->stepTo(tNext, tNext);
      if (status == SimTK::Integrator::StartOfContinuousInterval) status = integ->stepTo(tNext, tNext);
      if (status == SimTK::Integrator::ReachedStepLimit)
        failure = cat("the integrator needed more than 20000 steps between ", atTime(t), " and t = ", num(tNext),
                      " s (the state is blowing up or the system is too stiff)");
      else if (std::abs(integ->getTime() - tNext) > 1e-9 * h)
        failure = cat("the integrator stopped at t = ", num(integ->getTime()), " s before reaching t = ", num(tNext),
                      " s (", SimTK::Integrator::getSuccessfulStepStatusString(status), ")");
    } catch (const std::exception& e) {
      failure = cat("the integrator failed after ", atTime(t), ": ", e.what());
    }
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
  result.wallSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
  return result;
}

}  // namespace osclab
