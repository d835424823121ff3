// osclab_bench: the cost and accuracy of the simulation loop (docs/performance.md).
// For the two-link and the spatial arm, 10 s at 1 kHz along a joint path through via points:
//   - "replay": the loop with a controller that only replays precomputed torques (the bare
//     plant integration plus the per-sample restart, along the same trajectory);
//   - the built-in C++ joint computed-torque controller, recording on and off;
//     each with the default integrator (RK Merson) and the labs' (fixed-step RK Nystrom 4);
//   - the final-state error of each run against a reference run (RK Feldberg, accuracy 1e-12,
//     internal steps of at most 0.1 ms);
//   - a sweep of integrators and accuracies (cost against error) for the computed-torque run.
// Usage: osclab_bench [--quick]   (--quick: 2 s runs, no sweep)
#include <time.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "engine/controllers/controllers.hpp"
#include "engine/simulation.hpp"

using namespace osclab;

namespace {

/// Returns torques recorded from an earlier run, sample by sample: costs (almost) nothing.
class Replay final : public Controller {
 public:
  explicit Replay(Mat tau) : tau_(std::move(tau)) {}
  std::string name() const override { return "replay"; }
  void reset() override { k_ = 0; }
  Vec torque(const ControlContext&) override {
    const int k = std::min<int>(k_++, static_cast<int>(tau_.rows()) - 1);
    return tau_.row(k).transpose();
  }

