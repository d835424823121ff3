// A run: the plant (Simbody, the truth) under a controller sampled at a fixed rate with
// zero-order hold, recorded at every sample.
#pragma once

#include <cstdint>
#include <optional>

#include "engine/controller.hpp"
#include "engine/recording.hpp"
#include "engine/trajectory.hpp"

namespace osclab {

enum class IntegratorKind {
  RungeKuttaMerson,    // 4th order, error-controlled: the default
  RungeKutta4,         // classical RK4 without error control, fixed step min(control period, maxStepSize or 1 ms)
  RungeKuttaNystrom4,  // 4th-order Runge-Kutta-Nystrom for qdd = f(q, qd), fixed step as RungeKutta4: the fastest
  RungeKuttaFeldberg,  // 5th order, error-controlled
  RungeKutta3,         // 3rd order, error-controlled
  SemiExplicitEuler2,  // cheap, error-controlled, less accurate
  ExplicitEuler,       // fixed step = the control period (for showing integration error)
};

/// The integrator's name in lab scripts and reports ("runge_kutta_nystrom4", ...), and back
/// (nullopt for an unknown name). integratorNames() lists them all, the default first.
const char* integratorName(IntegratorKind kind);
std::optional<IntegratorKind> integratorFromName(const std::string& name);
const std::vector<std::string>& integratorNames();

/// A force on the end-effector point during [start, end) (ground frame, N).
struct Disturbance {
  Vec3 force = Vec3::Zero();
  double start = 0, end = 0;
};

/// Gaussian noise added to the measured q and qd (not to the plant), reproducible from the seed.
struct SensorNoise {
  double qStd = 0;   // [rad]
  double qdStd = 0;  // [rad/s]
  std::uint64_t seed = 1;
};

struct SimulationOptions {
  Vec q0, qd0;                    // initial state (n); empty = zeros
  double duration = 5.0;          // [s], > 0
  double controlRate = 1000.0;    // [Hz], > 0; the torque is held between samples
  IntegratorKind integrator = IntegratorKind::RungeKuttaMerson;
  double accuracy = 1e-8;         // integrator's relative accuracy (error-controlled kinds)
  double maxStepSize = 0;         // [s] cap on the integrator's internal step; 0 = the control period (RK4: at most 1 ms)
  std::optional<Vec> torqueLimit; // per joint (n) [N m]; default: the description's limits
  SensorNoise noise;
  bool computationDelay = false;  // the torque computed at sample k is applied from sample k+1
  std::vector<Disturbance> disturbances;
  TrajectoryPtr trajectory;       // optional; fills Desired and the error channel
  double maxJointSpeed = 1e3;     // |qd_i| above this: diverged [rad/s]
  double maxJointAngle = 1e3;     // |q_i| above this: diverged [rad]
  bool record = true;             // false: metrics only from the final state (benchmarks)
};

enum class RunStatus { Completed, Diverged };

struct SimulationResult {
  RunStatus status = RunStatus::Completed;
  double endTime = 0;          // last time reached [s]
  std::string reason;          // why it diverged ("qd2 = 1.3e3 rad/s exceeds 1e3 at t = 0.412 s")
  Recording recording;
  Metrics metrics;
  std::vector<Event> events;   // singularities, saturation (first and last time, count), ...
  int saturatedSamples = 0;    // samples at which any joint's torque was clipped
  Vec finalQ, finalQd;
  double wallSeconds = 0;
  std::string integrator;      // integratorName of the one that ran
};

/// Simulates `plant` under `controller`, which sees the robot through a Model built from
/// `model` (pass the plant's own description for an exact model). Never throws for a diverging
/// run; throws std::invalid_argument for bad options (naming the option) and rethrows what the
/// controller throws, with the sample time prefixed.
SimulationResult simulate(const SystemDescription& plant, Controller& controller,
                          const SystemDescription& model, const SimulationOptions& options);

}  // namespace osclab
