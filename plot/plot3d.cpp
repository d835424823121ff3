// The 3-D stroboscope picture of a spatial arm (an isometric view and top, front and side
// orthographic panels) and the orientation error of pose-task runs over time.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/orientation.hpp"
#include "plot/gnuplot.hpp"
#include "plot/plot.hpp"
#include "plot/style.hpp"

namespace osclab::plot {

using namespace detail;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegrees = 180.0 / kPi;

// Triad axes: x red, y green, z blue (the convention of RViz, Drake and MuJoCo).
constexpr unsigned kAxisColours[3] = {0xE00000, 0x00A000, 0x0040FF};
constexpr unsigned kTargetColour = 0xC00000;
constexpr double kToolFrameStrength = 0.45;  // the end effector's own triads: paler than the targets'


const char* const kAxisNames[3] = {"x", "y", "z"};

/// Axis-aligned box in 3-D that grows to include points.
struct Box3 {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  void add(const Vec3& p) {
    if (!plottable(p.x()) || !plottable(p.y()) || !plottable(p.z())) return;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool empty() const { return !(lo.x() <= hi.x()); }
  Vec3 centre() const { return empty() ? Vec3::Zero() : Vec3((lo + hi) / 2); }
  Vec3 extent() const { return empty() ? Vec3::Zero() : Vec3(hi - lo); }
};

Vec3 rowPoint(const Channel& c, int row) {
  const double* d = c.data.data() + static_cast<size_t>(row) * c.width;
  return Vec3(d[0], d[1], d[2]);
}

bool sameFrame(const Frame& a, const Frame& b) {
  return (a.p - b.p).norm() <= 1e-9 && (a.R - b.R).norm() <= 1e-9;
}

/// A run's desired channel, if it has one wide enough for a 3-D path.
const Channel* desiredChannel(const Run& run, const std::string& name) {
  if (name.empty()) return nullptr;
  for (const Channel& c : run.recording->channels())
    if (c.name == name && c.width >= 3) return &c;
  return nullptr;
}

bool isConstant(const Channel& c) {
  const int rows = rowsOf(c);
  for (int k = 1; k < rows; ++k)
    for (int i = 0; i < c.width; ++i)
      if (std::abs(c.data[k * c.width + i] - c.data[i]) > 1e-12) return false;
  return true;
}

/// Everything the picture draws, gathered from the spec once: the layout and the script both
/// need it.
struct Scene {
  struct RunPart {
    const XYRun* xy;
    const Channel* path;
    const Channel* desired;   // a moving desired path, or nullptr
    unsigned colour;
  };
  std::vector<RunPart> runs;
  std::vector<Vec3> targets;
  std::vector<Frame> frames, toolFrames;
  Box3 box;           // arm, paths, targets, frame origins
  double triad = 0;   // triad length (m)
};

Scene gather(const Plot3DSpec& spec, const std::string& what) {
  std::vector<const Run*> runs;
  for (const XYRun& r : spec.runs) runs.push_back(&r.run);
  requireRuns(runs, what);
  Scene scene;
  scene.targets = spec.targets;
  scene.frames = spec.frames;
  auto addTarget = [&](const Vec3& p) {
    bool known = std::any_of(scene.targets.begin(), scene.targets.end(),
                             [&](const Vec3& t) { return (t - p).norm() <= 1e-9; });
    if (!known) scene.targets.push_back(p);
  };
  auto addFrame = [&](const Frame& f) {
    if (!f.p.allFinite() || !f.R.allFinite()) return;
    bool known = std::any_of(scene.frames.begin(), scene.frames.end(),
                             [&](const Frame& g) { return sameFrame(f, g); });
    if (!known) scene.frames.push_back(f);
  };
  for (size_t ri = 0; ri < spec.runs.size(); ++ri) {
    const XYRun& xy = spec.runs[ri];
    const int rows = requireRows(xy.run, what);
    const Channel& path = requireChannel(xy.run, spec.path, what);
    if (path.width < 3)
      throw PlotError(cat(what, ": channel '", spec.path, "' of run '", xy.run.label, "' has ",
                          path.width, " component(s); the 3-D path needs at least 3 (x, y, z)",
                          path.width == 2 ? " (a planar arm's picture is the XY plot, plot_xy)" : ""));
    checkSnapshots(xy.arm, rows, what, xy.run.label);
    Scene::RunPart part{&xy, &path, nullptr, hexColour(kPalette[ri % kPaletteSize])};
    for (const auto& joints : xy.arm.joints)
      for (const Vec3& p : joints) scene.box.add(p);
    for (int k = 0; k < rowsOf(path); ++k) scene.box.add(rowPoint(path, k));
    if (const Channel* d = desiredChannel(xy.run, spec.desired)) {
      const bool constant = isConstant(*d);
      if (constant) addTarget(rowPoint(*d, 0));
      else part.desired = d;
      for (int k = 0; k < rowsOf(*d); ++k) scene.box.add(rowPoint(*d, k));
      // A pose: position, then the rotation vector v of R_d = exp([v]x).
      if (spec.desiredFrames && d->width == 6) {
        std::vector<int> at = constant ? std::vector<int>{0}
                              : !xy.arm.rows.empty() ? xy.arm.rows
                                                     : snapshotRows(rowsOf(*d), 5);
        for (int row : at) {
          const double* v = d->data.data() + static_cast<size_t>(row) * d->width;
          addFrame({Vec3(v[0], v[1], v[2]), expMap(Vec3(v[3], v[4], v[5]))});
        }
      }
    }
    scene.runs.push_back(part);
  }
  for (const Frame& f : spec.toolFrames)
    if (f.p.allFinite() && f.R.allFinite()) scene.toolFrames.push_back(f);
  for (const Vec3& p : scene.targets) scene.box.add(p);
  for (const Frame& f : scene.frames) scene.box.add(f.p);
  for (const Frame& f : scene.toolFrames) scene.box.add(f.p);
  const double size = std::max(scene.box.extent().maxCoeff(), 0.2);
  scene.triad = spec.triadLength > 0 ? spec.triadLength : 0.06 * size;
  for (const auto* list : {&scene.frames, &scene.toolFrames})
    for (const Frame& f : *list)
      for (int a = 0; a < 3; ++a) scene.box.add(f.p + scene.triad * f.R.col(a));
  return scene;
}

/// The legend's entries: (gnuplot style clause, title).
std::vector<std::pair<std::string, std::string>> legendEntries(const Plot3DSpec& spec, const Scene& scene) {
  std::vector<std::pair<std::string, std::string>> out;
  const bool manyRuns = scene.runs.size() > 1;
  for (const auto& r : scene.runs) {
    const std::string prefix = manyRuns ? r.xy->run.label + ": " : std::string();
    const ArmSnapshots& arm = r.xy->arm;
    if (!arm.rows.empty()) {
      double t0 = timeAt(r.xy->run, arm.rows.front()), t1 = timeAt(r.xy->run, arm.rows.back());
      const bool times = std::isfinite(t0) && std::isfinite(t1);
      std::string title = arm.rows.size() == 1
                              ? cat(prefix, "arm", times ? cat(" at t = ", seconds(t1), " s") : std::string())
                              : cat(prefix, "arm at ", arm.rows.size(), " snapshots, light to dark",
                                    times ? cat(" (t = ", seconds(t0), " to ", seconds(t1), " s)") : std::string());
      out.push_back({cat("with linespoints lw 2 pt 6 ps 1.2 lc rgb ", colourLiteral(manyRuns ? r.colour : 0x303030)), title});
    }
    out.push_back({cat("with lines lw 2.5 lc rgb ", colourLiteral(r.colour)),
                   manyRuns ? r.xy->run.label + ": tip path" : "tip path (" + spec.path + ")"});
    if (r.desired)
      out.push_back({cat("with lines lw 1.5 dt (10,6) lc rgb ", colourLiteral(faded(r.colour, 0.6))),
                     prefix + "desired path (" + r.desired->name + ")"});
  }
  if (!scene.targets.empty())
    out.push_back({cat("with points pt 2 ps 1.6 lw 2.5 lc rgb ", colourLiteral(kTargetColour)),
                   scene.targets.size() == 1 ? "target" : "targets"});
  if (!scene.frames.empty())
    out.push_back({cat("with lines lw 3 lc rgb ", colourLiteral(kAxisColours[0])),
                   cat(scene.frames.size() == 1 ? "target frame" : "target frames", " (x, y, z axes: red, green, blue)")});
  if (!scene.toolFrames.empty())
    out.push_back({cat("with lines lw 3 lc rgb ", colourLiteral(faded(kAxisColours[0], kToolFrameStrength))),
                   cat(scene.toolFrames.size() == 1 ? "end-effector frame" : "end-effector frames",
                       " (pale red, green, blue)")});
  return out;
}

constexpr int kLegendColumns = 2;
constexpr double kIsoShare = 0.58;  // of the width: the isometric view
// Orthographic panels: plot-area margins inside each panel's cell, pixels.
constexpr int kPanelLeft = 68, kPanelRight = 18, kPanelTop = 24, kPanelBottom = 50;

struct Geometry {
  int width, height;
  int titleBand, legendBand;
};

Geometry geometry(const Plot3DSpec& spec, const Output& output, int legendRows) {
  Geometry g;
  g.width = output.width > 0 ? output.width : 1200;
  g.height = output.height > 0 ? output.height : 1000;
  g.titleBand = spec.title.empty() ? 10 : 34;
  g.legendBand = 18 * legendRows + 20;
  return g;
}

int legendRowsOf(size_t entries) { return static_cast<int>((entries + kLegendColumns - 1) / kLegendColumns); }

Plot3DLayout layoutOf(const Scene& scene, const Geometry& g) {
  Plot3DLayout layout;
  layout.width = g.width;
  layout.height = g.height;
  const double drawTop = g.titleBand, drawBottom = g.height - g.legendBand;
  const double cellHeight = (drawBottom - drawTop) / 3;
  const double cellLeft = std::round(kIsoShare * g.width);
  const std::array<std::pair<int, int>, 3> axes = {{{0, 1}, {0, 2}, {1, 2}}};
  const char* const names[3] = {"top (x-y)", "front (x-z)", "side (y-z)"};
  for (int k = 0; k < 3; ++k) {
    PanelMapping m;
    m.name = names[k];
    m.horizontal = axes[k].first;
    m.vertical = axes[k].second;
    m.left = cellLeft + kPanelLeft;
    m.right = g.width - kPanelRight;
    m.top = std::round(drawTop + k * cellHeight + kPanelTop);
    m.bottom = std::round(drawTop + (k + 1) * cellHeight - kPanelBottom);
    if (m.right - m.left < 20 || m.bottom - m.top < 20)
      throw PlotError(cat("3-D picture: an image of ", g.width, " x ", g.height,
                          " pixels is too small for its four panels (try at least 800 x 700)"));
    layout.panels.push_back(m);
  }
  // One scale (metres per pixel) for the three panels, the smallest that shows everything with a
  // margin: equal scaling on both axes of each panel, and views of the same size side by side.
  const Vec3 c = scene.box.centre();
  const Vec3 span = (scene.box.extent() + Vec3::Constant(0.12 * std::max(scene.box.extent().maxCoeff(), 0.2)))
                        .cwiseMax(Vec3::Constant(0.2));
  double scale = 0;
  for (const PanelMapping& m : layout.panels)
    scale = std::max({scale, span[m.horizontal] / (m.right - m.left), span[m.vertical] / (m.bottom - m.top)});
  for (PanelMapping& m : layout.panels) {
    const double hw = scale * (m.right - m.left) / 2, vh = scale * (m.bottom - m.top) / 2;
    m.h0 = c[m.horizontal] - hw;
    m.h1 = c[m.horizontal] + hw;
    m.v0 = c[m.vertical] - vh;
    m.v1 = c[m.vertical] + vh;
  }
  return layout;
}

/// A pixel position as a gnuplot screen coordinate (0 at the left / bottom, 1 at the right / top).
std::string screenX(double px, int width) { return number(px / width); }
std::string screenY(double py, int height) { return number(1.0 - py / height); }

std::string margins(double left, double right, double top, double bottom, int w, int h) {
  return cat("set lmargin at screen ", screenX(left, w), "\nset rmargin at screen ", screenX(right, w),
             "\nset tmargin at screen ", screenY(top, h), "\nset bmargin at screen ", screenY(bottom, h), "\n");
}

/// A curve of the picture: its data file, how to read its columns, its style. Columns: 1-3 the
/// point, then per kind: arm 4 = colour; triads 4-6 = the axis vector, 7 = colour.
struct Curve3D {
  int data;
  enum Kind { Points, Coloured, Vectors } kind;
  std::string style;
};

/// The data files of a 3-D picture and its curves in drawing order.
struct Scene3DCurves {
  detail::Job job;
  std::vector<Curve3D> curves;

