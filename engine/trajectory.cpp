// Trajectories (issue 3): every factory of engine/trajectory.hpp, with position, velocity and
// acceleration in closed form (no numerical differentiation anywhere).
#include "engine/trajectory.hpp"

#include "engine/orientation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace osclab {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string spaceName(TrajectorySpace space) {
  return space == TrajectorySpace::Joint ? "joint" : "task";
}

std::string format(const Vec& v) {
  std::ostringstream os;
  os << "(";
  for (int i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
  os << ")";
  return os.str();
}

void requireFinite(const char* factory, const char* parameter, const Vec& v) {
  if (v.size() == 0)
    throw std::invalid_argument(cat(factory, ": '", parameter, "' must have at least 1 value, got 0"));
  for (int i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw std::invalid_argument(cat(factory, ": '", parameter, "' must be finite, got ", v[i],
                                      " at index ", i + 1));
}

void requirePositive(const char* factory, const char* parameter, double value) {
  if (!(std::isfinite(value) && value > 0))
    throw std::invalid_argument(
        cat(factory, ": '", parameter, "' must be finite and > 0, got ", value));
}

void requireSameSize(const char* factory, const char* a, const Vec& va, const char* b,
                     const Vec& vb) {
  if (va.size() != vb.size())
    throw std::invalid_argument(cat(factory, ": '", a, "' has ", va.size(), " values but '", b,
                                    "' has ", vb.size(), "; they must match"));
}

/// Quintic (minimum-jerk) time scaling with zero velocity and acceleration at both ends:
/// s = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / T, and its first two time derivatives.
struct Scaling {
  double s, sd, sdd;
};
Scaling minimumJerk(double t, double T) {
  if (t <= 0) return {0, 0, 0};
  if (t >= T) return {1, 0, 0};
  const double u = t / T;
  const double u2 = u * u, u3 = u2 * u;
  return {u3 * (10 - 15 * u + 6 * u2), 30 * u2 * (1 - 2 * u + u2) / T,
          60 * u * (1 - 3 * u + 2 * u2) / (T * T)};
}

/// s = tau: constant speed, the velocity jumps from and to zero at the ends.
Scaling constantSpeed(double t, double T) {
  if (t <= 0) return {0, 0, 0};
  if (t >= T) return {1, 0, 0};
  return {t / T, 1 / T, 0};
}

/// The trapezoidal velocity profile with blends of b T: peak rate V = 1 / (T (1 - b)),
/// acceleration A = V / (b T); s = A t^2 / 2, then A (b T)^2 / 2 + V (t - b T), then
/// 1 - A (T - t)^2 / 2.
Scaling trapezoidal(double t, double T, double b) {
  if (t <= 0) return {0, 0, 0};
  if (t >= T) return {1, 0, 0};
  const double V = 1 / (T * (1 - b)), A = V / (b * T), tb = b * T;
  if (t < tb) return {A * t * t / 2, A * t, A};
  if (t <= T - tb) return {A * tb * tb / 2 + V * (t - tb), V, 0};
  const double r = T - t;
  return {1 - A * r * r / 2, A * r, -A};
}

Scaling lineScaling(const LineTiming& timing, double t, double T) {
  switch (timing.kind) {
    case LineTiming::Kind::ConstantSpeed: return constantSpeed(t, T);
    case LineTiming::Kind::Trapezoidal: return trapezoidal(t, T, timing.blend);
    case LineTiming::Kind::Quintic: break;
  }
  return minimumJerk(t, T);
}

class SetPointTrajectory final : public Trajectory {
 public:
  SetPointTrajectory(TrajectorySpace space, Vec target) : space_(space), target_(std::move(target)) {}
  int dim() const override { return static_cast<int>(target_.size()); }
  TrajectorySpace space() const override { return space_; }
  TrajectoryPoint at(double) const override {
    return {target_, Vec::Zero(dim()), Vec::Zero(dim())};
  }
  double duration() const override { return 0.0; }
  std::string describe() const override {
    return cat(spaceName(space_), " set point ", format(target_));
  }

 private:
  TrajectorySpace space_;
  Vec target_;
};

/// p = p0 + (p1 - p0) s(t - t0): before t0 it holds p0, after t0 + T it holds p1.
class QuinticTrajectory final : public Trajectory {
 public:
  QuinticTrajectory(TrajectorySpace space, Vec from, Vec to, double T, double t0, std::string kind,
                    LineTiming timing = {})
      : space_(space), from_(std::move(from)), to_(std::move(to)), T_(T), t0_(t0),
        kind_(std::move(kind)), timing_(timing) {}
  int dim() const override { return static_cast<int>(from_.size()); }
  TrajectorySpace space() const override { return space_; }
  TrajectoryPoint at(double t) const override {
    const Scaling sc = lineScaling(timing_, t - t0_, T_);
    const Vec step = to_ - from_;
    return {from_ + step * sc.s, step * sc.sd, step * sc.sdd};
  }
  double duration() const override { return t0_ + T_; }  // the time of arrival
  std::string describe() const override {
    std::string d = cat(kind_, " from ", format(from_), " to ", format(to_), " in ", T_, " s");
    if (t0_ != 0) d += cat(" starting at ", t0_, " s");
    return d;
  }

 private:
  TrajectorySpace space_;
  Vec from_, to_;
  double T_, t0_;
  std::string kind_;
  LineTiming timing_;
};

/// p = c + r (cos(w t + phi) e1 + sin(w t + phi) e2), w = 2 pi / period: a task-space circle in
/// the plane of the first two coordinates; the other coordinates stay at the centre's.
class CircleTrajectory final : public Trajectory {
 public:
  CircleTrajectory(Vec centre, double radius, double period, double phase)
      : c_(std::move(centre)), r_(radius), period_(period), phase_(phase) {}
  int dim() const override { return static_cast<int>(c_.size()); }
  TrajectorySpace space() const override { return TrajectorySpace::Task; }
  TrajectoryPoint at(double t) const override {
    const double w = 2 * kPi / period_;
    const double a = w * t + phase_, ca = std::cos(a), sa = std::sin(a);
    TrajectoryPoint p{c_, Vec::Zero(dim()), Vec::Zero(dim())};
    p.position[0] += r_ * ca;
    p.position[1] += r_ * sa;
    p.velocity[0] = -r_ * w * sa;
    p.velocity[1] = r_ * w * ca;
    p.acceleration[0] = -r_ * w * w * ca;
    p.acceleration[1] = -r_ * w * w * sa;
    return p;
  }
  double duration() const override { return period_; }
  std::string describe() const override {
    return cat("circle of radius ", r_, " about ", format(c_), ", period ", period_, " s");
  }

 private:
  Vec c_;
  double r_, period_, phase_;
};

/// Lissajous figure-eight: x = cx + a sin(w t), y = cy + b sin(2 w t) / 2 with a = width / 2 and
/// b = height, so the figure spans width x height about the centre.
class FigureEightTrajectory final : public Trajectory {
 public:
  FigureEightTrajectory(Vec centre, double width, double height, double period)
      : c_(std::move(centre)), width_(width), height_(height), period_(period) {}
  int dim() const override { return static_cast<int>(c_.size()); }
  TrajectorySpace space() const override { return TrajectorySpace::Task; }
  TrajectoryPoint at(double t) const override {
    const double w = 2 * kPi / period_, a = width_ / 2, b = height_;
    TrajectoryPoint p{c_, Vec::Zero(dim()), Vec::Zero(dim())};
    p.position[0] += a * std::sin(w * t);
    p.position[1] += b * std::sin(2 * w * t) / 2;
    p.velocity[0] = a * w * std::cos(w * t);
    p.velocity[1] = b * w * std::cos(2 * w * t);
    p.acceleration[0] = -a * w * w * std::sin(w * t);
    p.acceleration[1] = -2 * b * w * w * std::sin(2 * w * t);
    return p;
  }
  double duration() const override { return period_; }
  std::string describe() const override {
    return cat("figure-eight ", width_, " x ", height_, " about ", format(c_), ", period ",
               period_, " s");
  }

 private:
  Vec c_;
  double width_, height_, period_;
};

/// Piecewise quintic: on [t_i, t_i+1] the quintic with the given position, velocity and
/// acceleration at both ends. Ends: velocity and acceleration zero. Vias: velocity is the mean of
/// the two adjacent chord slopes (zero where they differ in sign, so the path does not overshoot a
/// via that is an extremum), acceleration zero; both are shared by the two segments that meet
/// there, so velocity and acceleration are continuous.
class ViaPointTrajectory final : public Trajectory {
 public:
  ViaPointTrajectory(TrajectorySpace space, std::vector<Vec> points, std::vector<double> times)
      : space_(space), p_(std::move(points)), t_(std::move(times)) {
    const std::size_t n = p_.size();
    const int d = static_cast<int>(p_[0].size());
    v_.assign(n, Vec::Zero(d));
    for (std::size_t i = 1; i + 1 < n; ++i) {
      const Vec before = (p_[i] - p_[i - 1]) / (t_[i] - t_[i - 1]);
      const Vec after = (p_[i + 1] - p_[i]) / (t_[i + 1] - t_[i]);
      for (int k = 0; k < d; ++k)
        v_[i][k] = before[k] * after[k] > 0 ? 0.5 * (before[k] + after[k]) : 0.0;
    }
  }
  int dim() const override { return static_cast<int>(p_[0].size()); }
  TrajectorySpace space() const override { return space_; }
  TrajectoryPoint at(double t) const override {
    const int d = dim();
    if (t <= t_.front()) return {p_.front(), Vec::Zero(d), Vec::Zero(d)};
    if (t >= t_.back()) return {p_.back(), Vec::Zero(d), Vec::Zero(d)};
    const std::size_t i =
        static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin()) - 1;
    const double h = t_[i + 1] - t_[i], u = t - t_[i];
    // Quintic a0 + a1 u + ... + a5 u^5 with p, v and zero acceleration at u = 0 and u = h.
    const Vec& p0 = p_[i];
    const Vec& p1 = p_[i + 1];
    const Vec& v0 = v_[i];
    const Vec& v1 = v_[i + 1];
    const double h2 = h * h, h3 = h2 * h, h4 = h3 * h, h5 = h4 * h;
    const Vec a3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * h) / (2 * h3);
    const Vec a4 = (-30 * (p1 - p0) + (14 * v1 + 16 * v0) * h) / (2 * h4);
    const Vec a5 = (12 * (p1 - p0) - 6 * (v1 + v0) * h) / (2 * h5);
    const double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
    return {p0 + v0 * u + a3 * u3 + a4 * u4 + a5 * u5,
            v0 + 3 * a3 * u2 + 4 * a4 * u3 + 5 * a5 * u4,
            6 * a3 * u + 12 * a4 * u2 + 20 * a5 * u3};
  }
  double duration() const override { return t_.back(); }
  std::string describe() const override {
    return cat(spaceName(space_), " piecewise quintic through ", p_.size(), " points from ",
               format(p_.front()), " at ", t_.front(), " s to ", format(p_.back()), " at ",
               t_.back(), " s");
  }

 private:
  TrajectorySpace space_;
  std::vector<Vec> p_;
  std::vector<double> t_;
  std::vector<Vec> v_;
};

}  // namespace

