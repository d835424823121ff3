// What a run keeps for the report (report/animation.hpp), against the recording it came from
// and the two-link arm's closed-form kinematics.
#include <catch2/catch.hpp>

#include <cmath>

#include "engine/controller.hpp"
#include "engine/simulation.hpp"
#include "report/animation.hpp"

using namespace osclab;
using Catch::Matchers::WithinAbs;

namespace {

SimulationResult fallingArm(double duration) {
  SimulationOptions o;
  o.q0 = (Vec(2) << -0.4, 1.6).finished();
  o.duration = duration;
  o.controlRate = 1000;
  ZeroTorque none;
  const ArmDescription arm = twoLinkArm();
  return simulate(arm, none, arm, o);
}

}  // namespace

TEST_CASE("frames are at most 60 per simulated second, the first and the last row included", "[report]") {
  std::vector<double> t;
  for (int k = 0; k <= 4000; ++k) t.push_back(k * 1e-3);
  std::vector<bool> finite(t.size(), true);
  const std::vector<int> rows = report::frameRows(t, finite, 60);
  CHECK(rows.front() == 0);
  CHECK(rows.back() == 4000);
  CHECK(rows.size() <= 4 * 60 + 2);
  CHECK(rows.size() >= 4 * 60);
  for (std::size_t k = 1; k + 1 < rows.size(); ++k) CHECK(t[rows[k]] - t[rows[k - 1]] >= 1.0 / 60 - 1e-3);
  // A diverged run: rows whose q is not finite are left out, and the last finite one ends it.
  for (std::size_t k = 2500; k < t.size(); ++k) finite[k] = false;
  CHECK(report::frameRows(t, finite, 60).back() == 2499);
  // Slower than 60 Hz: every row.
  std::vector<double> slow{0, 0.1, 0.2, 0.3};
  CHECK(report::frameRows(slow, std::vector<bool>(4, true), 60).size() == 4);
}

TEST_CASE("a frame's joints are the arm's pose at the recorded q", "[report]") {
  const SimulationResult r = fallingArm(1.0);
  const report::Json a = report::animationOf(twoLinkArm(), r, "falls");
  REQUIRE(a["dim"] == 2);
  REQUIRE(a["points"] == 3);  // base, elbow, tip
  const auto& t = a["t"];
  const auto& joints = a["joints"];
  REQUIRE(joints.size() == t.size() * 6);
  REQUIRE(t.size() <= 62);
  const Channel& q = r.recording.channel("q");
  const Channel& time = r.recording.channel("t");
  for (std::size_t f = 0; f < t.size(); ++f) {
    std::size_t row = 0;
    while (row + 1 < static_cast<std::size_t>(r.recording.rows()) && std::abs(time.data[row] - t[f].get<double>()) > 5e-4) ++row;
    const double q1 = q.data[2 * row], q2 = q.data[2 * row + 1];
    const double expected[6] = {0, 0, std::cos(q1), std::sin(q1), std::cos(q1) + std::cos(q1 + q2), std::sin(q1) + std::sin(q1 + q2)};
    for (int i = 0; i < 6; ++i)
      CHECK_THAT(joints[6 * f + i].get<double>() / report::kPositionScale, WithinAbs(expected[i], 0.51 / report::kPositionScale));
  }
}

TEST_CASE("the plotted series keep each component's extremes", "[report]") {
  const SimulationResult r = fallingArm(2.0);
  const report::Json a = report::animationOf(twoLinkArm(), r, "falls");
  const Channel& qd = r.recording.channel("qd");
  bool found = false;
  for (const auto& s : a["series"]) {
    if (s["name"] != "qd") continue;
    found = true;
    for (int i = 0; i < 2; ++i) {
      double lo = INFINITY, hi = -INFINITY, plo = INFINITY, phi = -INFINITY;
      for (int k = 0; k < r.recording.rows(); ++k) lo = std::min(lo, qd.data[2 * k + i]), hi = std::max(hi, qd.data[2 * k + i]);
      const auto& v = s["components"][i]["v"];
      CHECK(v.size() <= 2 * static_cast<std::size_t>(report::kPlotBuckets));
      for (const auto& x : v) plo = std::min(plo, x.get<double>()), phi = std::max(phi, x.get<double>());
      // Four significant digits.
      CHECK_THAT(plo, WithinAbs(lo, 1e-3 * std::abs(lo)));
      CHECK_THAT(phi, WithinAbs(hi, 1e-3 * std::abs(hi)));
    }
  }
  CHECK(found);
}

TEST_CASE("a spatial arm's frames are 3-D, one point per joint position", "[report]") {
  SimulationOptions o;
  o.duration = 0.2;
  ZeroTorque none;
  const ArmDescription arm = spatialArm();
  o.q0 = arm.poses.at("ready");
  const SimulationResult r = simulate(arm, none, arm, o);
  const report::Json a = report::animationOf(arm, r, "spatial");
  CHECK(a["dim"] == 3);
  CHECK(a["joints"].size() == a["t"].size() * a["points"].get<std::size_t>() * 3);
}

TEST_CASE("a run keeps at most kMaxSimulationsPerRun simulations and counts the rest", "[report]") {
  const SimulationResult r = fallingArm(0.05);
  report::Capture c;
  for (std::size_t k = 0; k < report::kMaxSimulationsPerRun + 3; ++k) c.add(twoLinkArm(), r, "run");
  const report::Json j = c.take();
  CHECK(j["simulations"].size() == report::kMaxSimulationsPerRun);
  CHECK(j["omitted"] == 3);
}