 private:
  Mat tau_;
  int k_ = 0;
};

struct Scenario {
  std::string label;
  ArmDescription arm;
  TrajectoryPtr path;
  Vec q0;
  ComputedTorqueGains gains;
};

Scenario twoLinkScenario(double duration) {
  Scenario s;
  s.label = "two-link";
  s.arm = twoLinkArm();
  Vec a(2), b(2), c(2);
  a << 0.2, 0.4;
  b << 1.2, -0.8;
  c << -0.3, 1.5;
  s.q0 = a;
  s.path = viaPoints(TrajectorySpace::Joint, {a, b, c, a}, {0, 0.3 * duration, 0.6 * duration, 0.9 * duration});
  s.gains.kp = Vec::Constant(2, 100);
  s.gains.kv = Vec::Constant(2, 20);
  return s;
}

Scenario spatialScenario(double duration) {
  Scenario s;
  s.label = "spatial";
  s.arm = spatialArm();
  const Vec a = s.arm.poses.at("home"), b = s.arm.poses.at("ready");
  Vec c = b;
  c[0] = -0.8;
  c[2] = 1.0;
  s.q0 = a;
  s.path = viaPoints(TrajectorySpace::Joint, {a, b, c, a}, {0, 0.3 * duration, 0.6 * duration, 0.9 * duration});
  s.gains.kp = Vec::Constant(6, 100);
  s.gains.kv = Vec::Constant(6, 20);
  return s;
}

SimulationOptions baseOptions(const Scenario& s, double duration) {
  SimulationOptions o;
  o.q0 = s.q0;
  o.duration = duration;
  o.trajectory = s.path;
  return o;
}

double stateError(const SimulationResult& r, const SimulationResult& ref) {
  return std::max((r.finalQ - ref.finalQ).cwiseAbs().maxCoeff(), (r.finalQd - ref.finalQd).cwiseAbs().maxCoeff());
}

const char* displayName(IntegratorKind k) {
  switch (k) {
    case IntegratorKind::RungeKutta4: return "RK4 (fixed step)";
    case IntegratorKind::RungeKuttaNystrom4: return "RK Nystrom 4 (fixed)";
    case IntegratorKind::RungeKuttaMerson: return "RK Merson";
    case IntegratorKind::RungeKuttaFeldberg: return "RK Feldberg";
    case IntegratorKind::RungeKutta3: return "RK3";
    case IntegratorKind::SemiExplicitEuler2: return "semi-explicit Euler 2";
    case IntegratorKind::ExplicitEuler: return "explicit Euler (h = T)";
  }
  return "?";
}

double cpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/// Best of `repeats` runs by process CPU time: the machine is shared, so wall time includes
/// waiting for a core; CPU time is what the loop costs. wallSeconds is kept beside it.
struct Timed {
  SimulationResult result;
  double cpu = 0;
};
Timed timed(const Scenario& s, Controller& c, SimulationOptions o, int repeats) {
  Timed best;
  for (int i = 0; i < repeats; ++i) {
    const double t0 = cpuSeconds();
    SimulationResult r = simulate(s.arm, c, s.arm, o);
    const double cpu = cpuSeconds() - t0;
    if (i == 0 || cpu < best.cpu) best = Timed{std::move(r), cpu};
  }
  return best;
}

void runScenario(const Scenario& s, double duration, bool sweep) {
  const double steps = duration * 1000;
  SimulationOptions ref = baseOptions(s, duration);
  ref.integrator = IntegratorKind::RungeKuttaFeldberg;
  ref.accuracy = 1e-12;
  ref.maxStepSize = 1e-4;  // ten 5th-order steps per control period at least
  auto ct = makeComputedTorque(s.gains);
  const SimulationResult reference = simulate(s.arm, *ct, s.arm, ref);

  std::printf("\n== %s arm, %g s at 1 kHz, joint computed torque (Kp 100, Kv 20) along via points ==\n",
              s.label.c_str(), duration);
  std::printf("reference: RK Feldberg, accuracy 1e-12, steps <= 0.1 ms, %.3f s wall, final tracking error %.3g rad\n",
              reference.wallSeconds, reference.metrics.finalError);
  SimulationOptions o = baseOptions(s, duration);
  for (IntegratorKind kind : {IntegratorKind::RungeKuttaMerson, IntegratorKind::RungeKuttaNystrom4}) {
    std::printf("%-44s %10s %10s %10s %12s\n",
                kind == IntegratorKind::RungeKuttaMerson ? "RK Merson (the default), accuracy 1e-8"
                                                         : "RK Nystrom 4, fixed step 1 ms (the labs')",
                "us/step", "wall us", "sim s/s", "final err");
    SimulationOptions ok = o;
    ok.integrator = kind;
    const Timed withRec = timed(s, *ct, ok, 3);
    Replay replay(withRec.result.recording.matrix("tau"));
    SimulationOptions bare = ok;
    bare.record = false;
    bare.trajectory = nullptr;
    const Timed replayRun = timed(s, replay, bare, 3);
    SimulationOptions noRec = ok;
    noRec.record = false;
    const Timed withoutRec = timed(s, *ct, noRec, 3);
    auto row = [&](const char* what, const Timed& r) {
      std::printf("  %-42s %10.2f %10.2f %10.1f %12.3g\n", what, r.cpu / steps * 1e6, r.result.wallSeconds / steps * 1e6,
                  duration / r.cpu, stateError(r.result, reference));
    };
    row("replayed torques, no recording (bare loop)", replayRun);
    row("C++ computed torque, no recording", withoutRec);
    row("C++ computed torque, recording on", withRec);
    std::printf("  controller + recording add %.0f%% to the bare loop (CPU time)\n", 100 * (withRec.cpu / replayRun.cpu - 1));
  }

  if (!sweep) return;
  std::printf("%-24s %10s %12s %14s\n", "integrator", "accuracy", "us/step", "final err");
  for (IntegratorKind k : {IntegratorKind::RungeKuttaMerson, IntegratorKind::RungeKutta3,
                           IntegratorKind::RungeKuttaFeldberg, IntegratorKind::SemiExplicitEuler2}) {
    for (double acc : {1e-6, 1e-7, 1e-8, 1e-9, 1e-10}) {
      SimulationOptions so = o;
      so.integrator = k;
      so.accuracy = acc;
      so.record = false;
      const Timed r = timed(s, *ct, so, 2);
      std::printf("%-24s %10.0e %12.2f %14.3g\n", displayName(k), acc, r.cpu / steps * 1e6,
                  stateError(r.result, reference));
    }
  }
  for (IntegratorKind k : {IntegratorKind::RungeKutta4, IntegratorKind::RungeKuttaNystrom4})
  for (double step : {1e-3, 5e-4, 2.5e-4}) {
    SimulationOptions so = o;
    so.integrator = k;
    so.maxStepSize = step;
    so.record = false;
    const Timed r = timed(s, *ct, so, 2);
    char label[32];
    std::snprintf(label, sizeof label, "dt %g ms", step * 1e3);
    std::printf("%-24s %10s %12.2f %14.3g\n", displayName(so.integrator), label, r.cpu / steps * 1e6,
                stateError(r.result, reference));
  }
  SimulationOptions eo = o;
  eo.integrator = IntegratorKind::ExplicitEuler;
  eo.record = false;
  const Timed r = timed(s, *ct, eo, 2);
  std::printf("%-24s %10s %12.2f %14.3g\n", displayName(eo.integrator), "-", r.cpu / steps * 1e6,
              stateError(r.result, reference));
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  if (argc > 1 && !quick) {
    std::fprintf(stderr, "usage: osclab_bench [--quick]\n");
    return 2;
  }
  const double duration = quick ? 2.0 : 10.0;
  std::printf("osclab_bench: simulation loop cost (best of 3 runs by process CPU time; wall time beside it)\n");
  runScenario(twoLinkScenario(duration), duration, !quick);
  runScenario(spatialScenario(duration), duration, !quick);
  return 0;
}