TrajectoryPtr setPoint(TrajectorySpace space, const Vec& target) {
  requireFinite("setPoint", "target", target);
  return std::make_shared<SetPointTrajectory>(space, target);
}

TrajectoryPtr quintic(TrajectorySpace space, const Vec& from, const Vec& to, double duration,
                      double startTime) {
  requireFinite("quintic", "from", from);
  requireFinite("quintic", "to", to);
  requireSameSize("quintic", "from", from, "to", to);
  requirePositive("quintic", "duration", duration);
  if (!std::isfinite(startTime))
    throw std::invalid_argument(cat("quintic: 'startTime' must be finite, got ", startTime));
  return std::make_shared<QuinticTrajectory>(space, from, to, duration, startTime, "quintic");
}

double trapezoidalBlend(double length, double duration, double acceleration) {
  requirePositive("straightLine", "duration", duration);
  requirePositive("straightLine", "acceleration", acceleration);
  const double least = 4 * length / (duration * duration);
  if (acceleration < least)
    throw std::invalid_argument(cat("straightLine: 'acceleration' ", acceleration, " is too small to cover ", length,
                                    " in ", duration, " s: a trapezoidal profile needs at least 4 L / T^2 = ", least));
  const double r = length / (acceleration * duration * duration);  // <= 1/4
  return 2 * r / (1 + std::sqrt(1 - 4 * r));  // (1 - sqrt(1 - 4 r)) / 2 without cancellation
}

