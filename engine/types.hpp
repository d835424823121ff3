// Common types of the engine: Eigen aliases and the always-on invariant check.
// No engine header includes Simbody or Lua; Simbody stays inside engine/*.cpp.
#pragma once

#include <Eigen/Dense>
#include <sstream>
#include <stdexcept>
#include <string>

namespace osclab {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// Throws std::logic_error with file and line when an internal invariant fails.
/// Always on (also in release builds): it guards the engine, not user input.
#define OSCLAB_DEMAND(cond)                                                              \
  do {                                                                                   \
    if (!(cond))                                                                         \
      throw std::logic_error(std::string(__FILE__) + ":" + std::to_string(__LINE__) +    \
                             ": internal check failed: " #cond);                         \
  } while (false)

/// Formats its arguments with operator<< into one string: for error messages with numbers.
template <typename... Args>
std::string cat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}

}  // namespace osclab
