// The controller interface: what the simulation calls at every control sample.
#pragma once

#include <string>
#include <vector>

#include "engine/model.hpp"

namespace osclab {

/// What the trajectory asks for at the sample time. Vectors are empty where not given:
/// a joint trajectory fills q_d, qd_d, qdd_d; a task trajectory fills x_d, xd_d, xdd_d.
struct Desired {
  Vec q, qd, qdd;  // joint space (n)
  Vec x, xd, xdd;  // task space (m)
};

/// Something worth telling the user that happened during a run (not a failure of the run).
struct Event {
  double t = 0;
  std::string kind;    // "singularity", "saturation", "ik_failed", ...
  std::string detail;  // "J is singular (sigma_min = 3e-17): damped inverse used"
};

/// What a controller sees at one control sample.
struct ControlContext {
  double t = 0;        // sample time [s]
  const Vec& q;        // measured joint positions (with noise, if any) (n)
  const Vec& qd;       // measured joint velocities (n)
  const Desired& desired;
  const Model& model;  // the controller's OWN model, already set to (q, qd)
  std::vector<Event>& events;
  double dt = 0;       // sample period [s]: 1 / rate, the time until the next sample (0: unknown)

  void report(const std::string& kind, const std::string& detail) const {
    events.push_back(Event{t, kind, detail});
  }
};

/// A control law: given the sampled measurement and the controller's model, the joint torques.
/// The torque is held constant until the next sample (zero-order hold).
class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  /// Called once before a run starts (clear integrators, previous samples, ...).
  virtual void reset() {}
  /// The commanded joint torques (n). Throwing aborts the run with that message.
  virtual Vec torque(const ControlContext& ctx) = 0;
};

/// Applies no torque: for free responses and the bare-integration benchmark.
class ZeroTorque final : public Controller {
 public:
  std::string name() const override { return "zero_torque"; }
  Vec torque(const ControlContext& ctx) override { return Vec::Zero(ctx.q.size()); }
};

}  // namespace osclab
