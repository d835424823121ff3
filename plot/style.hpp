// Internal to plot/: the palette, line styles and input checks the plot kinds share.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "plot/gnuplot.hpp"
#include "plot/plot.hpp"

namespace osclab::plot::detail {

// Okabe-Ito: distinguishable with the common colour-vision deficiencies, and in print.
inline const char* const kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                "#E69F00", "#56B4E9", "#000000", "#999933"};
constexpr int kPaletteSize = sizeof kPalette / sizeof kPalette[0];
// gnuplot dash patterns: solid, dashed, dotted, dash-dot, ...
inline const char* const kDashes[] = {"solid", "(10,6)", "(3,5)", "(12,5,3,5)", "(20,8)", "(6,3,2,3,2,3)"};
constexpr int kDashCount = sizeof kDashes / sizeof kDashes[0];

inline unsigned hexColour(const char* hex) { return static_cast<unsigned>(std::strtoul(hex + 1, nullptr, 16)); }

/// `colour` mixed with white: strength 1 is the colour itself, 0 is white.
inline unsigned faded(unsigned colour, double strength) {
  unsigned out = 0;
  for (int shift = 16; shift >= 0; shift -= 8) {
    double c = (colour >> shift) & 0xff;
    double mixed = 255.0 + (c - 255.0) * strength;
    out |= static_cast<unsigned>(std::lround(std::clamp(mixed, 0.0, 255.0))) << shift;
  }
  return out;
}

inline std::string colourLiteral(unsigned rgb) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "'#%06X'", rgb & 0xffffff);
  return buf;
}

inline std::string join(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

inline int rowsOf(const Channel& c) { return c.width > 0 ? static_cast<int>(c.data.size()) / c.width : 0; }

inline const Channel& requireChannel(const Run& run, const std::string& name, const std::string& what) {
  for (const Channel& c : run.recording->channels())
    if (c.name == name) return c;
  std::vector<std::string> names;
  for (const Channel& c : run.recording->channels()) names.push_back(c.name);
  throw PlotError(cat(what, ": run '", run.label, "' has no channel '", name, "' (it has: ",
                      names.empty() ? std::string("none") : join(names, ", "), ")"));
}

inline void requireRuns(const std::vector<const Run*>& runs, const std::string& what) {
  if (runs.empty()) throw PlotError(cat(what, ": no runs given"));
  for (const Run* r : runs)
    if (!r->recording) throw PlotError(cat(what, ": run '", r->label, "' has no recording"));
}

inline int requireRows(const Run& run, const std::string& what) {
  int rows = run.recording->channels().empty() ? 0 : rowsOf(run.recording->channels().front());
  if (rows <= 0) throw PlotError(cat(what, ": run '", run.label, "' recorded no samples"));
  return rows;
}

inline std::string axisLabel(const std::string& name, const std::string& unit) {
  return unit.empty() ? name : name + " [" + unit + "]";
}

/// Curve style k as a gnuplot linetype definition.
inline std::string lineType(int k, unsigned colour, const char* dash, double width) {
  return cat("set linetype ", k, " lc rgb ", colourLiteral(colour), " lw ", width, " dt ", dash,
             "\n");
}

/// Validates arm snapshots against the recording and returns how many there are.
inline void checkSnapshots(const ArmSnapshots& arm, int rows, const std::string& what, const std::string& label) {
  if (arm.rows.size() != arm.joints.size())
    throw PlotError(cat(what, ": run '", label, "': ", arm.rows.size(), " snapshot rows but ",
                        arm.joints.size(), " joint lists"));
  for (size_t k = 0; k < arm.rows.size(); ++k) {
    if (arm.rows[k] < 0 || arm.rows[k] >= rows)
      throw PlotError(cat(what, ": run '", label, "': snapshot row ", arm.rows[k],
                          " outside the recording's rows 0..", rows - 1));
    if (arm.joints[k].size() < 2)
      throw PlotError(cat(what, ": run '", label, "': snapshot ", k + 1, " has ",
                          arm.joints[k].size(), " points (expected the base, the joints and the tip)"));
  }
}

inline double timeAt(const Run& run, int row) {
  for (const Channel& c : run.recording->channels())
    if (c.name == "t" && c.width == 1 && row < rowsOf(c)) return c.data[row];
  return std::numeric_limits<double>::quiet_NaN();
}

inline std::string seconds(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", t);
  return buf;
}


}  // namespace osclab::plot::detail
