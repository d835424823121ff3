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

}  // namespace

PlotResult plotTimeSeries(const TimeSeriesSpec& spec, const Output& output,
                          const GnuplotSettings& settings) {
  const std::string what = "time-series plot";
  std::vector<const Run*> runs;
  for (const Run& r : spec.runs) runs.push_back(&r);
  requireRuns(runs, what);
  if (spec.channels.empty()) throw PlotError(cat(what, ": no channels given"));
  for (int c : spec.components)
    if (c < 1) throw PlotError(cat(what, ": components are 1-based, got ", c));

  // Channel shapes from the first run; every run must agree.
  struct Group {
    std::string unit;
    std::vector<int> channels;  // indices into spec.channels
    int width = 0;
  };
  std::vector<Group> groups;
  std::vector<int> widths;
  for (size_t ci = 0; ci < spec.channels.size(); ++ci) {
    const Channel& c = requireChannel(*runs[0], spec.channels[ci], what);
    widths.push_back(c.width);
    auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& g) { return g.unit == c.unit; });
    if (g == groups.end()) {
      groups.push_back({c.unit, {}, 0});
      g = groups.end() - 1;
    }
    g->channels.push_back(static_cast<int>(ci));
    g->width = std::max(g->width, c.width);
  }
  for (const Run* r : runs) {
    const Channel& x = requireChannel(*r, spec.x, what);
    if (x.width != 1)
      throw PlotError(cat(what, ": abscissa channel '", spec.x, "' has ", x.width,
                          " components (expected 1)"));
    requireRows(*r, what);
    for (size_t ci = 0; ci < spec.channels.size(); ++ci) {
      const Channel& c = requireChannel(*r, spec.channels[ci], what);
      if (c.width != widths[ci])
        throw PlotError(cat(what, ": channel '", c.name, "' has ", c.width, " components in run '",
                            r->label, "' but ", widths[ci], " in run '", runs[0]->label, "'"));
    }
  }
  int maxWidth = *std::max_element(widths.begin(), widths.end());
  for (int c : spec.components)
    if (c > maxWidth)
      throw PlotError(cat(what, ": component ", c, " asked for, but the widest channel has ",
                          maxWidth));

  for (const ReferenceCurve& ref : spec.references) {
    if (ref.y.empty() || ref.t.empty()) throw PlotError(cat(what, ": reference '", ref.label, "' has no values"));
    if (static_cast<int>(ref.y.size()) > groups[0].width)
      throw PlotError(cat(what, ": reference '", ref.label, "' has ", ref.y.size(), " components, but the panels of '",
                          spec.channels[groups[0].channels[0]], "' have ", groups[0].width));
    for (const auto& column : ref.y)
      if (column.size() != ref.t.size())
        throw PlotError(cat(what, ": reference '", ref.label, "' has ", ref.t.size(), " abscissae and ", column.size(),
                            " values of a component"));
  }

  detail::Job job;
  // One data file per run: x, then every component of every channel.
  std::vector<int> firstColumn(spec.channels.size());
  for (size_t ci = 0, col = 2; ci < spec.channels.size(); col += widths[ci], ++ci)
    firstColumn[ci] = static_cast<int>(col);
  for (const Run* r : runs) {
    const Channel& x = requireChannel(*r, spec.x, what);
    std::vector<const Channel*> cs;
    for (const auto& name : spec.channels) cs.push_back(&requireChannel(*r, name, what));
    std::ostringstream os;
    const int rows = rowsOf(x);
    for (int k = 0; k < rows; ++k) {
      os << number(x.data[k]);
      for (const Channel* c : cs)
        for (int i = 0; i < c->width; ++i)
          os << ' ' << (k < rowsOf(*c) ? number(c->data[k * c->width + i]) : "NaN");
      os << '\n';
    }
    job.dataFiles.push_back(os.str());
  }

  // Then one per reference curve: t, then its components.
  for (const ReferenceCurve& ref : spec.references) {
    std::ostringstream os;
    for (size_t k = 0; k < ref.t.size(); ++k) {
      os << number(ref.t[k]);
      for (const auto& column : ref.y) os << ' ' << number(column[k]);
      os << '\n';
    }
    job.dataFiles.push_back(os.str());
  }

  // Curve styles: colour per run (or per channel for one run), dash per channel.
  const bool manyRuns = runs.size() > 1;
  std::ostringstream body;
  body << "set grid lc rgb '#d0d0d0'\nset border lc rgb '#404040'\n";
  // Time axis tight to the run; a margin above and below so that a constant q_d at the extreme
  // of the data is not hidden under the border.
  body << "set autoscale xfix\nset autoscale yfix\nset offsets 0, 0, graph 0.06, graph 0.06\n";
  if (spec.logY) body << "set logscale y\nset format y '%.0e'\n";
  auto styleIndex = [&](size_t run, size_t ci) {
    return static_cast<int>(run * spec.channels.size() + ci + 1);
  };
  for (size_t r = 0; r < runs.size(); ++r)
    for (size_t ci = 0; ci < spec.channels.size(); ++ci) {
      const std::string& name = spec.channels[ci];
      bool desired = name.size() > 2 && name.compare(name.size() - 2, 2, "_d") == 0;
      int colour = static_cast<int>(manyRuns ? r : ci) % kPaletteSize;
      const char* dash = manyRuns ? kDashes[ci % kDashCount] : (desired ? kDashes[1] : kDashes[0]);
      body << lineType(styleIndex(r, ci), hexColour(kPalette[colour]), dash, 2);
    }
  const int referenceStyle = styleIndex(runs.size(), 0);
  if (!spec.references.empty()) body << lineType(referenceStyle, 0x000000, kDashes[1], 1.5);

  struct Panel {
    const Group* group;
    int component;  // 1-based
  };
  std::vector<Panel> panels;
  for (const Group& g : groups) {
    if (spec.components.empty()) {
      for (int i = 1; i <= g.width; ++i) panels.push_back({&g, i});
    } else {
      for (int i : spec.components)
        if (i <= g.width) panels.push_back({&g, i});
    }
  }
  const int n = static_cast<int>(panels.size());
  job.defaultHeight = std::max(400, 60 + 260 * n);
  job.defaultLines = std::max(24, 4 + 16 * n);

  auto legendTitle = [&](size_t r, int ci, const std::string& compSuffix) {
    const std::string& name = spec.channels[ci];
    return !manyRuns ? name + compSuffix
           : spec.channels.size() == 1 ? runs[r]->label
                                       : runs[r]->label + ": " + name + compSuffix;
  };
  size_t longestTitle = 0;
  for (size_t r = 0; r < runs.size(); ++r)
    for (size_t ci = 0; ci < spec.channels.size(); ++ci)
      longestTitle = std::max(longestTitle, legendTitle(r, static_cast<int>(ci), cat("[", maxWidth, "]")).size());
  for (const ReferenceCurve& ref : spec.references)
    longestTitle = std::max(longestTitle, ref.label.size() + cat("[", maxWidth, "]").size());

  const std::string xLabel = axisLabel(spec.x, requireChannel(*runs[0], spec.x, what).unit);
  if (n > 1) {
    body << "set multiplot layout " << n << ",1";
    if (!spec.title.empty()) body << " title " << gnuplotQuote(spec.title);
    body << "\n";
  } else if (!spec.title.empty()) {
    body << "set title " << gnuplotQuote(spec.title) << "\n";
  }
  // The legend right of the plot, never over the data; the same margins in every panel so that
  // the time axes line up (margins in character widths).
  // (Proportional fonts average about 0.8 character widths per character; the terminal's are exact.)
  const double legendChars = output.terminal ? longestTitle + 12.0 : 0.8 * longestTitle + 8.0;
  body << "set lmargin 12\nset rmargin " << std::lround(std::min(legendChars, 60.0)) << "\n";
  body << "set key outside right top vertical Left reverse samplen 3 spacing 1.1\n";
  // A panel's unit: its component's own where a channel has one per component (a pose's rows are
  // m, m, m, rad, rad, rad), else the group's.
  auto panelUnit = [&](const Panel& panel) {
    for (int ci : panel.group->channels) {
      const Channel& c = requireChannel(*runs[0], spec.channels[ci], what);
      if (static_cast<int>(c.units.size()) >= panel.component) return c.units[panel.component - 1];
    }
    return panel.group->unit;
  };
  for (int p = 0; p < n; ++p) {
    const Panel& panel = panels[p];
    const std::string yUnit = panelUnit(panel);
    std::vector<std::string> names;
    for (int ci : panel.group->channels)
      if (widths[ci] >= panel.component) names.push_back(spec.channels[ci]);
    std::string compSuffix = panel.group->width > 1 ? cat("[", panel.component, "]") : "";
    std::string yName = join(names, ", ") + compSuffix;
    if (output.terminal)  // the dumb terminal cannot rotate text: the label goes above the axis
      body << "set ylabel ''\nset label 1 " << gnuplotQuote(axisLabel(yName, yUnit))
           << " at graph 0, graph 1 left offset -2, 1\n";
    else
      body << "set ylabel " << gnuplotQuote(axisLabel(yName, yUnit)) << "\n";
    body << "set xlabel " << gnuplotQuote(p == n - 1 ? xLabel : "") << "\n";
    std::vector<std::string> curves;
    for (size_t r = 0; r < runs.size(); ++r)
      for (int ci : panel.group->channels) {
        if (widths[ci] < panel.component) continue;
        std::string title = legendTitle(r, ci, compSuffix);
        curves.push_back(cat(dataRef(static_cast<int>(r)), " using 1:", firstColumn[ci] + panel.component - 1,
                             " with lines lt ", styleIndex(r, ci), " title ", gnuplotQuote(title)));
      }
    if (panel.group == &groups[0])
      for (size_t j = 0; j < spec.references.size(); ++j) {
        const ReferenceCurve& ref = spec.references[j];
        if (static_cast<int>(ref.y.size()) < panel.component) continue;
        curves.push_back(cat(dataRef(static_cast<int>(runs.size() + j)), " using 1:", panel.component + 1,
                             " with lines lt ", referenceStyle, " title ", gnuplotQuote(ref.label + compSuffix)));
      }
    std::vector<int> shownChannels;
    for (int ci : panel.group->channels)
      if (widths[ci] >= panel.component) shownChannels.push_back(ci);
    const bool empty = !panelHasPoints(spec, runs, shownChannels, panel.component, panel.group == &groups[0]);
    if (empty) body << kEmptyPanel[spec.logY];  // a fixed range and a word instead of gnuplot's error
    body << "plot " << join(curves, ", \\\n     ") << "\n";
    if (empty) body << "unset label 2\nset autoscale yfix\n";
  }
  if (n > 1) body << "unset multiplot\n";
  job.body = body.str();
  return detail::render(job, output, settings);
}

