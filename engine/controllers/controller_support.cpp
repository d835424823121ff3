#include "engine/controllers/controller_support.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace osclab::detail {
namespace {
// Below this ratio of singular values (or eigenvalues) the plain inverse is not trusted: its
// entries would exceed 1e10 times the data, which is no control law.
constexpr double kSingularRatio = 1e-10;
}  // namespace

void checkGain(const std::string& controller, const std::string& gain, const Vec& values,
               bool allowEmpty) {
  if (values.size() == 0 && !allowEmpty)
    throw std::invalid_argument(cat(controller, ": '", gain, "' must have at least 1 value, got 0"));
  for (int i = 0; i < values.size(); ++i)
    if (!(std::isfinite(values[i]) && values[i] >= 0))
      throw std::invalid_argument(cat(controller, ": '", gain, "' must be finite and >= 0, got ",
                                      values[i], " at index ", i + 1));
}

void checkScalarGain(const std::string& controller, const std::string& gain, double value,
                     bool strictlyPositive) {
  const bool ok = std::isfinite(value) && (strictlyPositive ? value > 0 : value >= 0);
  if (!ok)
    throw std::invalid_argument(cat(controller, ": '", gain, "' must be finite and ",
                                    strictlyPositive ? "> 0" : ">= 0", ", got ", value));
}

void checkSingularityHandling(const std::string& controller, const SingularityHandling& h) {
  using M = SingularityHandling::Method;
  if (h.method == M::DampedLeastSquares) {
    checkScalarGain(controller, "singularity.maxDamping", h.maxDamping, true);
    checkScalarGain(controller, "singularity.threshold", h.threshold, true);
  } else if (h.method == M::Truncation) {
    checkScalarGain(controller, "singularity.eigenvalueFloor", h.eigenvalueFloor, true);
  } else if (h.method == M::ConditionClamp) {
    if (!(std::isfinite(h.maxCondition) && h.maxCondition >= 1))
      throw std::invalid_argument(cat(controller, ": 'singularity.max_condition' must be finite and >= 1, got ",
                                      h.maxCondition));
  } else if (h.method != M::None) {
    throw std::invalid_argument(cat(controller, ": unknown singularity method ", static_cast<int>(h.method)));
  }
}

Vec expandGain(const std::string& controller, const std::string& gain, const Vec& values, int size,
               const std::string& sizeName) {
  if (values.size() == 1) return Vec::Constant(size, values[0]);
  if (values.size() == size) return values;
  throw std::invalid_argument(cat(controller, ": '", gain, "' has ", values.size(),
                                  " values, expected 1 or ", size, " (", sizeName, ")"));
}

namespace {
Vec orZero(const Vec& v, int size, const std::string& controller, const char* what) {
  if (v.size() == 0) return Vec::Zero(size);
  if (v.size() != size)
    throw std::invalid_argument(
        cat(controller, ": desired ", what, " has ", v.size(), " values, expected ", size));
  return v;
}
}  // namespace

JointTarget jointTarget(const std::string& controller, const Desired& d, int n) {
  if (d.q.size() == 0)
    throw std::invalid_argument(cat(controller, ": needs a joint-space trajectory (desired q), ",
                                    d.x.size() ? "got a task-space one" : "got none"));
  return {orZero(d.q, n, controller, "q"), orZero(d.qd, n, controller, "qd"),
          orZero(d.qdd, n, controller, "qdd")};
}

TaskTarget taskTarget(const std::string& controller, const Desired& d, int m) {
  if (d.x.size() == 0)
    throw std::invalid_argument(cat(controller, ": needs a task-space trajectory (desired x), ",
                                    d.q.size() ? "got a joint-space one" : "got none"));
  return {orZero(d.x, m, controller, "x"), orZero(d.xd, m, controller, "xd"),
          orZero(d.xdd, m, controller, "xdd")};
}

Vec taskError(const Model& model, const Vec& xDesired, OrientationError kind) {
  const Vec x = model.taskPosition();
  if (x.size() != 6) return xDesired - x;  // Planar, Position, spring-mass-damper
  Vec e(6);
  e.head<3>() = xDesired.head<3>() - x.head<3>();
  const Vec3 rv = xDesired.tail<3>();
  const double angle = rv.norm();
  const Mat3 Rd = angle > 0 ? Eigen::AngleAxisd(angle, rv / angle).toRotationMatrix()
                            : Mat3(Mat3::Identity());
  e.tail<3>() = orientationError(kind, Rd, model.endEffectorOrientation());
  return e;
}

double dampingSquared(double w, const SingularityHandling& h) {
  if (w >= h.threshold) return 0.0;
  const double r = w / h.threshold;
  return h.maxDamping * h.maxDamping * (1 - r * r);
}

