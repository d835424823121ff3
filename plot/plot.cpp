// The plots: gnuplot scripts and data files built from recordings and arm snapshots.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "plot/gnuplot.hpp"
#include "plot/plot.hpp"
#include "plot/style.hpp"

namespace osclab::plot {

using detail::dataRef;
using detail::number;
using namespace detail;

namespace {

/// Bounding box that grows to include points; for fixed, equally scaled axes.
struct Box {
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  void add(double x, double y) {
    if (!plottable(x) || !plottable(y)) return;
    xmin = std::min(xmin, x);
    xmax = std::max(xmax, x);
    ymin = std::min(ymin, y);
    ymax = std::max(ymax, y);
  }
  bool empty() const { return !(xmin <= xmax); }
  /// gnuplot ranges with a margin, at least `minSpan` wide so a still arm does not fill the plot.
  struct Ranges {
    double x0, x1, y0, y1;
    double aspect() const { return (y1 - y0) / (x1 - x0); }  // height / width
    std::string script() const {
      return cat("set xrange [", number(x0), ":", number(x1), "]\nset yrange [", number(y0), ":",
                 number(y1), "]\n");
    }
  };
  /// Ranges with a margin, at least `minSpan` wide so a still arm does not fill the plot.
  Ranges ranges(double minSpan) const {
    double cx = empty() ? 0 : (xmin + xmax) / 2, cy = empty() ? 0 : (ymin + ymax) / 2;
    double hx = empty() ? 1 : std::max((xmax - xmin) / 2, minSpan / 2);
    double hy = empty() ? 1 : std::max((ymax - ymin) / 2, minSpan / 2);
    // Not too narrow a picture: each side at least 60% of the other (scales stay equal).
    hx = std::max(hx, 0.6 * hy);
    hy = std::max(hy, 0.6 * hx);
    double m = 0.08 * std::max(hx, hy);
    return {cx - hx - m, cx + hx + m, cy - hy - m, cy + hy + m};
  }
};

/// Canvas height for equal axes at a given width: the plot area's aspect, plus room for the
/// title, the axis labels and `legendRows` of legend below.
int heightForAspect(int width, double aspect, int legendRows) {
  const double plotWidth = width - 110;  // left and right margins
  double h = plotWidth * aspect + 90 + 20 * legendRows;
  return static_cast<int>(std::lround(std::clamp(h, 300.0, 1.3 * width)));  // tall pictures letterbox
}

/// Path data (components 1, 2 of a channel) as "x y" lines.
std::string pathData(const Channel& c) {
  std::ostringstream os;
  const int rows = rowsOf(c);
  for (int k = 0; k < rows; ++k)
    os << number(c.data[k * c.width]) << ' ' << number(c.data[k * c.width + 1]) << '\n';
  return os.str();
}

std::string targetData(const std::vector<Vec3>& targets) {
  std::ostringstream os;
  for (const Vec3& p : targets) os << number(p.x()) << ' ' << number(p.y()) << '\n';
  return os.str();
}

/// Whether an arm leaves the x-y plane: a 3-D path and some joint off z = 0.
bool spatialMotion(const ArmSnapshots& frames, const Channel& path) {
  if (path.width < 3) return false;
  for (const auto& joints : frames.joints)
    for (const Vec3& p : joints)
      if (std::abs(p.z()) > 1e-9) return true;
  return false;
}

/// The animation of a spatial arm: each frame an isometric view (as in plot3D) in a cube with
/// equal axes around everything drawn.
PlotResult animateArm3D(const AnimationSpec& spec, const Channel& path, detail::Job job,
                        const GnuplotSettings& settings, const Output& output) {
  auto xyz = [](const Vec3& p) { return cat(number(p.x()), ' ', number(p.y()), ' ', number(p.z()), '\n'); };
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  auto add = [&](const Vec3& p) {
    if (!plottable(p.x()) || !plottable(p.y()) || !plottable(p.z())) return;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  job.dataFiles.clear();
  std::ostringstream trail, arm, targets;
  for (int k = 0; k < rowsOf(path); ++k) {
    const double* d = path.data.data() + static_cast<size_t>(k) * path.width;
    trail << xyz(Vec3(d[0], d[1], d[2]));
    add(Vec3(d[0], d[1], d[2]));
  }
  for (const auto& joints : spec.frames.joints) {
    for (const Vec3& p : joints) {
      arm << xyz(p);
      add(p);
    }
    arm << "\n\n";
  }
  for (const Vec3& p : spec.targets) {
    targets << xyz(p);
    add(p);
  }
  job.dataFiles = {trail.str(), arm.str()};
  if (!spec.targets.empty()) job.dataFiles.push_back(targets.str());
  job.defaultHeight = job.defaultWidth;
  const Vec3 c = (lo + hi) / 2;
  const double half = 0.5 * std::max((hi - lo).maxCoeff(), 0.2) * 1.06;
  std::ostringstream body;
  body << "set view 60, 135, 1.0\nset view equal xyz\nset xyplane at " << number(c.z() - half) << "\n";
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    body << "set " << names[a] << "range [" << number(c[a] - half) << ":" << number(c[a] + half) << "]\nset "
         << names[a] << "label '" << names[a] << " [" << path.unit << "]'\n";
  body << "set zlabel rotate parallel\nset grid xtics ytics ztics lc rgb '#d0d0d0'\nset border 4095 lc rgb '#a0a0a0'\n";
  body << "set key below left Left reverse horizontal samplen 3\n";
  body << lineType(1, hexColour(kPalette[0]), kDashes[0], 2) << lineType(2, 0x303030, kDashes[0], 3);
  const std::string prefix = spec.title.empty() ? spec.run.label : spec.title;
  for (size_t k = 0; k < spec.frames.rows.size(); ++k) {
    const int row = spec.frames.rows[k];
    double t = timeAt(spec.run, row);
    body << "set title " << gnuplotQuote(cat(prefix, "   t = ", std::isfinite(t) ? seconds(t) : "?", " s")) << "\n";
    body << "splot " << dataRef(0) << " every ::0::" << row << " using 1:2:3 with lines lt 1 title 'tip path', \\\n"
         << "      " << dataRef(1) << " index " << k << " using 1:2:3 with linespoints lt 2 pt 7 ps 1.5 title 'arm'";
    if (!spec.targets.empty())
      body << ", \\\n      " << dataRef(2) << " using 1:2:3 with points pt 2 ps 2.5 lw 3 lc rgb '#C00000' title 'target'";
    body << "\n";
  }
  job.body = body.str();
  return detail::render(job, output, settings);
}

}  // namespace

std::vector<int> snapshotRows(int rows, int count) {
  std::vector<int> out;
  if (rows <= 0 || count <= 0) return out;
  if (count == 1 || rows == 1) return {rows - 1};
  count = std::min(count, rows);
  for (int k = 0; k < count; ++k) {
    int r = static_cast<int>(std::lround(static_cast<double>(k) * (rows - 1) / (count - 1)));
    if (out.empty() || r != out.back()) out.push_back(r);
  }
  return out;
}

// ---- Time series -------------------------------------------------------------------------------

namespace {

/// Whether gnuplot can draw some point of a time-series panel: component `component` (1-based)
/// of `channels` (indices into spec.channels) in every run, and of the reference curves if the
/// panel shows them. A plot with none fails ("all points y value undefined"), and the values are
/// a solution's doing (torques of 1e308, NaN before a divergence): such a panel gets kEmptyPanel.
bool panelHasPoints(const TimeSeriesSpec& spec, const std::vector<const Run*>& runs, const std::vector<int>& channels,
                    int component, bool withReferences) {
  const int i = component - 1;
  auto drawable = [&](double x, double y) {
    return plottable(x) && plottable(y) && (!spec.logY || y >= std::numeric_limits<double>::min());
  };
  for (const Run* r : runs) {
    const Channel& x = requireChannel(*r, spec.x, "time-series plot");
    for (int ci : channels) {
      const Channel& c = requireChannel(*r, spec.channels[static_cast<size_t>(ci)], "time-series plot");
      for (int k = 0; k < std::min(rowsOf(x), rowsOf(c)); ++k)
        if (drawable(x.data[k], c.data[static_cast<size_t>(k) * c.width + i])) return true;
    }
  }
  for (const ReferenceCurve& ref : spec.references)
    for (size_t k = 0; withReferences && static_cast<int>(ref.y.size()) > i && k < ref.t.size(); ++k)
      if (drawable(ref.t[k], ref.y[static_cast<size_t>(i)][k])) return true;
  return false;
}

/// The settings of a panel with nothing to draw (linear, log y), undone after its plot command.
const char* const kEmptyPanel[2] = {
    "set yrange [-1:1]\nset label 2 'no finite value to draw (not a number, or beyond 1e300)' at graph 0.5, graph 0.5 center\n",
    "set yrange [0.1:10]\nset label 2 'no finite value to draw (not a number, or beyond 1e300)' at graph 0.5, graph 0.5 center\n"};

/// The channels of one unit: they share panels (one per component).
struct Group {
  std::string unit;
  std::vector<int> channels;  // indices into spec.channels
  int width = 0;
};

/// One panel: a component of a group's channels.
struct Panel {
  const Group* group;
  int component;  // 1-based
};

/// A time-series plot laid out: its runs, the channels grouped by unit, the panels, and where
/// each channel's columns start in a run's data file.
struct TimeSeriesLayout {
  const TimeSeriesSpec& spec;
  std::vector<const Run*> runs;
  std::vector<Group> groups;
  std::vector<int> widths;       // per channel, from the first run
  std::vector<int> firstColumn;  // per channel: its first column in a run's data file (1: x)
  int maxWidth = 0;
  bool manyRuns = false;
  std::vector<Panel> panels;