TrajectoryPtr straightLine(const Vec& from, const Vec& to, double duration, double startTime, LineTiming timing) {
  requireFinite("straightLine", "from", from);
  requireFinite("straightLine", "to", to);
  requireSameSize("straightLine", "from", from, "to", to);
  requirePositive("straightLine", "duration", duration);
  if (!std::isfinite(startTime))
    throw std::invalid_argument(cat("straightLine: 'startTime' must be finite, got ", startTime));
  std::string kind = "straight line";
  if (timing.kind == LineTiming::Kind::ConstantSpeed) kind += " (constant speed)";
  if (timing.kind == LineTiming::Kind::Trapezoidal) {
    if (!(timing.blend > 0 && timing.blend <= 0.5))
      throw std::invalid_argument(cat("straightLine: 'blend' must be in (0, 0.5], got ", timing.blend));
    kind += cat(" (trapezoidal, blends of ", timing.blend, " T)");
  }
  return std::make_shared<QuinticTrajectory>(TrajectorySpace::Task, from, to, duration, startTime, kind, timing);
}

TrajectoryPtr circle(const Vec& centre, double radius, double period, double phase) {
  requireFinite("circle", "centre", centre);
  if (centre.size() < 2)
    throw std::invalid_argument(
        cat("circle: 'centre' must have at least 2 values (a plane), got ", centre.size()));
  requirePositive("circle", "radius", radius);
  requirePositive("circle", "period", period);
  if (!std::isfinite(phase))
    throw std::invalid_argument(cat("circle: 'phase' must be finite, got ", phase));
  return std::make_shared<CircleTrajectory>(centre, radius, period, phase);
}

