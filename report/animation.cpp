// The report's copy of a run (see animation.hpp). Runs in the experiment's worker: it reads the
// recording and sets a Model (of the plant) to recorded joint angles for the joint positions.
#include "report/animation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "engine/model.hpp"

namespace osclab::report {

namespace {

/// A position in whole 1/kPositionScale m, within +-kLargestQuantized (JavaScript's numbers hold
/// such integers exactly; llround of a larger value is undefined). A solution's torques decide
/// the positions, so any finite number must give a finite one.
long long quantized(double metres) {
  const double units = metres * kPositionScale;
  if (!std::isfinite(units)) return 0;  // not shown: frames are rows whose q is finite
  return std::llround(std::clamp(units, -kLargestQuantized, kLargestQuantized));
}

/// Four significant digits: what a plot line needs, and a short number in the JSON. Finite in,
/// finite out, whatever a solution returned: printed with "%.3e" and read back (rounding
/// 1.7976931348623157e308 up to 1.798e308 would overflow, so the value itself is kept then;
/// a subnormal such as 5e-324 reads back as itself, where dividing by a power of ten that
/// underflows to 0 would give NaN). Non-finite values stay as they are (JSON null, left out).
double rounded(double v) {
  if (v == 0 || !std::isfinite(v)) return v;
  char text[32];
  std::snprintf(text, sizeof text, "%.3e", v);
  const double r = std::strtod(text, nullptr);
  return std::isfinite(r) ? r : v;
}

/// Component `i` of channel `c` at `row`.
double at(const Channel& c, int row, int i) { return c.data[static_cast<std::size_t>(row) * c.width + i]; }

bool rowFinite(const Channel& c, int row) {
  for (int i = 0; i < c.width; ++i)
    if (!std::isfinite(at(c, row, i))) return false;
  return true;
}

/// The samples of each component of `c` that keep its shape at kPlotBuckets stretches: in each
/// stretch, its smallest and largest finite value, in the order they occurred.
Json seriesOf(const Channel& c, const Channel& t, int rows) {
  Json components = Json::array();
  for (int i = 0; i < c.width; ++i) {
    Json ts = Json::array(), vs = Json::array();
    for (int b = 0; b < kPlotBuckets; ++b) {
      const int r0 = static_cast<int>(static_cast<long long>(rows) * b / kPlotBuckets);
      const int r1 = static_cast<int>(static_cast<long long>(rows) * (b + 1) / kPlotBuckets);
      int lo = -1, hi = -1;
      for (int r = r0; r < r1; ++r) {
        const double v = at(c, r, i);
        if (!std::isfinite(v)) continue;
        if (lo < 0 || v < at(c, lo, i)) lo = r;
        if (hi < 0 || v > at(c, hi, i)) hi = r;
      }
      if (lo < 0) continue;
      for (int r : {std::min(lo, hi), std::max(lo, hi)}) {
        ts.push_back(rounded(at(t, r, 0)));
        vs.push_back(rounded(at(c, r, i)));
        if (lo == hi) break;
      }
    }
    components.push_back(Json{{"t", ts}, {"v", vs}});
  }
  std::string unit = c.unit;
  return Json{{"name", c.name}, {"unit", unit}, {"components", components}};
}

}  // namespace

double numberOf(const Json& j) { return j.is_number() ? j.get<double>() : std::nan(""); }

double numberField(const Json& j, const char* key, double fallback) {
  if (!j.is_object()) return fallback;
  const auto it = j.find(key);
  const double v = it == j.end() ? fallback : numberOf(*it);
  return std::isfinite(v) ? v : fallback;
}

std::vector<int> frameRows(const std::vector<double>& t, const std::vector<bool>& finite, double fps) {
  std::vector<int> rows;
  int last = -1;
  for (int r = 0; r < static_cast<int>(t.size()); ++r)
    if (finite[static_cast<std::size_t>(r)]) last = r;
  double next = -std::numeric_limits<double>::infinity();
  for (int r = 0; r <= last; ++r) {
    if (!finite[static_cast<std::size_t>(r)] || t[static_cast<std::size_t>(r)] < next) continue;
    rows.push_back(r);
    // The next frame's time on the grid k / fps, so frames do not drift with the sample times.
    next = (std::floor(t[static_cast<std::size_t>(r)] * fps + 1e-9) + 1) / fps - 1e-9;
  }
  if (last >= 0 && (rows.empty() || rows.back() != last)) rows.push_back(last);
  return rows;
}

Json animationOf(const SystemDescription& plant, const SimulationResult& result, const std::string& label) {
  const Recording& rec = result.recording;
  Json a{{"label", label},
         {"status", result.status == RunStatus::Completed ? "completed" : "diverged"},
         {"reason", result.reason},
         {"end", result.endTime}};
  if (!rec.has("t") || !rec.has("q") || rec.rows() == 0) return a;
  const Channel& t = rec.channel("t");
  const Channel& q = rec.channel("q");
  const int rows = rec.rows();
  std::vector<double> times(static_cast<std::size_t>(rows));
  std::vector<bool> finite(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) {
    times[static_cast<std::size_t>(r)] = at(t, r, 0);
    finite[static_cast<std::size_t>(r)] = std::isfinite(at(t, r, 0)) && rowFinite(q, r);
  }
  const std::vector<int> frames = frameRows(times, finite, kFramesPerSecond);

  const auto* arm = std::get_if<ArmDescription>(&plant);
  const int dim = arm ? (arm->task == TaskSpace::Planar ? 2 : 3) : 1;
  Json ft = Json::array(), joints = Json::array();
  int points = 0;
  if (arm) {
    Model model(plant);
    const Vec zero = Vec::Zero(model.dof());
    for (int r : frames) {
      model.setState(Eigen::Map<const Vec>(q.data.data() + static_cast<std::size_t>(r) * q.width, q.width), zero);
      std::vector<Vec3> p = model.jointPositions();
      // The base is the ground origin; a first joint above it (the Panda's at 0.333 m) stands on
      // the base's column, drawn as the first link, as the PNGs draw it (lua_bindings/wrap_plot.cpp).
      if (dim == 3 && p.front().norm() > 1e-9) p.insert(p.begin(), Vec3::Zero());
      points = static_cast<int>(p.size());
      for (const Vec3& v : p)
        for (int i = 0; i < dim; ++i) joints.push_back(quantized(v(i)));
      ft.push_back(rounded(at(t, r, 0)));
    }
  } else {
    // The spring-mass-damper: the mass's position x = q along the rail.
    points = 1;
    for (int r : frames) {
      joints.push_back(quantized(at(q, r, 0)));
      ft.push_back(rounded(at(t, r, 0)));
    }
  }
  a["kind"] = arm ? "arm" : "slider";
  a["dim"] = dim;
  a["points"] = points;
  a["t"] = ft;
  a["joints"] = joints;

  // The desired path (planar x_d, spatial position rows), or the target when it stands still.
  if (rec.has("x_d") && rec.channel("x_d").width >= dim) {
    const Channel& xd = rec.channel("x_d");
    Json desired = Json::array();
    bool moves = false;
    for (int r : frames) {
      for (int i = 0; i < dim; ++i) {
        const double v = at(xd, r, i);
        desired.push_back(std::isfinite(v) ? quantized(v) : 0);
        moves = moves || std::abs(v - at(xd, frames.front(), i)) > 0.5 / kPositionScale;
      }
    }
    if (moves) {
      a["desired"] = desired;
    } else if (!frames.empty()) {
      Json target = Json::array();
      for (int i = 0; i < dim; ++i) target.push_back(desired[static_cast<std::size_t>(i)]);
      a["target"] = target;
    }
  }
  Json series = Json::array();
  for (const char* name : {"e", "qd", "tau"})
    if (rec.has(name)) series.push_back(seriesOf(rec.channel(name), t, rows));
  a["series"] = series;
  return a;
}

void Capture::add(const SystemDescription& plant, const SimulationResult& result, const std::string& label) {
  if (simulations_.size() >= kMaxSimulationsPerRun) {
    ++omitted_;
    return;
  }
  Json a = animationOf(plant, result, label);
  const std::size_t size = a.dump().size();
  if (bytes_ + size > kCaptureBudgetBytes) {
    ++omitted_;
    return;
  }
  bytes_ += size;
  simulations_.push_back(std::move(a));
}

Json Capture::take() {
  Json j{{"simulations", std::move(simulations_)}, {"omitted", omitted_}};
  simulations_ = Json::array();
  bytes_ = omitted_ = 0;
  return j;
}

std::vector<ViewRun> viewRunsOf(const std::string& experiment, const Json& capture) {
  std::vector<ViewRun> runs;
  if (!capture.is_object() || !capture.contains("simulations")) return runs;
  for (const Json& sim : capture["simulations"]) {
    if (!sim.contains("joints") || !sim.contains("t")) continue;
    ViewRun v;
    v.title = experiment + ": " + sim.value("label", "run");
    v.dim = sim.value("dim", 2);
    const std::size_t points = sim.value("points", std::size_t(0)), dim = static_cast<std::size_t>(v.dim);
    const Json& joints = sim["joints"];
    auto pointAt = [&](const Json& flat, std::size_t at) {
      Vec3 p = Vec3::Zero();
      for (std::size_t d = 0; d < dim && d < 3; ++d) p(static_cast<int>(d)) = numberOf(flat[at + d]) / kPositionScale;
      return p;
    };
    for (std::size_t f = 0; f < sim["t"].size() && (f + 1) * points * dim <= joints.size(); ++f) {
      v.t.push_back(numberOf(sim["t"][f]));
      std::vector<Vec3> frame;
      for (std::size_t i = 0; i < points; ++i) frame.push_back(pointAt(joints, (f * points + i) * dim));
      v.joints.push_back(frame);
      if (sim.contains("desired") && (f + 1) * dim <= sim["desired"].size()) v.desired.push_back(pointAt(sim["desired"], f * dim));
    }
    if (sim.contains("target") && sim["target"].size() >= dim) v.targets.push_back(pointAt(sim["target"], 0));
    if (sim.value("status", "") == "diverged") v.diverged = sim.value("reason", "diverged");
    if (!v.t.empty()) runs.push_back(std::move(v));
  }
  return runs;
}

}  // namespace osclab::report
