// report.html (see page.hpp): the page's HTML and its plots as SVG, around report.js and
// report.css (report/assets/, embedded at build time: report/CMakeLists.txt).
#include "report/page.hpp"

#include "engine/recording.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace fs = std::filesystem;

namespace osclab::report {

extern const char* const kReportScript;  // assets/report.js
extern const char* const kReportStyle;   // assets/report.css

namespace {

// Colours of runs, in order (matplotlib's tab10, which students know from notebooks). The
// script has the same list (report.js, COLOURS).
const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"};
const char* colour(std::size_t i) { return kColours[i % (sizeof kColours / sizeof *kColours)]; }

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

/// Round, evenly spaced tick values covering [lo, hi] (about `count` of them).
std::vector<double> ticks(double lo, double hi, int count) {
  std::vector<double> out;
  const double span = hi - lo;
  if (!(span > 0) || !std::isfinite(span)) return out;
  const double raw = span / count, mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) out.push_back(std::abs(v) < 1e-12 * step ? 0 : v);
  return out;
}

// The plots' geometry in viewBox units (the SVG scales to its box; 10 units per CSS pixel at
// the design width of 600 px, so whole numbers are precise enough).
constexpr int kPlotW = 6000, kPlotH = 1900, kLeft = 820, kRight = 5850, kTop = 260, kBottom = 1560;

struct Curve {
  const Json* t;
  const Json* v;
  std::size_t run;
};

/// Whether a plotted value can be drawn: finite and at most kLargestDrawn in size, so that the
/// axis span (hi - lo, at most 2 kLargestDrawn) and every coordinate stay finite whatever a
/// solution returned (1.7976931348623157e308 - -1.7976931348623157e308 overflows).
constexpr double kLargestDrawn = 1e300;
bool drawable(double v) { return std::isfinite(v) && std::abs(v) <= kLargestDrawn; }

/// The SVG path of one curve, in whole viewBox units, relative after the first point (the page's
/// largest part); a value that cannot be drawn breaks the line, which starts again after it.
template <class ToX, class ToY>
std::string curvePath(const Curve& c, ToX X, ToY Y) {
  std::ostringstream s;
  long px = 0, py = 0;
  bool drawing = false, moved = false, first = true;
  for (std::size_t k = 0; k < c.t->size() && k < c.v->size(); ++k) {
    const double t = numberOf((*c.t)[k]), v = numberOf((*c.v)[k]);
    if (!drawable(t) || !drawable(v)) {
      drawing = false;
      continue;
    }
    const long x = std::lround(X(t)), y = std::lround(Y(v));
    if (!drawing) {
      s << (first ? "" : " ") << "M" << x << " " << y;
      moved = true;
    } else {
      s << (moved ? "l" : " ") << x - px << (y - py < 0 ? "" : " ") << y - py;
      moved = false;
    }
    px = x, py = y;
    drawing = true, first = false;
  }
  return s.str();
}

/// One time-series panel: `curves` (one per run) of component `label`, the time axis [0, t1], a
/// cursor line the script moves, and a dashed red line where a run diverged. Values that cannot
/// be drawn (drawable) are left out, and the title says so.
std::string plotPanel(std::string label, const std::vector<Curve>& curves, double t1,
                      const std::vector<double>& divergedAt) {
  double lo = INFINITY, hi = -INFINITY;
  bool leftOut = false;
  for (const Curve& c : curves)
    for (const Json& v : *c.v) {
      const double x = numberOf(v);
      if (!drawable(x)) {
        leftOut = true;
        continue;
      }
      lo = std::min(lo, x), hi = std::max(hi, x);
    }
  if (leftOut) label += " (values not finite or beyond 1e300 not drawn)";
  if (!(lo <= hi)) lo = -1, hi = 1;
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) lo -= 1e-3 + std::abs(lo) * 0.1, hi += 1e-3 + std::abs(hi) * 0.1;
  const double pad = 0.06 * (hi - lo);
  lo -= pad, hi += pad;
  if (!(t1 > 0) || !drawable(t1)) t1 = 1;
  auto X = [&](double t) { return kLeft + (kRight - kLeft) * t / t1; };
  auto Y = [&](double v) { return kBottom - (kBottom - kTop) * (v - lo) / (hi - lo); };

