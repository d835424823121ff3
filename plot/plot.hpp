// Plots of recorded runs, drawn by gnuplot: time series, the tip's XY path with the arm drawn at
// snapshots (the stroboscope picture), its 3-D counterpart for spatial arms (isometric, top,
// front and side views with target frames), the orientation error of pose tasks, overlays of several runs, an animated GIF of the arm, and
// a text plot for the terminal. Plain C++: no Lua, no Simbody, no Model. Whoever draws an arm
// computes its joint positions (Model::jointPositions) and passes them in as plain vectors.
//
// gnuplot runs as a child process (no shell) on a script and data files in a private temporary
// folder; the image is then copied to its destination whole or not at all. When gnuplot is
// missing, every render function returns a Skipped result instead of failing, so a lab still
// completes and writes its CSVs.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/recording.hpp"
#include "engine/types.hpp"

namespace osclab::plot {

/// Bad plot input (unknown channel, extension, empty run list, ...) or a gnuplot failure
/// (its stderr is in the message). A missing gnuplot is not an error: see PlotResult::Skipped.
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlotResult {
  enum class Status { Written, Skipped };
  Status status = Status::Written;
  std::string path;    // the file written (file outputs)
  std::string text;    // the plot as text (terminal outputs)
  std::string reason;  // Skipped: "skipped: gnuplot not found (install gnuplot-nox)" and more detail

  bool written() const { return status == Status::Written; }
};

/// Where gnuplot is and how long it may take.
struct GnuplotSettings {
  /// Empty: $OSCLAB_GNUPLOT if set, else `gnuplot` on $PATH. A name without '/' is searched on
  /// $PATH; a path must be an executable file. Either way, not found means Skipped.
  std::string executable;
  /// A gnuplot still running after this long is killed and the plot is an error.
  /// Default: $OSCLAB_GNUPLOT_TIMEOUT seconds if set, else 60.
  double timeoutSeconds = 0;
};

/// The gnuplot executable `settings` resolve to, or "" with *whyNot set to the Skipped reason.
std::string findGnuplot(const GnuplotSettings& settings, std::string* whyNot);

/// Where a plot goes. A file's format follows its extension: .png (pngcairo when gnuplot has
/// it, else libgd png), .svg, .pdf (pdfcairo); animations: .gif. The terminal output renders
/// with gnuplot's dumb terminal and returns the text in PlotResult::text.
struct Output {
  std::string file;       // destination path; ignored when terminal is true
  bool terminal = false;
  int width = 0;          // pixels for images (PDF: 150 px per inch), characters for terminal; 0: default
  int height = 0;         // pixels / lines; 0: default (grows with the number of panels)