RobustInverse invertJacobian(const Mat& J, const SingularityHandling& h) {
  using M = SingularityHandling::Method;
  RobustInverse out;
  const int m = static_cast<int>(J.rows()), n = static_cast<int>(J.cols());
  if (h.method == M::DampedLeastSquares) {
    const Eigen::JacobiSVD<Mat> svd(J);
    const Vec& s = svd.singularValues();
    // w = sqrt(det(J J^T)) = product of the singular values (zero when m > n: J J^T has rank n).
    const double w = m > n ? 0.0 : s.prod();
    const double lambda2 = dampingSquared(w, h);
    out.inverse = J.transpose() * (J * J.transpose() + lambda2 * Mat::Identity(m, m)).ldlt().solve(Mat::Identity(m, m));
    out.singular = w < h.threshold;
    out.detail = cat("manipulability w = ", w, " < ", h.threshold,
                     ": damped least squares, lambda = ", std::sqrt(lambda2));
    return out;
  }
  const Eigen::JacobiSVD<Mat> svd(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Vec& s = svd.singularValues();  // descending, min(m, n) of them
  const int k = static_cast<int>(s.size());
  const double smax = k ? s[0] : 0.0, smin = k ? s[k - 1] : 0.0;
  Vec sInv = Vec::Zero(k);
  if (h.method == M::Truncation) {
    int dropped = 0;
    for (int i = 0; i < k; ++i) {
      if (s[i] * s[i] >= h.eigenvalueFloor) sInv[i] = 1.0 / s[i];
      else ++dropped;
    }
    out.singular = dropped > 0 || m > n;
    out.detail = cat("sigma_min = ", smin, ": ", dropped, " direction(s) with sigma^2 < ",
                     h.eigenvalueFloor, " truncated");
  } else if (h.method == M::ConditionClamp) {
    const double floor = smax / h.maxCondition;
    int raised = 0;
    for (int i = 0; i < k; ++i) {
      if (s[i] < floor) ++raised;
      sInv[i] = floor > 0 ? 1.0 / std::max(s[i], floor) : 0.0;
    }
    out.singular = raised > 0 || m > n;
    out.detail = cat("condition number of J = ", smin > 0 ? smax / smin : INFINITY, " > ", h.maxCondition, ": ",
                     raised, " singular value(s) raised to sigma_max / ", h.maxCondition);
  } else {
    out.singular = !(smin > kSingularRatio * smax) || m > n;
    if (out.singular) {
      out.inverse = Mat::Zero(n, m);
      out.detail = cat("J is singular (sigma_min = ", smin, ", sigma_max = ", smax,
                       "): no inverse, the J^-1 terms are zero");
      return out;
    }
    sInv = s.cwiseInverse();
  }
  out.inverse = svd.matrixV() * sInv.asDiagonal() * svd.matrixU().transpose();
  return out;
}

RobustTaskInertia invertTaskInertia(const Mat& A, double w, const SingularityHandling& h) {
  using M = SingularityHandling::Method;
  RobustTaskInertia out;
  const int m = static_cast<int>(A.rows());
  const Eigen::SelfAdjointEigenSolver<Mat> eig(A);
  const Vec& e = eig.eigenvalues();  // ascending
  const Mat& V = eig.eigenvectors();
  const double emax = e[m - 1], emin = e[0];
  auto truncatedInverse = [&](double floor) {
    Vec inv = Vec::Zero(m);
    int dropped = 0;
    for (int i = 0; i < m; ++i) {
      if (e[i] > floor) inv[i] = 1.0 / e[i];
      else ++dropped;
    }
    return std::make_pair(Mat(V * inv.asDiagonal() * V.transpose()), dropped);
  };
  out.projector = truncatedInverse(kSingularRatio * emax).first;
  if (h.method == M::DampedLeastSquares) {
    const double lambda2 = dampingSquared(w, h);
    out.Lambda = (A + lambda2 * Mat::Identity(m, m)).ldlt().solve(Mat::Identity(m, m));
    out.singular = w < h.threshold;
    out.detail = cat("manipulability w = ", w, " < ", h.threshold,
                     ": damped task inertia, lambda = ", std::sqrt(lambda2));
  } else if (h.method == M::Truncation) {
    const auto [Lambda, dropped] = truncatedInverse(std::max(h.eigenvalueFloor, kSingularRatio * emax));
    out.Lambda = Lambda;
    out.singular = dropped > 0;
    out.detail = cat("smallest eigenvalue of J M^-1 J^T = ", emin, ": ", dropped,
                     " direction(s) below ", h.eigenvalueFloor, " truncated");
  } else if (h.method == M::ConditionClamp) {
    const double floor = emax / h.maxCondition;
    Vec inv(m);
    int raised = 0;
    for (int i = 0; i < m; ++i) {
      if (e[i] < floor) ++raised;
      inv[i] = floor > 0 ? 1.0 / std::max(e[i], floor) : 0.0;
    }
    out.Lambda = V * inv.asDiagonal() * V.transpose();
    out.singular = raised > 0;
    out.detail = cat("condition number of J M^-1 J^T = ", emin > 0 ? emax / emin : INFINITY, " > ", h.maxCondition,
                     ": ", raised, " eigenvalue(s) raised to e_max / ", h.maxCondition);
  } else {
    out.singular = !(emin > kSingularRatio * emax);
    if (out.singular) {
      out.Lambda = Mat::Zero(m, m);
      out.detail = cat("Lambda is undefined (eigenvalues of J M^-1 J^T ", emin, " .. ", emax,
                       "): no task force");
    } else {
      out.Lambda = out.projector;
    }
  }
  return out;
}

}  // namespace osclab::detail