  std::ostringstream s;
  s << "<svg class=\"plot\" viewBox=\"0 0 " << kPlotW << " " << kPlotH << "\" role=\"img\" aria-label=\""
    << escapeHtml(label) << "\" data-x0=\"" << kLeft << "\" data-x1=\"" << kRight << "\" data-t1=\"" << t1 << "\">";
  s << "<text class=\"title\" x=\"" << kLeft << "\" y=\"170\">" << escapeHtml(label) << "</text>";
  s << "<rect class=\"frame\" x=\"" << kLeft << "\" y=\"" << kTop << "\" width=\"" << kRight - kLeft << "\" height=\""
    << kBottom - kTop << "\"/>";
  for (double v : ticks(lo, hi, 4)) {
    const long y = std::lround(Y(v));
    s << "<line class=\"grid\" x1=\"" << kLeft << "\" x2=\"" << kRight << "\" y1=\"" << y << "\" y2=\"" << y << "\"/>"
      << "<text class=\"tick\" x=\"" << kLeft - 40 << "\" y=\"" << y + 35 << "\" text-anchor=\"end\">" << fmt("%.3g", v)
      << "</text>";
  }
  for (double t : ticks(0, t1, 6)) {
    const long x = std::lround(X(t));
    s << "<text class=\"tick\" x=\"" << x << "\" y=\"" << kBottom + 130 << "\" text-anchor=\"middle\">" << fmt("%g", t)
      << "</text>";
  }
  s << "<text class=\"tick\" x=\"" << kRight << "\" y=\"" << kBottom + 290 << "\" text-anchor=\"end\">t [s]</text>";
  for (double t : divergedAt) {
    const long x = std::lround(X(std::min(t, t1)));
    s << "<line class=\"diverged\" x1=\"" << x << "\" x2=\"" << x << "\" y1=\"" << kTop << "\" y2=\"" << kBottom << "\"/>";
  }
  for (const Curve& c : curves)
    s << "<path class=\"curve run-" << c.run << "\" stroke=\"" << colour(c.run) << "\" d=\"" << curvePath(c, X, Y) << "\"/>";
  s << "<line class=\"cursor\" x1=\"" << kLeft << "\" x2=\"" << kLeft << "\" y1=\"" << kTop << "\" y2=\"" << kBottom
    << "\"/></svg>";
  return s.str();
}

/// The panels of an experiment: for each series the first run has (e, qd, tau), one panel per
/// component with every run's curve.
std::string plotsOf(const Json& simulations, double duration) {
  if (simulations.empty() || !simulations[0].contains("series")) return "";
  std::vector<double> divergedAt;
  for (const Json& sim : simulations)
    if (sim.value("status", "") == "diverged") divergedAt.push_back(numberField(sim, "end", 0.0));
  static const std::map<std::string, std::string> kWhat = {
      {"e", "error e"}, {"qd", "joint speed qd"}, {"tau", "torque tau"}};
  std::ostringstream s;
  for (const Json& series : simulations[0]["series"]) {
    const std::string name = series.value("name", "");
    const std::size_t width = series["components"].size();
    for (std::size_t i = 0; i < width; ++i) {
      std::vector<Curve> curves;
      for (std::size_t r = 0; r < simulations.size(); ++r) {
        if (!simulations[r].contains("series")) continue;
        for (const Json& other : simulations[r]["series"])
          if (other.value("name", "") == name && other["components"].size() > i)
            curves.push_back(Curve{&other["components"][i]["t"], &other["components"][i]["v"], r});
      }
      const auto what = kWhat.find(name);
      std::string label = (what == kWhat.end() ? name : what->second) + (width > 1 ? "[" + std::to_string(i + 1) + "]" : "");
      if (!series.value("unit", "").empty()) label += " [" + series.value("unit", "") + "]";
      s << plotPanel(label, curves, duration, divergedAt);
    }
  }
  return s.str();
}