  int addData(std::string content) {
    job.dataFiles.push_back(std::move(content));
    return static_cast<int>(job.dataFiles.size()) - 1;
  }
};

std::string xyzLine(const Vec3& p) { return cat(number(p.x()), ' ', number(p.y()), ' ', number(p.z()), '\n'); }

/// A channel's rows as "x y z" lines.
std::string pathPoints(const Channel& c) {
  std::ostringstream os;
  for (int k = 0; k < rowsOf(c); ++k) os << xyzLine(rowPoint(c, k));
  return os.str();
}

/// The arm at its snapshots (one data block each, the colour fading in with time), then the base.
void addArmCurves(Scene3DCurves& out, const Scene::RunPart& r, bool manyRuns) {
  const ArmSnapshots& arm = r.xy->arm;
  std::ostringstream os;
  const size_t ns = arm.rows.size();
  for (size_t k = 0; k < ns; ++k) {
    double strength = ns == 1 ? 1.0 : 0.25 + 0.75 * static_cast<double>(k) / (ns - 1);
    unsigned c = faded(manyRuns ? r.colour : 0x303030, strength);
    for (const Vec3& p : arm.joints[k])
      os << number(p.x()) << ' ' << number(p.y()) << ' ' << number(p.z()) << ' ' << c << '\n';
    os << "\n\n";  // a new data block: no link drawn between snapshots
  }
  out.curves.push_back({out.addData(os.str()), Curve3D::Coloured, "with linespoints lw 2 pt 6 ps 1.2 lc rgb variable"});
  out.curves.push_back({out.addData(xyzLine(arm.joints.front().front())), Curve3D::Points,
                        "with points pt 5 ps 1.5 lc rgb '#000000'"});
}

/// Each frame's three axes as vectors of the scene's triad length, x red, y green, z blue.
Curve3D triadCurve(Scene3DCurves& out, const Scene& scene, const std::vector<Frame>& list, double strength) {
  std::ostringstream os;
  for (const Frame& f : list)
    for (int a = 0; a < 3; ++a) {
      Vec3 d = scene.triad * f.R.col(a);
      os << number(f.p.x()) << ' ' << number(f.p.y()) << ' ' << number(f.p.z()) << ' ' << number(d.x()) << ' '
         << number(d.y()) << ' ' << number(d.z()) << ' ' << faded(kAxisColours[a], strength) << '\n';
    }
  return Curve3D{out.addData(os.str()), Curve3D::Vectors, "with vectors nohead lw 2.5 lc rgb variable"};
}

/// The curves in drawing order: the end effector's (pale) triads under the arm, whose last
/// link they often lie along; each run's arm and desired path; the targets' triads; the tip
/// paths over the triads along them; the targets on top.
Scene3DCurves sceneCurves(const Scene& scene) {
  Scene3DCurves out;
  std::vector<Curve3D> tipPaths;
  const bool manyRuns = scene.runs.size() > 1;
  for (const auto& r : scene.runs) {
    if (!r.xy->arm.rows.empty()) addArmCurves(out, r, manyRuns);
    if (r.desired)
      out.curves.push_back({out.addData(pathPoints(*r.desired)), Curve3D::Points,
                            cat("with lines lw 1.5 dt (10,6) lc rgb ", colourLiteral(faded(r.colour, 0.6)))});
    tipPaths.push_back({out.addData(pathPoints(*r.path)), Curve3D::Points,
                        cat("with lines lw 2.5 lc rgb ", colourLiteral(r.colour))});
  }
  if (!scene.toolFrames.empty())
    out.curves.insert(out.curves.begin(), triadCurve(out, scene, scene.toolFrames, kToolFrameStrength));
  if (!scene.frames.empty()) out.curves.push_back(triadCurve(out, scene, scene.frames, 1.0));
  out.curves.insert(out.curves.end(), tipPaths.begin(), tipPaths.end());
  if (!scene.targets.empty()) {
    std::ostringstream os;
    for (const Vec3& p : scene.targets) os << xyzLine(p);
    out.curves.push_back({out.addData(os.str()), Curve3D::Points,
                          cat("with points pt 2 ps 1.6 lw 2.5 lc rgb ", colourLiteral(kTargetColour))});
  }
  return out;
}

/// The columns of a curve in a view: the coordinates `axes` (0-based) of the point.
std::string viewColumns(const Curve3D& c, const std::vector<int>& axes) {
  std::vector<std::string> cols;
  for (int a : axes) cols.push_back(cat(a + 1));
  if (c.kind == Curve3D::Coloured) cols.push_back("4");
  if (c.kind == Curve3D::Vectors) {
    for (int a : axes) cols.push_back(cat(a + 4));
    cols.push_back("7");
  }
  return join(cols, ":");
}

/// `command` ("plot" or "splot") of every curve in the view of `axes`.
std::string plotLine(const std::vector<Curve3D>& curves, const char* command, const std::vector<int>& axes) {
  std::vector<std::string> items;
  for (const Curve3D& c : curves)
    items.push_back(cat(dataRef(c.data), " using ", viewColumns(c, axes), " ", c.style, " notitle"));
  return cat(command, " ", join(items, ", \\\n     "), "\n");
}

/// The isometric view: from the direction (1, 1, 1)-ish (x towards the viewer on the left, y
/// on the right, z up), all axes to one scale in a cube around the scene. (splot ignores
/// margins: its panel is set by origin and size.)
std::string isometricPanel(const Scene& scene, const Geometry& g, const std::vector<Curve3D>& curves) {
  const int h = g.height;
  const Vec3 c = scene.box.centre();
  const double half = 0.5 * std::max(scene.box.extent().maxCoeff(), 0.2) * 1.06;
  std::ostringstream body;
  body << "set origin 0, " << screenY(g.height - g.legendBand, h) << "\nset size " << number(kIsoShare) << ", "
       << number(static_cast<double>(g.height - g.legendBand - g.titleBand) / h) << "\n";
  body << "set view 60, 135, 1.05\nset view equal xyz\nset xyplane at " << number(c.z() - half) << "\n";
  const char* axisName[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    body << "set " << axisName[a] << "range [" << number(c[a] - half) << ":" << number(c[a] + half) << "]\n";
  body << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset zlabel 'z [m]' rotate parallel\n";
  body << "set grid xtics ytics ztics\nset border 4095 lc rgb '#a0a0a0'\n";
  body << "set title 'isometric view' offset 0, -1\n";
  body << plotLine(curves, "splot", {0, 1, 2});
  return body.str();
}

/// The three orthographic panels, at the layout's one scale.
std::string orthographicPanels(const Plot3DLayout& layout, const Geometry& g, const std::vector<Curve3D>& curves) {
  std::ostringstream body;
  body << "set origin 0, 0\nset size 1, 1\n";
  body << "set border 15 lc rgb '#404040'\nset grid xtics ytics\nunset zlabel\nset tics out\n";
  for (const PanelMapping& m : layout.panels) {
    body << margins(m.left, m.right, m.top, m.bottom, g.width, g.height);
    body << "set title " << gnuplotQuote(m.name) << " offset 0, -0.6\n";
    body << "set xrange [" << number(m.h0) << ":" << number(m.h1) << "]\nset yrange [" << number(m.v0) << ":"
         << number(m.v1) << "]\n";
    body << "set xlabel '" << kAxisNames[m.horizontal] << " [m]' offset 0, 0.3\nset ylabel '" << kAxisNames[m.vertical]
         << " [m]' offset 1, 0\n";
    body << plotLine(curves, "plot", {m.horizontal, m.vertical});
  }
  return body.str();
}

/// The legend: an empty plot whose key lists every kind of curve once.
std::string legendPanel(const std::vector<std::pair<std::string, std::string>>& legend, const Geometry& g) {
  std::ostringstream body;
  body << "unset title\nunset xlabel\nunset ylabel\nunset tics\nunset grid\nunset border\n";
  body << margins(10, g.width - 10, g.height - g.legendBand + 4, g.height - 4, g.width, g.height);
  body << "set xrange [0:1]\nset yrange [0:1]\n";
  body << "set key inside left top Left reverse vertical samplen 3 spacing 1.1 maxrows "
       << legendRowsOf(legend.size()) << " width 2\n";
  // (A plot of key entries alone trips an assertion in gnuplot 5.4: one invisible curve first.)
  std::vector<std::string> keys = {"-1 with lines lc rgb 'white' notitle"};
  for (const auto& [style, title] : legend) keys.push_back(cat("keyentry ", style, " title ", gnuplotQuote(title)));
  body << "plot " << join(keys, ", \\\n     ") << "\n";
  return body.str();
}

}  // namespace

Plot3DLayout plot3DLayout(const Plot3DSpec& spec, const Output& output) {
  const std::string what = "3-D picture";
  Scene scene = gather(spec, what);
  return layoutOf(scene, geometry(spec, output, legendRowsOf(legendEntries(spec, scene).size())));
}

/// The picture: each data file is drawn in all four panels, picking its columns per view.
PlotResult plot3D(const Plot3DSpec& spec, const Output& output, const GnuplotSettings& settings) {
  const std::string what = "3-D picture";
  if (output.terminal)
    throw PlotError(cat(what, ": needs an image file (.png, .svg or .pdf); the terminal cannot show its four views"));
  Scene scene = gather(spec, what);
  const auto legend = legendEntries(spec, scene);
  const Geometry g = geometry(spec, output, legendRowsOf(legend.size()));
  const Plot3DLayout layout = layoutOf(scene, g);

  Scene3DCurves drawn = sceneCurves(scene);
  drawn.job.defaultWidth = g.width;
  drawn.job.defaultHeight = g.height;
  std::ostringstream body;
  body << "set multiplot\n";
  if (!spec.title.empty())
    body << "set label 100 " << gnuplotQuote(spec.title) << " at screen 0.5, screen "
         << screenY(g.titleBand * 0.55, g.height) << " center font ',13'\n";
  body << "set border lc rgb '#404040'\nset grid lc rgb '#d0d0d0'\nunset key\n";
  body << isometricPanel(scene, g, drawn.curves) << orthographicPanels(layout, g, drawn.curves)
       << legendPanel(legend, g);
  body << "unset multiplot\n";
  drawn.job.body = body.str();
  return detail::render(drawn.job, output, settings);
}

// ---- Orientation error over time ---------------------------------------------------------------

OrientationErrorSeries orientationErrorSeries(const Run& run, const std::string& channel) {
  const std::string what = "orientation-error plot";
  requireRuns({&run}, what);
  const int rows = requireRows(run, what);
  bool found = false;
  for (const Channel& c : run.recording->channels()) found = found || c.name == channel;
  if (!found)
    throw PlotError(cat(what, ": run '", run.label, "' has no channel '", channel,
                        "' (a run records its error 'e' only when it follows a trajectory)"));
  const Channel& e = requireChannel(run, channel, what);
  const bool jointError = e.units.empty() && e.unit == "rad";  // a joint trajectory's e on a 6-joint arm
  const bool pose = e.width == 6 && !jointError && (e.units.size() != 6 || e.units[3] == "rad");
  if (!pose) {
    std::string found = e.width == 6 && jointError
                            ? cat("6 components in rad: a joint-space error (the run followed a joint trajectory)")
                            : cat(e.width, " component(s)");
    throw PlotError(cat(what, ": run '", run.label, "': channel '", channel, "' has ", found,
                        "; the orientation error needs a pose task's error (3 position rows, then the rotation "
                        "vector): simulate an arm with task = \"pose\" following a pose target or pose_trajectory"));
  }
  OrientationErrorSeries s;
  const Channel* t = nullptr;
  for (const Channel& c : run.recording->channels())
    if (c.name == "t" && c.width == 1) t = &c;
  for (int k = 0; k < std::min(rows, rowsOf(e)); ++k) {
    const double* d = e.data.data() + static_cast<size_t>(k) * 6;
    Vec3 v = kDegrees * Vec3(d[3], d[4], d[5]);
    s.t.push_back(t && k < rowsOf(*t) ? t->data[k] : k);
    s.components.push_back(v);
    s.angle.push_back(v.norm());
  }
  return s;
}

/// Angle |e_R| in one panel; the components of e_R in one panel (one run: red, green, blue like
/// the triads) or one panel each (several runs, a colour per run).
PlotResult plotOrientationError(const OrientationErrorSpec& spec, const Output& output,
                                const GnuplotSettings& settings) {
  const std::string what = "orientation-error plot";
  std::vector<const Run*> runs;
  for (const Run& r : spec.runs) runs.push_back(&r);
  requireRuns(runs, what);
  detail::Job job;
  for (const Run& r : spec.runs) {
    OrientationErrorSeries s = orientationErrorSeries(r, spec.channel);
    std::ostringstream os;
    for (size_t k = 0; k < s.t.size(); ++k)
      os << number(s.t[k]) << ' ' << number(s.angle[k]) << ' ' << number(s.components[k].x()) << ' '
         << number(s.components[k].y()) << ' ' << number(s.components[k].z()) << '\n';
    job.dataFiles.push_back(os.str());
  }
  const bool manyRuns = spec.runs.size() > 1;
  const int panels = manyRuns ? 4 : 2;
  job.defaultHeight = 60 + 260 * panels;
  job.defaultLines = 4 + 16 * panels;
  size_t longest = std::string("angle of the error").size();  // the legend's longest title
  if (manyRuns) {
    longest = 0;
    for (const Run& r : spec.runs) longest = std::max(longest, r.label.size());
  }

  std::ostringstream body;
  body << "set grid lc rgb '#d0d0d0'\nset border lc rgb '#404040'\n";
  body << "set autoscale xfix\nset offsets 0, 0, graph 0.06, graph 0.06\n";
  body << "set multiplot layout " << panels << ",1";
  if (!spec.title.empty()) body << " title " << gnuplotQuote(spec.title);
  body << "\n";
  const double legendChars = output.terminal ? longest + 12.0 : 0.8 * longest + 11.0;
  body << "set lmargin 12\nset rmargin " << std::lround(std::min(legendChars, 60.0)) << "\n";
  body << "set key outside right top vertical Left reverse samplen 3 spacing 1.1\n";
  auto runStyle = [&](size_t r) {
    return cat("lw 2 lc rgb ", colourLiteral(hexColour(kPalette[r % kPaletteSize])));
  };
  auto label = [&](const std::string& text, bool last) {
    std::ostringstream os;
    if (output.terminal)
      os << "set ylabel ''\nset label 1 " << gnuplotQuote(text) << " at graph 0, graph 1 left offset -2, 1\n";
    else
      os << "set ylabel " << gnuplotQuote(text) << "\n";
    os << "set xlabel " << gnuplotQuote(last ? "t [s]" : "") << "\n";
    return os.str();
  };
  // The angle: never negative, so the axis starts at 0.
  body << label("angle |e_R| [deg]", false) << "set yrange [0:*]\nset offsets 0, 0, graph 0.06, 0\n";
  std::vector<std::string> items;
  for (size_t r = 0; r < spec.runs.size(); ++r)
    items.push_back(cat(dataRef(static_cast<int>(r)), " using 1:2 with lines ", runStyle(r), " title ",
                        gnuplotQuote(manyRuns ? spec.runs[r].label : "angle of the error")));
  body << "plot " << join(items, ", \\\n     ") << "\n";
  body << "set yrange [*:*]\nset offsets 0, 0, graph 0.06, graph 0.06\n";
  if (!manyRuns) {
    body << label(cat("rotation vector e_R [deg]"), true);
    items.clear();
    for (int a = 0; a < 3; ++a)
      items.push_back(cat(dataRef(0), " using 1:", a + 3, " with lines lw 2 lc rgb ", colourLiteral(kAxisColours[a]),
                          " title ", gnuplotQuote(cat("e_R ", kAxisNames[a]))));
    body << "plot " << join(items, ", \\\n     ") << "\n";
  } else {
    for (int a = 0; a < 3; ++a) {
      body << label(cat("e_R ", kAxisNames[a], " [deg]"), a == 2);
      items.clear();
      for (size_t r = 0; r < spec.runs.size(); ++r)
        items.push_back(cat(dataRef(static_cast<int>(r)), " using 1:", a + 3, " with lines ", runStyle(r),
                            " title ", gnuplotQuote(spec.runs[r].label)));
      body << "plot " << join(items, ", \\\n     ") << "\n";
    }
  }
  body << "unset multiplot\n";
  job.body = body.str();
  return detail::render(job, output, settings);
}

}  // namespace osclab::plot
