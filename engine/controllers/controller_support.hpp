// What the controllers share: gain checks, reading the desired motion, task errors, and the
// singularity-robust inverses of J and of J M^-1 J^T with once-per-entry event reporting.
// Internal to engine/controllers (not part of the Lua-facing contract).
#pragma once

#include <string>

#include "engine/controller.hpp"
#include "engine/controllers/controllers.hpp"

namespace osclab::detail {

/// Factory check: a gain vector is non-empty (unless allowEmpty), finite and >= 0.
/// "JointComputedTorque: 'kp' must be finite and >= 0, got -1 at index 2".
void checkGain(const std::string& controller, const std::string& gain, const Vec& values,
               bool allowEmpty = false);
/// Factory check: a scalar gain is finite and >= 0 (or > 0 when strictlyPositive).
void checkScalarGain(const std::string& controller, const std::string& gain, double value,
                     bool strictlyPositive = false);
/// Factory check of the singularity options (positive damping, threshold and floor).
void checkSingularityHandling(const std::string& controller, const SingularityHandling& h);

/// First-sample check and broadcast: a gain of size 1 becomes `size` copies; size `size` is
/// kept; anything else throws "JointPD: 'kp' has 3 values, expected 1 or 2 (the arm's dof)".
Vec expandGain(const std::string& controller, const std::string& gain, const Vec& values, int size,
               const std::string& sizeName);

/// Desired joint motion (n): q_d required; an empty qd_d or qdd_d means zero (a bare set point).
struct JointTarget { Vec q, qd, qdd; };
JointTarget jointTarget(const std::string& controller, const Desired& desired, int n);

/// Desired task motion (m): x_d required; an empty xd_d or xdd_d means zero.
struct TaskTarget { Vec x, xd, xdd; };
TaskTarget taskTarget(const std::string& controller, const Desired& desired, int m);

/// x_d - x at the model's state (m). For TaskSpace::Pose the angular rows are the orientation
/// error of `kind` (engine/orientation.hpp) between R(x_d angular) and R, x_d's angular rows
/// being a rotation vector.
Vec taskError(const Model& model, const Vec& xDesired,
              OrientationError kind = OrientationError::RotationVector);

/// The manipulability damping schedule: lambda^2 = lambda_max^2 (1 - (w / w0)^2) for w < w0, else 0.
double dampingSquared(double manipulability, const SingularityHandling& h);

/// An inverse of J (n x m) chosen by the SingularityHandling:
/// None: the (pseudo-)inverse V S^-1 U^T; singular when sigma_min <= 1e-10 sigma_max, and then zero.
/// DampedLeastSquares: J* = J^T (J J^T + lambda^2 I)^-1; "singular region" while w < w0.
/// Truncation: V S^+ U^T with the singular values whose square (an eigenvalue of J J^T) is below
/// eigenvalueFloor dropped; "singular region" while any is dropped.
/// ConditionClamp: V S'^-1 U^T with sigma'_i = max(sigma_i, sigma_max / maxCondition); "singular
/// region" while any is raised.
struct RobustInverse {
  Mat inverse;         // (n x m)
  bool singular = false;  // inside the singular region (events are reported on entry)
  std::string detail;     // for the event
};
RobustInverse invertJacobian(const Mat& J, const SingularityHandling& h);

/// Lambda = (J M^-1 J^T)^-1 chosen by the SingularityHandling, given A = J M^-1 J^T (m x m):
/// None: A^-1; singular when the smallest eigenvalue <= 1e-10 the largest, and then Lambda = 0.
/// DampedLeastSquares: (A + lambda^2 I)^-1 with the manipulability schedule.
/// Truncation: V diag(1/e_i for e_i >= eigenvalueFloor, else 0) V^T.
/// ConditionClamp: V diag(1/max(e_i, e_max / maxCondition)) V^T: its condition number is at most
/// maxCondition (Isaac Lab's fix for a UR10's operational-space controller clamps it so).
/// `projector` is the undamped inverse used for Jbar and N (theory.md: "build null-space
/// projectors from the undamped inverse"): A^-1 with eigenvalues <= 1e-10 e_max dropped.
struct RobustTaskInertia {
  Mat Lambda, projector;  // (m x m)
  bool singular = false;
  std::string detail;
};
RobustTaskInertia invertTaskInertia(const Mat& A, double manipulability, const SingularityHandling& h);

/// Reports "singularity" once per entry into the singular region, not at every sample.
class SingularityMonitor {
 public:
  void update(const ControlContext& ctx, const std::string& controller, const RobustInverse& r) {
    update(ctx, controller, r.singular, r.detail);
  }
  void update(const ControlContext& ctx, const std::string& controller, bool singular,
              const std::string& detail) {
    if (singular && !inside_) ctx.report("singularity", controller + ": " + detail);
    inside_ = singular;
  }
  void reset() { inside_ = false; }

 private:
  bool inside_ = false;
};

}  // namespace osclab::detail