/// The 2-D view the animation shows: the bounding box of every joint, desired point and target
/// over all frames, padded. The script maps it onto the canvas with equal scales (report.js,
/// `transform`); tests compute pixels from it the same way.
std::vector<double> planarViewport(const Json& simulations, int dim) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  auto take = [&](const Json& flat, int stride) {
    for (std::size_t k = 0; k + stride - 1 < flat.size(); k += static_cast<std::size_t>(stride)) {
      const double x = numberOf(flat[k]) / kPositionScale;
      const double y = stride > 1 ? numberOf(flat[k + 1]) / kPositionScale : 0;
      if (!drawable(x) || !drawable(y)) continue;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  };
  for (const Json& sim : simulations) {
    if (sim.contains("joints")) take(sim["joints"], dim);
    if (sim.contains("desired")) take(sim["desired"], dim);
    if (sim.contains("target")) take(sim["target"], dim);
  }
  if (!(x0 <= x1)) return {-1, 1, -1, 1};
  if (dim == 1) {  // the rail: a strip around the mass's travel
    const double pad = std::max(0.1, 0.1 * (x1 - x0));
    x0 -= pad, x1 += pad;
    const double h = 0.2 * (x1 - x0);
    return {x0, x1, -h, h};
  }
  const double pad = std::max(0.05, 0.08 * std::max(x1 - x0, y1 - y0));
  return {x0 - pad, x1 + pad, y0 - pad, y1 + pad};
}

double durationOf(const Json& simulations) {
  double t = 0;
  for (const Json& sim : simulations) {
    t = std::max(t, numberField(sim, "end", 0.0));
    if (sim.contains("t") && sim["t"].is_array() && !sim["t"].empty()) {
      const double last = numberOf(sim["t"].back());
      if (drawable(last)) t = std::max(t, last);
    }
  }
  return t;
}

