// What the lab report (report.html) keeps of a simulated run: the arm's joint positions at most
// kFramesPerSecond times per simulated second, the desired path, and the time series it plots
// (task error e, joint speeds qd, applied torques tau) reduced to the minimum and maximum of each
// of kPlotBuckets stretches of time, so that a spike survives the decimation. Plain data (JSON),
// made in the worker that ran the simulation and read by report/page.cpp in the main process.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/arm.hpp"
#include "engine/simulation.hpp"
#include "engine/view.hpp"

namespace osclab::report {

using Json = nlohmann::json;

constexpr double kFramesPerSecond = 60;      // the bound: a screen needs no more
constexpr int kPlotBuckets = 100;            // min and max of each: 200 points per curve
constexpr double kPositionScale = 1e4;       // positions travel as whole 0.1 mm
constexpr double kLargestQuantized = 9007199254740992.0;  // 2^53: the largest whole 0.1 mm kept
/// One experiment run keeps at most this many simulations and bytes of them; the rest is
/// counted ("omitted") and named on the page, never an error.
constexpr std::size_t kMaxSimulationsPerRun = 16;
constexpr std::size_t kCaptureBudgetBytes = std::size_t(3) << 19;  // 1.5 MiB

/// A number of a capture (animationOf's JSON) as a double: NaN for anything that is not a
/// number (a non-finite value travels as null). Readers of a capture use this, never get<double>(),
/// so no value a solution produced can make reading it throw.
double numberOf(const Json& j);

/// Field `key` of object `j` as a number, or `fallback` when it is missing or not a finite number.
double numberField(const Json& j, const char* key, double fallback);

/// The rows shown as animation frames: the first, then the first row at or after each
/// multiple of 1/fps, and the last row whose q is finite (a diverged run's end).
std::vector<int> frameRows(const std::vector<double>& t, const std::vector<bool>& finite, double fps);

/// One simulation as the page shows it:
///   label, status ("completed"/"diverged"), reason, end (last time reached [s]),
///   kind ("arm" or "slider"), dim (2: planar, 3: spatial, 1: the spring-mass-damper),
///   points (joint positions per frame: base first, end effector last),
///   t (frame times [s]), joints (frame-major, points * dim whole multiples of 1/kPositionScale m),
///   desired (per frame, dim values, when the run has x_d and it moves), target (x_d when constant),
///   series [{name, unit, components: [{t: [...], v: [...]}]}] for e, qd, tau.
Json animationOf(const SystemDescription& plant, const SimulationResult& result, const std::string& label);

/// The simulations of Capture::take() `capture` as runs for the live view (engine/view.hpp),
/// titled "experiment: label".
std::vector<ViewRun> viewRunsOf(const std::string& experiment, const Json& capture);

/// The simulations of one experiment run, within kMaxSimulationsPerRun and kCaptureBudgetBytes.
class Capture {
 public:
  void add(const SystemDescription& plant, const SimulationResult& result, const std::string& label);
  /// {"simulations": [...], "omitted": n}
  Json take();

 private:
  Json simulations_ = Json::array();
  std::size_t bytes_ = 0, omitted_ = 0;
};

}  // namespace osclab::report
