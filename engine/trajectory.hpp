// Desired motions, joint-space or Cartesian, each giving position, velocity and acceleration
// analytically (issue 3 implements them; the simulation only needs the interface).
#pragma once

#include <memory>
#include <vector>

#include "engine/types.hpp"

namespace osclab {

struct TrajectoryPoint {
  Vec position, velocity, acceleration;  // all of size dim()
};

/// Whether a trajectory's coordinates are joint angles or task coordinates.
enum class TrajectorySpace { Joint, Task };

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual int dim() const = 0;
  virtual TrajectorySpace space() const = 0;
  /// Holds the final point after duration() (velocity and acceleration zero for point-to-point).
  virtual TrajectoryPoint at(double t) const = 0;
  virtual double duration() const = 0;  // 0 for a set point; periodic paths: one period
  virtual std::string describe() const = 0;  // "quintic from (..) to (..) in 2 s"
};

using TrajectoryPtr = std::shared_ptr<const Trajectory>;

// Factories; each throws std::invalid_argument on bad parameters (zero or negative duration,
// non-positive radius, mismatched sizes), naming the parameter and the value found.
TrajectoryPtr setPoint(TrajectorySpace space, const Vec& target);
/// Minimum-jerk point to point: p = p0 + (p1 - p0) s, s = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t/T.
TrajectoryPtr quintic(TrajectorySpace space, const Vec& from, const Vec& to, double duration,
                      double startTime = 0.0);
/// How a straight line's path parameter s (0 to 1 over the duration T) runs in time:
/// Quintic: s = 10 tau^3 - 15 tau^4 + 6 tau^5 (zero velocity and acceleration at both ends);
/// ConstantSpeed: s = tau (speed L / T throughout: it jumps at the ends);
/// Trapezoidal: constant acceleration over the first blend * T, constant speed
/// L / (T (1 - blend)), constant deceleration over the last blend * T (0 < blend <= 1/2).
struct LineTiming {
  enum class Kind { Quintic, ConstantSpeed, Trapezoidal } kind = Kind::Quintic;
  double blend = 0.25;
};
/// The blend of a trapezoidal profile covering `length` in `duration` with the acceleration
/// `acceleration` during the blends: the smaller root of b^2 - b + L / (a T^2) = 0. Throws when
/// a < 4 L / T^2 (not enough to get there in time: the triangle's acceleration).
double trapezoidalBlend(double length, double duration, double acceleration);
/// Cartesian straight line, quintic timing by default (then the same as quintic() in
/// TrajectorySpace::Task).
TrajectoryPtr straightLine(const Vec& from, const Vec& to, double duration, double startTime = 0.0,
                           LineTiming timing = {});
/// Circle of `radius` about `centre` in the plane spanned by the first two task axes
/// (for 3-D tasks, in the plane through centre spanned by u and v), period T, start angle phase.
TrajectoryPtr circle(const Vec& centre, double radius, double period, double phase = 0.0);
/// Lissajous figure-eight: x = cx + a sin(w t), y = cy + b sin(2 w t) / 2, w = 2 pi / period.
TrajectoryPtr figureEight(const Vec& centre, double width, double height, double period);
/// Piecewise quintic through via points at the given times (zero velocity and acceleration at
/// the ends, continuous velocity and acceleration at the vias).
TrajectoryPtr viaPoints(TrajectorySpace space, const std::vector<Vec>& points,
                        const std::vector<double>& times);

/// A pose path for a pose task (dim 6): the position from `path` (a 3-D task trajectory), the
/// orientation slerped from R0 to R1 with quintic timing s(t) over [startTime, startTime + T]:
/// R(t) = exp(s w) R0 with w = log(R1 R0^T), so omega = s' w and alpha = s'' w (in ground).
/// Rows: position, then the rotation vector log R(t); velocity (v, omega); acceleration (a, alpha).
TrajectoryPtr poseTrajectory(TrajectoryPtr path, const Mat3& R0, const Mat3& R1, double duration,
                             double startTime = 0.0);

}  // namespace osclab