std::string experimentSection(const ExperimentView& e, std::size_t index, Json& scriptData) {
  std::ostringstream s;
  s << "<section class=\"experiment\" id=\"experiment-" << index << "\" data-index=\"" << index << "\">"
    << "<h2>" << escapeHtml(e.name) << "</h2>";
  if (!e.task.empty()) s << "<p class=\"task\">" << escapeHtml(e.task) << "</p>";
  if (!e.problem.empty()) s << "<pre class=\"problem\">" << escapeHtml(e.problem) << "</pre>";
  Json simulations = e.capture.is_object() ? e.capture.value("simulations", Json::array()) : Json::array();
  Json shown = Json::array();
  for (const Json& sim : simulations)
    if (sim.contains("joints") && !sim["joints"].empty()) shown.push_back(sim);
  if (shown.empty()) {
    if (e.problem.empty()) s << "<p class=\"none\">This experiment simulated nothing to animate.</p>";
    scriptData.push_back(Json{{"simulations", Json::array()}});
    s << "</section>";
    return s.str();
  }
  const int dim = shown[0].value("dim", 2);
  const double duration = durationOf(shown);
  s << "<div class=\"animation\"><canvas class=\"arm\" data-dim=\"" << dim << "\"";
  if (dim <= 2) {
    const std::vector<double> v = planarViewport(shown, dim);
    s << " data-viewport=\"" << v[0] << " " << v[1] << " " << v[2] << " " << v[3] << "\"";
  }
  s << " aria-label=\"animation of the arm\"></canvas>"
    << "<div class=\"controls\"><button type=\"button\" class=\"play\">&#9654; play</button>"
    << "<input type=\"range\" class=\"time\" min=\"0\" max=\"" << duration << "\" step=\"any\" value=\"0\" aria-label=\"time\">"
    << "<output class=\"clock\">t = 0.000 s</output>"
    << "<label>speed <select class=\"speed\">";
  for (const char* v : {"0.1", "0.25", "0.5", "1", "2"})
    s << "<option value=\"" << v << "\"" << (std::string(v) == "1" ? " selected" : "") << ">" << v << "x</option>";
  s << "</select></label>";
  if (dim == 3)
    s << "<label>turn <input type=\"range\" class=\"azimuth\" min=\"-180\" max=\"180\" value=\"35\"></label>"
      << "<label>tilt <input type=\"range\" class=\"elevation\" min=\"-10\" max=\"89\" value=\"25\"></label>";
  s << "</div><ul class=\"legend\">";
  for (std::size_t r = 0; r < shown.size(); ++r) {
    const Json& sim = shown[r];
    s << "<li><label><input type=\"checkbox\" checked data-run=\"" << r << "\"><span class=\"swatch\" style=\"background:"
      << colour(r) << "\"></span>" << escapeHtml(sim.value("label", "run")) << "</label>";
    if (sim.value("status", "") == "diverged")
      s << " <span class=\"diverged\">diverged at t = " << fmt("%.3f", numberField(sim, "end", 0.0)) << " s: "
        << escapeHtml(sim.value("reason", "")) << "</span>";
    s << "</li>";
  }
  s << "</ul>";
  if (const std::size_t omitted = e.capture.value("omitted", std::size_t(0)))
    s << "<p class=\"note\">" << omitted << " more simulation" << (omitted > 1 ? "s" : "")
      << " of this experiment not shown (the page keeps at most " << kMaxSimulationsPerRun << ")</p>";
  s << "</div><div class=\"plots\">" << plotsOf(shown, duration) << "</div></section>";
  // The script's copy: frames only (the plots are drawn already).
  for (Json& sim : shown) sim.erase("series");
  scriptData.push_back(Json{{"simulations", shown}, {"duration", duration}});
  return s.str();
}

std::string verdictClass(const std::string& v) {
  return v == "PASS" ? "pass" : v == "PART" ? "part" : v == "FAIL" ? "fail" : "not-graded";
}

}  // namespace

std::string escapeHtml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string scriptSafeJson(const Json& json) {
  // Invalid UTF-8 in a label or a printed line is replaced, not an exception.
  const std::string text = json.dump(-1, ' ', false, Json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (c == '<') out += "\\u003c";
    else if (c == '>') out += "\\u003e";
    else if (c == '&') out += "\\u0026";
    else out += c;
  }
  return out;
}