  /// The line type of channel ci in run r (the reference curves' is styleIndex(runs, 0)).
  int styleIndex(size_t run, size_t ci) const { return static_cast<int>(run * spec.channels.size() + ci + 1); }

  /// Several runs: the run's label (and the channel's name if there are several); one: the channel's.
  std::string legendTitle(size_t r, int ci, const std::string& compSuffix) const {
    const std::string& name = spec.channels[ci];
    return !manyRuns ? name + compSuffix
           : spec.channels.size() == 1 ? runs[r]->label
                                       : runs[r]->label + ": " + name + compSuffix;
  }

  /// A panel's unit: its component's own where a channel has one per component (a pose's rows
  /// are m, m, m, rad, rad, rad), else the group's.
  std::string panelUnit(const Panel& panel, const std::string& what) const {
    for (int ci : panel.group->channels) {
      const Channel& c = requireChannel(*runs[0], spec.channels[ci], what);
      if (static_cast<int>(c.units.size()) >= panel.component) return c.units[panel.component - 1];
    }
    return panel.group->unit;
  }
};

/// The channels grouped by unit, with their widths from the first run; every run must have
/// the same shapes, and the components asked for must exist.
void groupChannels(TimeSeriesLayout& L, const std::string& what) {
  const TimeSeriesSpec& spec = L.spec;
  for (size_t ci = 0; ci < spec.channels.size(); ++ci) {
    const Channel& c = requireChannel(*L.runs[0], spec.channels[ci], what);
    L.widths.push_back(c.width);
    auto g = std::find_if(L.groups.begin(), L.groups.end(), [&](const Group& g) { return g.unit == c.unit; });
    if (g == L.groups.end()) {
      L.groups.push_back({c.unit, {}, 0});
      g = L.groups.end() - 1;
    }
    g->channels.push_back(static_cast<int>(ci));
    g->width = std::max(g->width, c.width);
  }
  for (const Run* r : L.runs) {
    const Channel& x = requireChannel(*r, spec.x, what);
    if (x.width != 1)
      throw PlotError(cat(what, ": abscissa channel '", spec.x, "' has ", x.width,
                          " components (expected 1)"));
    requireRows(*r, what);
    for (size_t ci = 0; ci < spec.channels.size(); ++ci) {
      const Channel& c = requireChannel(*r, spec.channels[ci], what);
      if (c.width != L.widths[ci])
        throw PlotError(cat(what, ": channel '", c.name, "' has ", c.width, " components in run '",
                            r->label, "' but ", L.widths[ci], " in run '", L.runs[0]->label, "'"));
    }
  }
  L.maxWidth = *std::max_element(L.widths.begin(), L.widths.end());
  for (int c : spec.components)
    if (c > L.maxWidth)
      throw PlotError(cat(what, ": component ", c, " asked for, but the widest channel has ",
                          L.maxWidth));
}

/// A reference curve is drawn in the first group's panels: at most that many components, each
/// with as many values as abscissae.
void checkReferences(const TimeSeriesLayout& L, const std::string& what) {
  const Group& first = L.groups[0];
  for (const ReferenceCurve& ref : L.spec.references) {
    if (ref.y.empty() || ref.t.empty()) throw PlotError(cat(what, ": reference '", ref.label, "' has no values"));
    if (static_cast<int>(ref.y.size()) > first.width)
      throw PlotError(cat(what, ": reference '", ref.label, "' has ", ref.y.size(), " components, but the panels of '",
                          L.spec.channels[first.channels[0]], "' have ", first.width));
    for (const auto& column : ref.y)
      if (column.size() != ref.t.size())
        throw PlotError(cat(what, ": reference '", ref.label, "' has ", ref.t.size(), " abscissae and ", column.size(),
                            " values of a component"));
  }
}

/// The checked layout of a time-series plot.
TimeSeriesLayout layoutTimeSeries(const TimeSeriesSpec& spec, const std::string& what) {
  TimeSeriesLayout L{spec, {}, {}, {}, {}, 0, false, {}};
  for (const Run& r : spec.runs) L.runs.push_back(&r);
  requireRuns(L.runs, what);
  if (spec.channels.empty()) throw PlotError(cat(what, ": no channels given"));
  for (int c : spec.components)
    if (c < 1) throw PlotError(cat(what, ": components are 1-based, got ", c));
  groupChannels(L, what);
  checkReferences(L, what);
  L.firstColumn.resize(spec.channels.size());
  for (size_t ci = 0, col = 2; ci < spec.channels.size(); col += L.widths[ci], ++ci)
    L.firstColumn[ci] = static_cast<int>(col);
  L.manyRuns = L.runs.size() > 1;
  for (const Group& g : L.groups) {
    if (spec.components.empty()) {
      for (int i = 1; i <= g.width; ++i) L.panels.push_back({&g, i});
    } else {
      for (int i : spec.components)
        if (i <= g.width) L.panels.push_back({&g, i});
    }
  }
  return L;
}

/// One data file per run (x, then every component of every channel; NaN past a channel's
/// rows), then one per reference curve (t, then its components).
std::vector<std::string> timeSeriesData(const TimeSeriesLayout& L, const std::string& what) {
  std::vector<std::string> files;
  for (const Run* r : L.runs) {
    const Channel& x = requireChannel(*r, L.spec.x, what);
    std::vector<const Channel*> cs;
    for (const auto& name : L.spec.channels) cs.push_back(&requireChannel(*r, name, what));
    std::ostringstream os;
    const int rows = rowsOf(x);
    for (int k = 0; k < rows; ++k) {
      os << number(x.data[k]);
      for (const Channel* c : cs)
        for (int i = 0; i < c->width; ++i)
          os << ' ' << (k < rowsOf(*c) ? number(c->data[k * c->width + i]) : "NaN");
      os << '\n';
    }
    files.push_back(os.str());
  }
  for (const ReferenceCurve& ref : L.spec.references) {
    std::ostringstream os;
    for (size_t k = 0; k < ref.t.size(); ++k) {
      os << number(ref.t[k]);
      for (const auto& column : ref.y) os << ' ' << number(column[k]);
      os << '\n';
    }
    files.push_back(os.str());
  }
  return files;
}

/// The axes (grid, time tight to the run, a margin above and below so that a constant q_d at
/// the extreme of the data is not hidden under the border) and the curve styles: colour per
/// run (or per channel for one run), dash per channel (for one run: desired channels dashed).
std::string timeSeriesStyles(const TimeSeriesLayout& L) {
  const TimeSeriesSpec& spec = L.spec;
  std::ostringstream body;
  body << "set grid lc rgb '#d0d0d0'\nset border lc rgb '#404040'\n";
  body << "set autoscale xfix\nset autoscale yfix\nset offsets 0, 0, graph 0.06, graph 0.06\n";
  if (spec.logY) body << "set logscale y\nset format y '%.0e'\n";
  for (size_t r = 0; r < L.runs.size(); ++r)
    for (size_t ci = 0; ci < spec.channels.size(); ++ci) {
      const std::string& name = spec.channels[ci];
      bool desired = name.size() > 2 && name.compare(name.size() - 2, 2, "_d") == 0;
      int colour = static_cast<int>(L.manyRuns ? r : ci) % kPaletteSize;
      const char* dash = L.manyRuns ? kDashes[ci % kDashCount] : (desired ? kDashes[1] : kDashes[0]);
      body << lineType(L.styleIndex(r, ci), hexColour(kPalette[colour]), dash, 2);
    }
  if (!spec.references.empty()) body << lineType(L.styleIndex(L.runs.size(), 0), 0x000000, kDashes[1], 1.5);
  return body.str();
}

/// The title (over all panels), and the legend right of the plot, never over the data, with
/// the same margins in every panel so that the time axes line up (margins in character widths;
/// proportional fonts average about 0.8 character widths per character, the terminal's are exact).
std::string timeSeriesFrame(const TimeSeriesLayout& L, const Output& output) {
  const TimeSeriesSpec& spec = L.spec;
  const int n = static_cast<int>(L.panels.size());
  size_t longestTitle = 0;
  for (size_t r = 0; r < L.runs.size(); ++r)
    for (size_t ci = 0; ci < spec.channels.size(); ++ci)
      longestTitle = std::max(longestTitle, L.legendTitle(r, static_cast<int>(ci), cat("[", L.maxWidth, "]")).size());
  for (const ReferenceCurve& ref : spec.references)
    longestTitle = std::max(longestTitle, ref.label.size() + cat("[", L.maxWidth, "]").size());
  std::ostringstream body;
  if (n > 1) {
    body << "set multiplot layout " << n << ",1";
    if (!spec.title.empty()) body << " title " << gnuplotQuote(spec.title);
    body << "\n";
  } else if (!spec.title.empty()) {
    body << "set title " << gnuplotQuote(spec.title) << "\n";
  }
  const double legendChars = output.terminal ? longestTitle + 12.0 : 0.8 * longestTitle + 8.0;
  body << "set lmargin 12\nset rmargin " << std::lround(std::min(legendChars, 60.0)) << "\n";
  body << "set key outside right top vertical Left reverse samplen 3 spacing 1.1\n";
  return body.str();
}

/// Panel p: its axis labels, one curve per run and channel that has the component (and the
/// reference curves, in the first group's panels), or a word where nothing can be drawn.
std::string timeSeriesPanel(const TimeSeriesLayout& L, int p, const Output& output, const std::string& what) {
  const TimeSeriesSpec& spec = L.spec;
  const Panel& panel = L.panels[p];
  const bool last = p == static_cast<int>(L.panels.size()) - 1, firstGroup = panel.group == &L.groups[0];
  std::vector<std::string> names;
  std::vector<int> shownChannels;
  for (int ci : panel.group->channels)
    if (L.widths[ci] >= panel.component) {
      names.push_back(spec.channels[ci]);
      shownChannels.push_back(ci);
    }
  const std::string compSuffix = panel.group->width > 1 ? cat("[", panel.component, "]") : "";
  const std::string yLabel = axisLabel(join(names, ", ") + compSuffix, L.panelUnit(panel, what));
  std::ostringstream body;
  if (output.terminal)  // the dumb terminal cannot rotate text: the label goes above the axis
    body << "set ylabel ''\nset label 1 " << gnuplotQuote(yLabel) << " at graph 0, graph 1 left offset -2, 1\n";
  else
    body << "set ylabel " << gnuplotQuote(yLabel) << "\n";
  body << "set xlabel " << gnuplotQuote(last ? axisLabel(spec.x, requireChannel(*L.runs[0], spec.x, what).unit) : "")
       << "\n";
  std::vector<std::string> curves;
  for (size_t r = 0; r < L.runs.size(); ++r)
    for (int ci : shownChannels)
      curves.push_back(cat(dataRef(static_cast<int>(r)), " using 1:", L.firstColumn[ci] + panel.component - 1,
                           " with lines lt ", L.styleIndex(r, ci), " title ", gnuplotQuote(L.legendTitle(r, ci, compSuffix))));
  for (size_t j = 0; firstGroup && j < spec.references.size(); ++j) {
    const ReferenceCurve& ref = spec.references[j];
    if (static_cast<int>(ref.y.size()) < panel.component) continue;
    curves.push_back(cat(dataRef(static_cast<int>(L.runs.size() + j)), " using 1:", panel.component + 1,
                         " with lines lt ", L.styleIndex(L.runs.size(), 0), " title ",
                         gnuplotQuote(ref.label + compSuffix)));
  }
  const bool empty = !panelHasPoints(spec, L.runs, shownChannels, panel.component, firstGroup);
  if (empty) body << kEmptyPanel[spec.logY];  // a fixed range and a word instead of gnuplot's error
  body << "plot " << join(curves, ", \\\n     ") << "\n";
  if (empty) body << "unset label 2\nset autoscale yfix\n";
  return body.str();
}

}  // namespace

PlotResult plotTimeSeries(const TimeSeriesSpec& spec, const Output& output,
                          const GnuplotSettings& settings) {
  const std::string what = "time-series plot";
  const TimeSeriesLayout L = layoutTimeSeries(spec, what);
  const int n = static_cast<int>(L.panels.size());
  detail::Job job;
  job.dataFiles = timeSeriesData(L, what);
  job.defaultHeight = std::max(400, 60 + 260 * n);
  job.defaultLines = std::max(24, 4 + 16 * n);
  std::string body = timeSeriesStyles(L) + timeSeriesFrame(L, output);
  for (int p = 0; p < n; ++p) body += timeSeriesPanel(L, p, output, what);
  if (n > 1) body += "unset multiplot\n";
  job.body = body;
  return detail::render(job, output, settings);
}

// ---- XY: the stroboscope picture ---------------------------------------------------------------

namespace {

/// The XY picture being built: its data files, curves and line styles, and the box around all
/// that is drawn (for equal axes).
struct XYPicture {
  detail::Job job;
  Box box;
  std::ostringstream body;
  std::vector<std::string> curves;
  int nextStyle = 1;
  std::vector<Vec3> targets;  // the spec's and the runs' constant desired positions

