// The one matrix matcher of the test suite: element-wise |a - b| <= tol, with the worst entry and
// both matrices in the failure message.
#pragma once

#include <catch2/catch.hpp>
#include <Eigen/Dense>
#include <sstream>

namespace osclab::test {

class MatrixWithinAbs : public Catch::MatcherBase<Eigen::MatrixXd> {
 public:
  MatrixWithinAbs(Eigen::MatrixXd expected, double tolerance)
      : expected_(std::move(expected)), tolerance_(tolerance) {}

  bool match(const Eigen::MatrixXd& actual) const override {
    if (actual.rows() != expected_.rows() || actual.cols() != expected_.cols()) return false;
    if (!actual.allFinite()) return false;
    return (actual - expected_).cwiseAbs().maxCoeff() <= tolerance_;
  }

  std::string describe() const override {
    std::ostringstream os;
    os << "is within " << tolerance_ << " of\n" << expected_;
    return os.str();
  }

 private:
  Eigen::MatrixXd expected_;
  double tolerance_;
};

/// CHECK_THAT(Mat(actual), WithinAbsMatrix(expected, 1e-12)); works for vectors too.
inline MatrixWithinAbs WithinAbsMatrix(const Eigen::MatrixXd& expected, double tolerance) {
  return MatrixWithinAbs(expected, tolerance);
}

}  // namespace osclab::test