TrajectoryPtr figureEight(const Vec& centre, double width, double height, double period) {
  requireFinite("figureEight", "centre", centre);
  if (centre.size() < 2)
    throw std::invalid_argument(
        cat("figureEight: 'centre' must have at least 2 values (a plane), got ", centre.size()));
  requirePositive("figureEight", "width", width);
  requirePositive("figureEight", "height", height);
  requirePositive("figureEight", "period", period);
  return std::make_shared<FigureEightTrajectory>(centre, width, height, period);
}

TrajectoryPtr viaPoints(TrajectorySpace space, const std::vector<Vec>& points,
                        const std::vector<double>& times) {
  if (points.size() < 2)
    throw std::invalid_argument(
        cat("viaPoints: 'points' must have at least 2 points, got ", points.size()));
  if (times.size() != points.size())
    throw std::invalid_argument(cat("viaPoints: 'times' has ", times.size(), " values but 'points' has ",
                                    points.size(), "; they must match"));
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].size() != points[0].size())
      throw std::invalid_argument(cat("viaPoints: point ", i + 1, " has ", points[i].size(),
                                      " values but point 1 has ", points[0].size()));
    const std::string name = cat("points[", i + 1, "]");
    requireFinite("viaPoints", name.c_str(), points[i]);
    if (!std::isfinite(times[i]))
      throw std::invalid_argument(cat("viaPoints: time ", i + 1, " must be finite, got ", times[i]));
    if (i > 0 && !(times[i] > times[i - 1]))
      throw std::invalid_argument(cat("viaPoints: times must increase strictly, got ", times[i - 1],
                                      " then ", times[i], " at point ", i + 1));
  }
  return std::make_shared<ViaPointTrajectory>(space, points, times);
}

namespace {

/// See poseTrajectory() in engine/trajectory.hpp.
class PoseTrajectory final : public Trajectory {
 public:
  PoseTrajectory(TrajectoryPtr path, const Mat3& R0, const Mat3& R1, double T, double t0)
      : path_(std::move(path)), R0_(R0), turn_(logMap(R1 * R0.transpose())), T_(T), t0_(t0) {}
  int dim() const override { return 6; }
  TrajectorySpace space() const override { return TrajectorySpace::Task; }
  TrajectoryPoint at(double t) const override {
    const TrajectoryPoint p = path_->at(t);
    const Scaling sc = minimumJerk(t - t0_, T_);
    TrajectoryPoint out{Vec(6), Vec(6), Vec(6)};
    out.position << p.position, logMap(expMap(sc.s * turn_) * R0_);
    out.velocity << p.velocity, sc.sd * turn_;
    out.acceleration << p.acceleration, sc.sdd * turn_;
    return out;
  }
  double duration() const override { return std::max(path_->duration(), t0_ + T_); }
  std::string describe() const override {
    return cat("pose: ", path_->describe(), "; orientation slerp through ", turn_.norm(), " rad in ", T_, " s");
  }

 private:
  TrajectoryPtr path_;
  Mat3 R0_;
  Vec3 turn_;  // log(R1 R0^T)
  double T_, t0_;
};

bool isRotation(const Mat3& R) {
  return R.allFinite() && (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-9 && R.determinant() > 0;
}

}  // namespace

TrajectoryPtr poseTrajectory(TrajectoryPtr path, const Mat3& R0, const Mat3& R1, double duration, double startTime) {
  if (!path || path->dim() != 3 || path->space() != TrajectorySpace::Task)
    throw std::invalid_argument(cat("pose_trajectory: 'path' must be a 3-D task-space trajectory, got ",
                                    path ? cat(path->dim(), "-D ", spaceName(path->space())) : std::string("none")));
  if (!isRotation(R0)) throw std::invalid_argument("pose_trajectory: 'from' must be a rotation matrix (orthonormal, det +1)");
  if (!isRotation(R1)) throw std::invalid_argument("pose_trajectory: 'to' must be a rotation matrix (orthonormal, det +1)");
  requirePositive("pose_trajectory", "duration", duration);
  if (!std::isfinite(startTime)) throw std::invalid_argument("pose_trajectory: 'start_time' must be finite");
  return std::make_shared<PoseTrajectory>(std::move(path), R0, R1, duration, startTime);
}

}  // namespace osclab