std::string percentEncode(const std::string& path) {
  std::string out;
  for (unsigned char c : path) {
    if (std::isalnum(c) || std::string("/._-~").find(static_cast<char>(c)) != std::string::npos) {
      out += static_cast<char>(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

std::string relativeHref(const std::string& path, const std::string& fromFolder) {
  std::error_code ec;
  const fs::path target = fs::weakly_canonical(fs::absolute(path, ec), ec);
  const fs::path base = fs::weakly_canonical(fs::absolute(fromFolder.empty() ? "." : fromFolder, ec), ec);
  const std::string rel = target.lexically_relative(base).generic_string();
  return percentEncode(rel.empty() ? target.generic_string() : rel);
}

std::string renderHtml(const ReportPage& p) {
  std::ostringstream s;
  s << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
    // No network, ever: the policy refuses anything not inline (a test checks no request leaves).
    << "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; "
       "style-src 'unsafe-inline'; img-src data:\">"
    << "<title>" << escapeHtml(p.title) << "</title><style>" << kReportStyle << "</style></head><body>\n";
  s << "<header><h1>" << escapeHtml(p.title) << "</h1><dl>";
  if (!p.handoutHref.empty())
    s << "<dt>handout</dt><dd><a href=\"" << escapeHtml(p.handoutHref) << "\">" << escapeHtml(p.handoutName) << "</a></dd>";
  s << "<dt>solution</dt><dd><code class=\"solution\">" << escapeHtml(p.solution) << "</code> " << escapeHtml(p.solutionNote)
    << "</dd>";
  if (!p.score.empty()) s << "<dt>score</dt><dd class=\"score\">" << escapeHtml(p.score) << "</dd>";
  s << "</dl>";
  if (!p.functions.empty()) {
    s << "<ul class=\"functions\">";
    for (const std::string& f : p.functions) s << "<li><code>" << escapeHtml(f) << "</code></li>";
    s << "</ul>";
  }
  s << "</header>\n<nav><a href=\"#experiments\">experiments</a> <a href=\"#checks\">checks</a>";
  for (std::size_t i = 0; i < p.experiments.size(); ++i)
    s << " <a href=\"#experiment-" << i << "\">" << escapeHtml(p.experiments[i].name) << "</a>";
  s << "</nav>\n";

  if (!p.table.empty()) {
    s << "<section id=\"experiments\"><h2>Experiments</h2><div class=\"scroll\"><table><thead><tr>";
    for (const std::string& h : p.table[0]) s << "<th>" << escapeHtml(h) << "</th>";
    s << "</tr></thead><tbody>";
    for (std::size_t r = 1; r < p.table.size(); ++r) {
      const std::string status = p.table[r].empty() ? "" : p.table[r].back();
      s << "<tr class=\"status-" << escapeHtml(status) << "\">";
      for (std::size_t c = 0; c < p.table[r].size(); ++c) {
        if (c == 0)
          s << "<td><a href=\"#experiment-" << r - 1 << "\">" << escapeHtml(p.table[r][c]) << "</a></td>";
        else
          s << "<td>" << escapeHtml(p.table[r][c]) << "</td>";
      }
      s << "</tr>";
    }
    s << "</tbody></table></div>";
    for (const std::string& n : p.notes) s << "<pre class=\"note\">" << escapeHtml(n) << "</pre>";
    if (!p.summary.empty()) {
      s << "<pre class=\"summary\">";
      for (const std::string& line : p.summary) s << escapeHtml(line) << "\n";
      s << "</pre>";
    }
    s << "</section>\n";
  }
  s << "<section id=\"checks\"><h2>Checks</h2><ul class=\"checks\">";
  if (p.checks.empty()) s << "<li>(none visible)</li>";
  for (const CheckLine& c : p.checks) {
    s << "<li class=\"" << verdictClass(c.verdict) << "\"><span class=\"verdict\">" << escapeHtml(c.verdict)
      << "</span> <span class=\"points\">" << escapeHtml(c.points) << "</span> " << escapeHtml(c.name);
    if (!c.detail.empty()) s << "<pre>" << escapeHtml(c.detail) << "</pre>";
    s << "</li>";
  }
  s << "</ul>";
  if (!p.score.empty()) s << "<p class=\"score\">" << escapeHtml(p.score) << "</p>";
  s << "</section>\n";

  Json data = Json::array();
  for (std::size_t i = 0; i < p.experiments.size(); ++i) s << experimentSection(p.experiments[i], i, data) << "\n";
  if (!p.files.empty()) {
    s << "<section id=\"files\"><h2>Files</h2><ul>";
    for (const std::string& f : p.files) s << "<li><a href=\"" << escapeHtml(percentEncode(f)) << "\">" << escapeHtml(f) << "</a></li>";
    s << "</ul></section>\n";
  }
  s << "<script type=\"application/json\" id=\"osclab-runs\">" << scriptSafeJson(Json{{"experiments", data}})
    << "</script>\n<script>" << kReportScript << "</script>\n</body></html>\n";
  return s.str();
}

std::string writeReport(const std::string& folder, const ReportPage& page) {
  const std::string path = (fs::path(folder.empty() ? "." : folder) / "report.html").string();
  writeFileAtomically(path, renderHtml(page));
  return path;
}

}  // namespace osclab::report
