// Recording: channels, metrics from their definitions, CSV with units, whole-or-absent files.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "engine/recording.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

namespace {

/// e(t) = e0 exp(-t) along one axis of a set point x_d = target, tau = (t, 1), sampled at h.
Recording syntheticRun(double h, int rows, double overshootAmplitude) {
  Recording r;
  r.addChannel("t", "s", 1);
  r.addChannel("x_d", "m", 2);
  r.addChannel("e", "m", 2);
  r.addChannel("tau", "N m", 2);
  auto& t = r.channel("t").data;
  auto& xd = r.channel("x_d").data;
  auto& e = r.channel("e").data;
  auto& tau = r.channel("tau").data;
  for (int k = 0; k < rows; ++k) {
    const double tk = k * h;
    t.push_back(tk);
    xd.insert(xd.end(), {1.0, 2.0});
    // Actual position along x: 0 -> 1 (step of 1) with an overshoot bump past the target.
    const double y = 1 - std::exp(-tk) + overshootAmplitude * tk * std::exp(-tk);
    e.insert(e.end(), {1.0 - y, 0.0});
    tau.insert(tau.end(), {tk, 1.0});
  }
  return r;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

TEST_CASE("metrics follow their definitions", "[recording][metrics]") {
  const double h = 1e-3;
  const int rows = 10001;  // 10 s
  const Recording r = syntheticRun(h, rows, 0.0);
  const Metrics m = computeMetrics(r);
  // ||e|| = exp(-t): RMS^2 = mean exp(-2 t_k), max 1, final exp(-10).
  double sum = 0;
  for (int k = 0; k < rows; ++k) sum += std::exp(-2 * k * h);
  CHECK_THAT(m.rmsError, WithinAbs(std::sqrt(sum / rows), 1e-12));
  CHECK_THAT(m.maxError, WithinAbs(1.0, 1e-15));
  CHECK_THAT(m.finalError, WithinAbs(std::exp(-10.0), 1e-15));
  // 2 % settling: exp(-t) <= 0.02 from t = ln 50 = 3.912..., the next sample on the grid.
  CHECK_THAT(m.settlingTime, WithinAbs(std::ceil(std::log(50.0) / h) * h, 1e-12));
  CHECK_THAT(m.overshoot, WithinAbs(0.0, 1e-12));  // monotone approach
  // tau = (t, 1): peak |tau| = 10; effort = sum over held intervals (t_k^2 + 1) h.
  CHECK_THAT(m.peakTorque, WithinAbs(10.0, 1e-12));
  double effort = 0;
  for (int k = 0; k + 1 < rows; ++k) effort += (k * h * k * h + 1) * h;
  CHECK_THAT(m.torqueEffort, WithinAbs(effort, 1e-9));
}

TEST_CASE("overshoot is the largest travel past the target, in % of the step", "[recording][metrics]") {
  const double h = 1e-3;
  // y = 1 - exp(-t) + a t exp(-t) peaks at t = (a + 1)/a... past 1 by a exp(-(a+1)/a)/... : find
  // the peak numerically from the same samples the metric sees.
  const double a = 2.0;
  const Recording r = syntheticRun(h, 10001, a);
  double peak = 0;
  for (int k = 0; k < 10001; ++k) {
    const double t = k * h;
    peak = std::max(peak, 1 - std::exp(-t) + a * t * std::exp(-t) - 1);
  }
  // Continuous peak: d/dt [(a t - 1) e^-t] = 0 at t = 1 + 1/a: (a - 1 + 1 - 1)... = (a t* - 1) e^-t*.
  const double tStar = 1 + 1 / a;
  CHECK_THAT(peak, WithinAbs((a * tStar - 1) * std::exp(-tStar), 1e-6));
  CHECK_THAT(computeMetrics(r).overshoot, WithinAbs(100 * peak, 1e-10));
}

TEST_CASE("no error channel: error metrics are 0", "[recording][metrics]") {
  Recording r;
  r.addChannel("t", "s", 1);
  r.addChannel("tau", "N m", 1);
  r.channel("t").data = {0, 0.5, 1.0};
  r.channel("tau").data = {2, -3, 7};
  const Metrics m = computeMetrics(r);
  CHECK(m.rmsError == 0);
  CHECK(m.finalError == 0);
  CHECK(m.peakTorque == 7);
  CHECK_THAT(m.torqueEffort, WithinAbs(4 * 0.5 + 9 * 0.5, 1e-15));
}

TEST_CASE("CSV: a header with units, numbers that round-trip, written whole", "[recording][csv]") {
  Recording r;
  r.addChannel("t", "s", 1);
  r.addChannel("q", "rad", 2);
  r.addChannel("x", "m", 3);
  r.channel("x").units = {"m", "m", "rad"};
  r.channel("t").data = {0.0, 0.001};
  r.channel("q").data = {0.1, 1.0 / 3.0, -2.5e-17, 3.141592653589793};
  r.channel("x").data = {1, 2, 3, 4, 5, 6};
  REQUIRE(r.rows() == 2);
  CHECK_THAT(r.matrix("q"), test::WithinAbsMatrix((Mat(2, 2) << 0.1, 1.0 / 3.0, -2.5e-17, 3.141592653589793).finished(), 0));
  const std::string path = "osclab_test_recording_" + std::to_string(::getpid()) + ".csv";
  r.writeCsv(path);
  const std::string csv = slurp(path);
  std::remove(path.c_str());
  std::istringstream lines(csv);
  std::string header, row1, row2;
  std::getline(lines, header);
  std::getline(lines, row1);
  std::getline(lines, row2);
  CHECK(header == "t [s],q1 [rad],q2 [rad],x1 [m],x2 [m],x3 [rad]");
  double v[6];
  REQUIRE(std::sscanf(row1.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5]) == 6);
  CHECK(v[2] == 1.0 / 3.0);  // %.17g round-trips exactly
  REQUIRE(std::sscanf(row2.c_str(), "%lf,%lf,%lf", &v[0], &v[1], &v[2]) == 3);
  CHECK(v[0] == 0.001);
  CHECK(v[1] == -2.5e-17);
  CHECK(v[2] == 3.141592653589793);

  // Unwritable destination: an error naming the path, and no file or temporary left behind.
  CHECK_THROWS_WITH(r.writeCsv("/nonexistent_dir/out.csv"), Contains("/nonexistent_dir/out.csv"));
  CHECK_THROWS_WITH(r.channel("nope"), Contains("no channel 'nope'"));
}