  static Output toFile(std::string path, int width = 0, int height = 0) {
    Output o;
    o.file = std::move(path);
    o.width = width;
    o.height = height;
    return o;
  }
  static Output toTerminal(int columns = 0, int lines = 0) {
    Output o;
    o.terminal = true;
    o.width = columns;
    o.height = lines;
    return o;
  }
};

/// One recorded run and the name it has in legends.
struct Run {
  std::string label;
  const Recording* recording = nullptr;  // not owned; must outlive the render call
};

/// A curve given by its values rather than recorded by a run (a closed form to compare a run
/// with), drawn black and dashed over the first channel's panels: y[c] is component c + 1 at
/// the abscissae t, drawn in that component's panel.
struct ReferenceCurve {
  std::string label;
  std::vector<double> t;
  std::vector<std::vector<double>> y;  // one per component, each of t's size
};

/// Time series: channels against time (or another width-1 channel), for one or several runs.
/// Panels: channels are grouped by unit (in order of first appearance) and each group gets one
/// panel per component, so {"q", "q_d"} on a two-link arm gives panels q[1] and q[2], each
/// showing q against q_d. Colours tell runs apart (or channels, for a single run); dashes tell
/// channels apart (with a single run, desired channels "*_d" are dashed).
struct TimeSeriesSpec {
  std::vector<Run> runs;
  std::vector<std::string> channels;  // e.g. {"q", "q_d"}; each run must record all of them
  std::vector<int> components;        // 1-based components to show; empty: all
  std::string x = "t";                // abscissa channel (width 1)
  std::string title;
  /// A logarithmic value axis (condition numbers, errors over decades); values <= 0 are left out.
  bool logY = false;
  std::vector<ReferenceCurve> references = {};  // curves given by values, drawn dashed (plots.md)
};

/// The arm's joint positions at some recorded samples: joints[k] belongs to sample rows[k]
/// (0-based row of the recording), base first and the end-effector point last, as
/// Model::jointPositions returns them. Only x and y are drawn (planar arms move in x-y).
struct ArmSnapshots {
  std::vector<int> rows;
  std::vector<std::vector<Vec3>> joints;
};

/// `count` rows evenly spread over [0, rows-1], first and last included (fewer if rows < count).
std::vector<int> snapshotRows(int rows, int count);

struct XYRun {
  Run run;
  ArmSnapshots arm;  // may be empty: then only the path is drawn
};

/// The stroboscope picture: the tip's path in the plane (from channel `path`, components 1 and
/// 2), the arm at its snapshots (links as lines, joints as circles, fading in from light to
/// dark with time), the desired path dashed if the run recorded `desired` (a constant one, a
/// set point, is marked as a target instead), the targets marked with crosses, with equal
/// scaling on both axes. Several runs overlay in different colours.
struct XYSpec {
  std::vector<XYRun> runs;
  std::vector<Vec3> targets;     // marked with a cross (x, y used)
  std::string path = "x";        // tip position channel (width >= 2)
  std::string desired = "x_d";   // drawn dashed when a run has it; "" to leave it out
  std::string title;
};

/// An animated GIF of one run's arm: one frame per snapshot row (bounded by the caller, e.g.
/// 100), the tip's trail up to that frame, the targets, and the time in the title. The frame
/// delay follows the recorded time so the animation plays at about real speed. An arm that
/// leaves the x-y plane (a 3-component path and joints off z = 0) is drawn in the isometric
/// view of plot3D, in a cube with equal axes, instead of the plane.
struct AnimationSpec {
  Run run;
  ArmSnapshots frames;
  std::vector<Vec3> targets;
  std::string path = "x";
  std::string title;
};

/// A coordinate frame to draw as a small axis triad: origin p and rotation R, whose columns are
/// the frame's x, y, z axes in ground (drawn red, green, blue).
struct Frame {
  Vec3 p = Vec3::Zero();
  Mat3 R = Mat3::Identity();
};

/// The 3-D stroboscope picture of a spatial arm (z up): an isometric view, the largest panel,
/// and three orthographic panels, top (x-y), front (x-z) and side (y-z), all at one scale and
/// each with equal scaling on its axes. In every panel: the arm at its snapshots (links as lines,
/// joints as circles, light to dark with time), the tip's path (channel `path`, components 1-3),
/// the desired path dashed (a constant one is marked as a target), targets as crosses and frames
/// as axis triads. Several runs overlay in different colours; the legend is below the panels.
struct Plot3DSpec {
  std::vector<XYRun> runs;       // the arm's joint positions as 3-D points
  std::vector<Vec3> targets;     // marked with a cross
  std::vector<Frame> frames;     // drawn as triads, e.g. target poses
  std::string path = "x";        // tip position channel (width >= 3)
  std::string desired = "x_d";   // drawn dashed when a run has it; "" to leave it out
  /// When the desired channel is a pose (6 components: position, rotation vector v), also draw
  /// the desired frame R_d = exp([v]x) at each snapshot row (once for a set point).
  bool desiredFrames = true;
  /// The end effector's own frames (e.g. at the last snapshot), drawn as triads in pale red,
  /// green and blue beside the target frames: the angle between the two is the orientation error.
  std::vector<Frame> toolFrames;
  double triadLength = 0;        // metres; 0: 6% of the picture's largest extent
  std::string title;
};

/// Where one orthographic panel of the 3-D picture sits on the image and what it shows, so that
/// a point's pixel is known: pixel = left + (p[h] - h0) / (h1 - h0) (right - left), and
/// likewise vertically, with image rows counted from the top.
struct PanelMapping {
  std::string name;          // "top (x-y)", "front (x-z)", "side (y-z)"
  int horizontal = 0, vertical = 1;  // the coordinates shown: 0 x, 1 y, 2 z
  double left = 0, right = 0, top = 0, bottom = 0;  // the plot area in pixels
  double h0 = 0, h1 = 0, v0 = 0, v1 = 0;             // its data ranges (metres)
  /// The pixel (column, row) where gnuplot draws point p.
  std::pair<double, double> pixelOf(const Vec3& p) const {
    return {left + (p[horizontal] - h0) / (h1 - h0) * (right - left),
            bottom - (p[vertical] - v0) / (v1 - v0) * (bottom - top)};
  }
};

struct Plot3DLayout {
  int width = 0, height = 0;          // the image
  std::vector<PanelMapping> panels;   // top, front, side
};

/// The layout plot3D uses for `spec` on `output`: image size, panel rectangles and ranges.
Plot3DLayout plot3DLayout(const Plot3DSpec& spec, const Output& output);

/// The orientation error of pose-task runs over time: the angle |e_R| in degrees, and the
/// three components of the rotation vector e_R (rows 4-6 of the error channel, a pose task's
/// log(R_d R^T)^vee) in degrees. Runs without orientation rows are an error naming the run.
struct OrientationErrorSpec {
  std::vector<Run> runs;
  std::string channel = "e";  // a pose task's error: 3 position rows, then the rotation vector
  std::string title;
};

/// The angle |e_R| (deg) and the components of e_R (deg) of one run, row by row.
struct OrientationErrorSeries {
  std::vector<double> t, angle;
  std::vector<Vec3> components;
};
/// Reads rows 4-6 of `channel` of `run` (throws PlotError when it is not a pose task's error).
OrientationErrorSeries orientationErrorSeries(const Run& run, const std::string& channel = "e");

/// Upper bound on animation frames (GIF size and gnuplot time grow with it).
constexpr int kMaxAnimationFrames = 1000;

PlotResult plotTimeSeries(const TimeSeriesSpec& spec, const Output& output,
                          const GnuplotSettings& settings = {});
PlotResult plotXY(const XYSpec& spec, const Output& output, const GnuplotSettings& settings = {});
/// Image files only (.png, .svg, .pdf): the four panels need pixels.
PlotResult plot3D(const Plot3DSpec& spec, const Output& output, const GnuplotSettings& settings = {});
PlotResult plotOrientationError(const OrientationErrorSpec& spec, const Output& output,
                                const GnuplotSettings& settings = {});
/// `output` must be a .gif file.
PlotResult animateArm(const AnimationSpec& spec, const Output& output,
                      const GnuplotSettings& settings = {});

/// Quotes `text` as a gnuplot single-quoted string (no escapes, no substitution inside): quotes
/// doubled, control characters (newlines, tabs, ...) replaced by spaces.
std::string gnuplotQuote(const std::string& text);

}  // namespace osclab::plot