// ---- XY: the stroboscope picture ---------------------------------------------------------------

PlotResult plotXY(const XYSpec& spec, const Output& output, const GnuplotSettings& settings) {
  const std::string what = "XY plot";
  std::vector<const Run*> runs;
  for (const XYRun& r : spec.runs) runs.push_back(&r.run);
  requireRuns(runs, what);

  detail::Job job;
  job.defaultWidth = 800;
  job.defaultHeight = 800;
  job.defaultColumns = 80;
  job.defaultLines = 40;
  Box box;
  std::ostringstream body;
  std::vector<std::string> curves;
  int nextStyle = 1;
  body << "set grid lc rgb '#d0d0d0'\nset border lc rgb '#404040'\n";
  body << "set size ratio -1\n";  // equal scaling: a circle looks like a circle

  auto addData = [&](std::string content) {
    job.dataFiles.push_back(std::move(content));
    return static_cast<int>(job.dataFiles.size()) - 1;
  };

  std::string xUnit, yUnit;
  std::vector<Vec3> targets = spec.targets;  // and the runs' constant desired positions
  for (size_t ri = 0; ri < spec.runs.size(); ++ri) {
    const XYRun& xy = spec.runs[ri];
    const Run& run = xy.run;
    const int rows = requireRows(run, what);
    const Channel& path = requireChannel(run, spec.path, what);
    if (path.width < 2)
      throw PlotError(cat(what, ": channel '", spec.path, "' of run '", run.label, "' has ",
                          path.width, " component(s); the XY path needs at least 2 (x, y)"));
    checkSnapshots(xy.arm, rows, what, run.label);
    if (xUnit.empty()) xUnit = yUnit = path.unit;
    const unsigned colour = hexColour(kPalette[ri % kPaletteSize]);
    const bool manyRuns = spec.runs.size() > 1;

    // The arm at its snapshots: one block per snapshot, colour fading in with time.
    if (!xy.arm.rows.empty()) {
      std::ostringstream arm;
      const size_t ns = xy.arm.rows.size();
      for (size_t k = 0; k < ns; ++k) {
        double strength = ns == 1 ? 1.0 : 0.25 + 0.75 * static_cast<double>(k) / (ns - 1);
        unsigned c = faded(manyRuns ? colour : 0x303030, strength);
        for (const Vec3& p : xy.arm.joints[k]) {
          arm << number(p.x()) << ' ' << number(p.y()) << ' ' << c << '\n';
          box.add(p.x(), p.y());
        }
        arm << "\n";  // a blank line breaks the polyline between snapshots
      }
      int d = addData(arm.str());
      double t0 = timeAt(run, xy.arm.rows.front()), t1 = timeAt(run, xy.arm.rows.back());
      std::string title = cat(manyRuns ? run.label + ": " : std::string(), "arm at ", ns,
                              " snapshots, light to dark");
      if (std::isfinite(t0) && std::isfinite(t1))
        title += cat(" (t = ", seconds(t0), " to ", seconds(t1), " s)");
      body << lineType(nextStyle, colour, kDashes[0], 2);  // solid; the colour comes from column 3
      curves.push_back(cat(dataRef(d), " using 1:2:3 with linespoints lt ", nextStyle++,
                           " lc rgb variable pt 6 ps 1.3 title ", gnuplotQuote(title)));
      // The base, once.
      const Vec3& base = xy.arm.joints.front().front();
      int b = addData(cat(number(base.x()), ' ', number(base.y()), '\n'));
      curves.push_back(cat(dataRef(b), " using 1:2 with points pt 5 ps 1.6 lc rgb '#000000' notitle"));
    }

    // The desired path, dashed, where there is one. A constant one (a set point) is a target.
    if (!spec.desired.empty()) {
      for (const Channel& c : run.recording->channels())
        if (c.name == spec.desired && c.width >= 2) {
          Box extent;
          for (int k = 0; k < rowsOf(c); ++k) extent.add(c.data[k * c.width], c.data[k * c.width + 1]);
          if (extent.empty()) continue;
          if (extent.xmax - extent.xmin <= 1e-12 && extent.ymax - extent.ymin <= 1e-12) {
            Vec3 p(extent.xmin, extent.ymin, 0);
            bool known = std::any_of(targets.begin(), targets.end(),
                                     [&](const Vec3& t) { return (t - p).head<2>().norm() <= 1e-9; });
            if (!known) targets.push_back(p);
            continue;
          }
          int d = addData(pathData(c));
          body << lineType(nextStyle, faded(colour, 0.6), kDashes[1], 1.5);
          curves.push_back(cat(dataRef(d), " using 1:2 with lines lt ", nextStyle++, " title ",
                               gnuplotQuote(manyRuns ? run.label + ": desired path (" + c.name + ")"
                                                     : "desired path (" + c.name + ")")));
          for (int k = 0; k < rowsOf(c); ++k) box.add(c.data[k * c.width], c.data[k * c.width + 1]);
        }
    }

    // The tip's path, on top.
    int d = addData(pathData(path));
    for (int k = 0; k < rowsOf(path); ++k) box.add(path.data[k * path.width], path.data[k * path.width + 1]);
    body << lineType(nextStyle, colour, kDashes[0], 2.5);
    curves.push_back(cat(dataRef(d), " using 1:2 with lines lt ", nextStyle++, " title ",
                         gnuplotQuote(manyRuns ? run.label : "tip path (" + spec.path + ")")));
  }
  if (!targets.empty()) {
    int d = addData(targetData(targets));
    for (const Vec3& p : targets) box.add(p.x(), p.y());
    curves.push_back(cat(dataRef(d), " using 1:2 with points pt 2 ps 2.5 lw 3 lc rgb '#C00000' title ",
                         gnuplotQuote(targets.size() == 1 ? "target" : "targets")));
  }
  const Box::Ranges range = box.ranges(0.2);
  body << range.script();
  const int legendRows = static_cast<int>(curves.size());  // at most; the base has no entry
  job.defaultHeight = heightForAspect(job.defaultWidth, range.aspect(), std::min(legendRows, 12));
  if (!spec.title.empty()) body << "set title " << gnuplotQuote(spec.title) << "\n";
  body << "set xlabel " << gnuplotQuote(axisLabel("x", xUnit)) << "\n";
  body << "set ylabel " << gnuplotQuote(axisLabel("y", yUnit)) << "\n";
  body << "set key below left Left reverse vertical samplen 3 spacing 1.1 maxrows 12\n";
  body << "plot " << join(curves, ", \\\n     ") << "\n";
  job.body = body.str();
  return detail::render(job, output, settings);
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