  int addData(std::string content) {
    job.dataFiles.push_back(std::move(content));
    return static_cast<int>(job.dataFiles.size()) - 1;
  }
};

/// The arm at its snapshots: one block per snapshot, colour fading in with time; the base once.
void drawArmSnapshots(XYPicture& pic, const XYRun& xy, unsigned colour, bool manyRuns) {
  const Run& run = xy.run;
  std::ostringstream arm;
  const size_t ns = xy.arm.rows.size();
  for (size_t k = 0; k < ns; ++k) {
    double strength = ns == 1 ? 1.0 : 0.25 + 0.75 * static_cast<double>(k) / (ns - 1);
    unsigned c = faded(manyRuns ? colour : 0x303030, strength);
    for (const Vec3& p : xy.arm.joints[k]) {
      arm << number(p.x()) << ' ' << number(p.y()) << ' ' << c << '\n';
      pic.box.add(p.x(), p.y());
    }
    arm << "\n";  // a blank line breaks the polyline between snapshots
  }
  int d = pic.addData(arm.str());
  double t0 = timeAt(run, xy.arm.rows.front()), t1 = timeAt(run, xy.arm.rows.back());
  std::string title = cat(manyRuns ? run.label + ": " : std::string(), "arm at ", ns, " snapshots, light to dark");
  if (std::isfinite(t0) && std::isfinite(t1)) title += cat(" (t = ", seconds(t0), " to ", seconds(t1), " s)");
  pic.body << lineType(pic.nextStyle, colour, kDashes[0], 2);  // solid; the colour comes from column 3
  pic.curves.push_back(cat(dataRef(d), " using 1:2:3 with linespoints lt ", pic.nextStyle++,
                           " lc rgb variable pt 6 ps 1.3 title ", gnuplotQuote(title)));
  const Vec3& base = xy.arm.joints.front().front();
  int b = pic.addData(cat(number(base.x()), ' ', number(base.y()), '\n'));
  pic.curves.push_back(cat(dataRef(b), " using 1:2 with points pt 5 ps 1.6 lc rgb '#000000' notitle"));
}

/// The desired path (channel `name`), dashed, where the run has one. A constant one (a set
/// point) is a target instead.
void drawDesiredPath(XYPicture& pic, const Run& run, const std::string& name, unsigned colour, bool manyRuns) {
  for (const Channel& c : run.recording->channels()) {
    if (c.name != name || c.width < 2) continue;
    Box extent;
    for (int k = 0; k < rowsOf(c); ++k) extent.add(c.data[k * c.width], c.data[k * c.width + 1]);
    if (extent.empty()) continue;
    if (extent.xmax - extent.xmin <= 1e-12 && extent.ymax - extent.ymin <= 1e-12) {
      Vec3 p(extent.xmin, extent.ymin, 0);
      bool known = std::any_of(pic.targets.begin(), pic.targets.end(),
                               [&](const Vec3& t) { return (t - p).head<2>().norm() <= 1e-9; });
      if (!known) pic.targets.push_back(p);
      continue;
    }
    int d = pic.addData(pathData(c));
    pic.body << lineType(pic.nextStyle, faded(colour, 0.6), kDashes[1], 1.5);
    pic.curves.push_back(cat(dataRef(d), " using 1:2 with lines lt ", pic.nextStyle++, " title ",
                             gnuplotQuote(manyRuns ? run.label + ": desired path (" + c.name + ")"
                                                   : "desired path (" + c.name + ")")));
    for (int k = 0; k < rowsOf(c); ++k) pic.box.add(c.data[k * c.width], c.data[k * c.width + 1]);
  }
}

/// Run ri of the picture: its arm, its desired path, and its tip's path on top.
void drawXYRun(XYPicture& pic, const XYSpec& spec, size_t ri, const std::string& what) {
  const XYRun& xy = spec.runs[ri];
  const Run& run = xy.run;
  const int rows = requireRows(run, what);
  const Channel& path = requireChannel(run, spec.path, what);
  if (path.width < 2)
    throw PlotError(cat(what, ": channel '", spec.path, "' of run '", run.label, "' has ", path.width,
                        " component(s); the XY path needs at least 2 (x, y)"));
  checkSnapshots(xy.arm, rows, what, run.label);
  const unsigned colour = hexColour(kPalette[ri % kPaletteSize]);
  const bool manyRuns = spec.runs.size() > 1;
  if (!xy.arm.rows.empty()) drawArmSnapshots(pic, xy, colour, manyRuns);
  if (!spec.desired.empty()) drawDesiredPath(pic, run, spec.desired, colour, manyRuns);
  int d = pic.addData(pathData(path));
  for (int k = 0; k < rowsOf(path); ++k) pic.box.add(path.data[k * path.width], path.data[k * path.width + 1]);
  pic.body << lineType(pic.nextStyle, colour, kDashes[0], 2.5);
  pic.curves.push_back(cat(dataRef(d), " using 1:2 with lines lt ", pic.nextStyle++, " title ",
                           gnuplotQuote(manyRuns ? run.label : "tip path (" + spec.path + ")")));
}

}  // namespace

PlotResult plotXY(const XYSpec& spec, const Output& output, const GnuplotSettings& settings) {
  const std::string what = "XY plot";
  std::vector<const Run*> runs;
  for (const XYRun& r : spec.runs) runs.push_back(&r.run);
  requireRuns(runs, what);

  XYPicture pic;
  pic.job.defaultWidth = 800;
  pic.job.defaultHeight = 800;
  pic.job.defaultColumns = 80;
  pic.job.defaultLines = 40;
  pic.body << "set grid lc rgb '#d0d0d0'\nset border lc rgb '#404040'\n";
  pic.body << "set size ratio -1\n";  // equal scaling: a circle looks like a circle
  pic.targets = spec.targets;
  for (size_t ri = 0; ri < spec.runs.size(); ++ri) drawXYRun(pic, spec, ri, what);
  if (!pic.targets.empty()) {
    int d = pic.addData(targetData(pic.targets));
    for (const Vec3& p : pic.targets) pic.box.add(p.x(), p.y());
    pic.curves.push_back(cat(dataRef(d), " using 1:2 with points pt 2 ps 2.5 lw 3 lc rgb '#C00000' title ",
                             gnuplotQuote(pic.targets.size() == 1 ? "target" : "targets")));
  }
  std::string unit;  // of the axes: the first run's path's that has one
  for (const Run* r : runs)
    if (unit.empty()) unit = requireChannel(*r, spec.path, what).unit;
  const Box::Ranges range = pic.box.ranges(0.2);
  pic.body << range.script();
  const int legendRows = static_cast<int>(pic.curves.size());  // at most; the base has no entry
  pic.job.defaultHeight = heightForAspect(pic.job.defaultWidth, range.aspect(), std::min(legendRows, 12));
  if (!spec.title.empty()) pic.body << "set title " << gnuplotQuote(spec.title) << "\n";
  pic.body << "set xlabel " << gnuplotQuote(axisLabel("x", unit)) << "\n";
  pic.body << "set ylabel " << gnuplotQuote(axisLabel("y", unit)) << "\n";
  pic.body << "set key below left Left reverse vertical samplen 3 spacing 1.1 maxrows 12\n";
  pic.body << "plot " << join(pic.curves, ", \\\n     ") << "\n";
  pic.job.body = pic.body.str();
  return detail::render(pic.job, output, settings);
}

// ---- Animated GIF of the arm -------------------------------------------------------------------

PlotResult animateArm(const AnimationSpec& spec, const Output& output, const GnuplotSettings& settings) {
  const std::string what = "arm animation";
  std::vector<const Run*> runs{&spec.run};
  requireRuns(runs, what);
  const Run& run = spec.run;
  const int rows = requireRows(run, what);
  const Channel& path = requireChannel(run, spec.path, what);
  if (path.width < 2)
    throw PlotError(cat(what, ": channel '", spec.path, "' of run '", run.label, "' has ", path.width,
                        " component(s); the tip's trail needs at least 2 (x, y)"));
  checkSnapshots(spec.frames, rows, what, run.label);
  const int frames = static_cast<int>(spec.frames.rows.size());
  if (frames < 1) throw PlotError(cat(what, ": no frames given"));
  if (frames > kMaxAnimationFrames)
    throw PlotError(cat(what, ": ", frames, " frames asked for; at most ", kMaxAnimationFrames));

  detail::Job job;
  job.animation = true;
  job.defaultWidth = 600;
  job.defaultHeight = 600;
  Box box;
  // data 0: the whole tip path (the trail shows its first rows); data 1: one block per frame.
  job.dataFiles.push_back(pathData(path));
  for (int k = 0; k < rowsOf(path); ++k) box.add(path.data[k * path.width], path.data[k * path.width + 1]);
  std::ostringstream arm;
  for (int k = 0; k < frames; ++k) {
    for (const Vec3& p : spec.frames.joints[k]) {
      arm << number(p.x()) << ' ' << number(p.y()) << '\n';
      box.add(p.x(), p.y());
    }
    arm << "\n\n";  // two blank lines: a new gnuplot data set, selected with `index`
  }
  job.dataFiles.push_back(arm.str());
  if (!spec.targets.empty()) {
    job.dataFiles.push_back(targetData(spec.targets));
    for (const Vec3& p : spec.targets) box.add(p.x(), p.y());
  }

  // Frame delay from the recorded time between frames: plays at about real speed.
  double t0 = timeAt(run, spec.frames.rows.front()), t1 = timeAt(run, spec.frames.rows.back());
  if (frames > 1 && std::isfinite(t0) && std::isfinite(t1) && t1 > t0)
    job.gifDelay = static_cast<int>(std::clamp(std::lround(100.0 * (t1 - t0) / (frames - 1)), 2L, 100L));

  if (spatialMotion(spec.frames, path)) return animateArm3D(spec, path, job, settings, output);

  std::ostringstream body;
  body << "set grid lc rgb '#d0d0d0'\nset border lc rgb '#404040'\nset size ratio -1\n";
  const Box::Ranges range = box.ranges(0.2);
  body << range.script();
  job.defaultHeight = heightForAspect(job.defaultWidth, range.aspect(), 3);
  body << "set xlabel " << gnuplotQuote(axisLabel("x", path.unit)) << "\n";
  body << "set ylabel " << gnuplotQuote(axisLabel("y", path.unit)) << "\n";
  body << "set key below left Left reverse vertical samplen 3 maxrows 3\n";
  body << lineType(1, hexColour(kPalette[0]), kDashes[0], 2);     // trail
  body << lineType(2, 0x303030, kDashes[0], 3);                   // arm
  const std::string prefix = spec.title.empty() ? run.label : spec.title;
  for (int k = 0; k < frames; ++k) {
    const int row = spec.frames.rows[k];
    double t = timeAt(run, row);
    body << "set title " << gnuplotQuote(cat(prefix, "   t = ", std::isfinite(t) ? seconds(t) : "?", " s"))
         << "\n";
    body << "plot " << dataRef(0) << " every ::0::" << row << " using 1:2 with lines lt 1 title 'tip path', \\\n"
         << "     " << dataRef(1) << " index " << k << " using 1:2 with linespoints lt 2 pt 7 ps 1.5 title 'arm'";
    if (!spec.targets.empty())
      body << ", \\\n     " << dataRef(2) << " using 1:2 with points pt 2 ps 2.5 lw 3 lc rgb '#C00000' title 'target'";
    body << "\n";
  }
  job.body = body.str();
  return detail::render(job, output, settings);
}

}  // namespace osclab::plot
