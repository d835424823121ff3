// The gnuplot driver: every output kind from a synthetic recording, checked to be a valid file by
// an independent reader of its format (PNG chunks, an XML well-formedness parser, the PDF header,
// the GIF block structure), and the failure modes: gnuplot missing, failing, hanging; bad input.
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formats.hpp"
#include "plot/plot.hpp"

namespace fs = std::filesystem;
using namespace osclab;
using namespace osclab::plot;
using Catch::Matchers::Contains;
using namespace osclab::test;

namespace {

// ---- A synthetic two-link run (l1 = l2 = 1), with its forward kinematics in closed form -------

std::vector<Vec3> twoLinkJoints(double q1, double q2) {
  Vec3 elbow(std::cos(q1), std::sin(q1), 0);
  Vec3 tip = elbow + Vec3(std::cos(q1 + q2), std::sin(q1 + q2), 0);
  return {Vec3::Zero(), elbow, tip};
}

/// q(t) approaching q_d = (1, 0.8) like a damped second-order system, the tip x from q.
Recording syntheticRun(double damping, int rows = 201, double duration = 2.0) {
  Recording r;
  r.addChannel("t", "s", 1);
  r.addChannel("q", "rad", 2);
  r.addChannel("q_d", "rad", 2);
  r.addChannel("tau", "N m", 2);
  r.addChannel("x", "m", 2);
  r.addChannel("x_d", "m", 2);
  const Vec qd(Vec::Constant(2, 0.0)), q0 = (Vec(2) << 0.2, 1.6).finished(),
            qTarget = (Vec(2) << 1.0, 0.8).finished();
  (void)qd;
  for (int k = 0; k < rows; ++k) {
    double t = duration * k / (rows - 1);
    double s = std::exp(-damping * 3 * t) * std::cos(4 * t);
    Vec q = qTarget + (q0 - qTarget) * s;
    auto j = twoLinkJoints(q(0), q(1));
    auto jd = twoLinkJoints(qTarget(0), qTarget(1));
    auto push = [&](const char* name, std::initializer_list<double> v) {
      auto& d = r.channel(name).data;
      d.insert(d.end(), v);
    };
    push("t", {t});
    push("q", {q(0), q(1)});
    push("q_d", {qTarget(0), qTarget(1)});
    push("tau", {10 * (qTarget(0) - q(0)), 10 * (qTarget(1) - q(1))});
    push("x", {j[2].x(), j[2].y()});
    push("x_d", {jd[2].x(), jd[2].y()});
  }
  return r;
}

ArmSnapshots snapshotsOf(const Recording& r, int count) {
  ArmSnapshots s;
  s.rows = snapshotRows(r.rows(), count);
  const Channel& q = r.channel("q");
  for (int row : s.rows) s.joints.push_back(twoLinkJoints(q.data[2 * row], q.data[2 * row + 1]));
  return s;
}

/// A fresh, empty folder for one test's outputs, under the working directory (the build folder
/// under ctest), kept after the run so that the images can be looked at.
fs::path freshDir(const std::string& name) {
  fs::path d = fs::current_path() / "plot_test_output" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

bool haveGnuplot() {
  std::string why;
  return !findGnuplot({}, &why).empty();
}

/// A fake gnuplot: a shell script with the given body, made executable.
std::string fakeGnuplot(const fs::path& dir, const std::string& body) {
  fs::path p = dir / "fake-gnuplot";
  std::ofstream(p) << "#!/bin/sh\n" << body << "\n";
  ::chmod(p.c_str(), 0755);
  return p.string();
}

}  // namespace

TEST_CASE("the format readers of this test accept and reject what they should", "[plot]") {
  std::string err;
  CHECK(xmlRoot("<?xml version=\"1.0\"?>\n<!DOCTYPE svg [<!ENTITY a 'b'>]>\n<svg a='1'><g/><!-- c --></svg>", &err) == "svg");
  CHECK(xmlRoot("<svg><g></svg>", &err).empty());
  CHECK(xmlRoot("<svg a=1></svg>", &err).empty());
  CHECK_FALSE(readPng("not a png").valid);
  CHECK(gifFrames("GIF87a....") == -1);
}

TEST_CASE("snapshotRows spreads snapshots evenly, first and last included", "[plot]") {
  CHECK(snapshotRows(101, 5) == std::vector<int>{0, 25, 50, 75, 100});
  CHECK(snapshotRows(3, 10) == std::vector<int>{0, 1, 2});
  CHECK(snapshotRows(10, 1) == std::vector<int>{9});
  CHECK(snapshotRows(0, 4).empty());
}

TEST_CASE("gnuplotQuote makes any text one literal single-quoted string", "[plot]") {
  CHECK(gnuplotQuote("it's") == "'it''s'");
  CHECK(gnuplotQuote("a\nb\tc") == "'a b c'");
  CHECK(gnuplotQuote("`rm -rf /` @x \\n") == "'`rm -rf /` @x \\n'");
}

TEST_CASE("a missing gnuplot skips the plot instead of failing", "[plot]") {
  Recording r = syntheticRun(0.5);
  TimeSeriesSpec spec{{{"pd", &r}}, {"q", "q_d"}, {}, "t", "q"};
  fs::path dir = freshDir("missing");

  SECTION("an executable that does not exist") {
    PlotResult res = plotTimeSeries(spec, Output::toFile((dir / "q.png").string()),
                                    GnuplotSettings{"/nonexistent/gnuplot", 5});
    CHECK(res.status == PlotResult::Status::Skipped);
    CHECK_THAT(res.reason, Contains("skipped: gnuplot not found (install gnuplot-nox)"));
    CHECK_THAT(res.reason, Contains("/nonexistent/gnuplot"));
  }
  SECTION("OSCLAB_GNUPLOT pointing nowhere") {
    ::setenv("OSCLAB_GNUPLOT", (dir / "nowhere").c_str(), 1);
    PlotResult res = plotTimeSeries(spec, Output::toTerminal());
    ::unsetenv("OSCLAB_GNUPLOT");
    CHECK(res.status == PlotResult::Status::Skipped);
    CHECK_THAT(res.reason, Contains("OSCLAB_GNUPLOT"));
  }
  SECTION("no gnuplot on PATH") {
    std::string oldPath = std::getenv("PATH") ? std::getenv("PATH") : "";
    ::setenv("PATH", dir.c_str(), 1);
    PlotResult res = plotTimeSeries(spec, Output::toFile((dir / "q.svg").string()));
    ::setenv("PATH", oldPath.c_str(), 1);
    CHECK(res.status == PlotResult::Status::Skipped);
    CHECK_THAT(res.reason, Contains("PATH"));
  }
  CHECK(fs::is_empty(dir));
}

TEST_CASE("bad plot input is a clear error, whether gnuplot is there or not", "[plot]") {
  Recording r = syntheticRun(0.5);
  fs::path dir = freshDir("bad");
  GnuplotSettings none{"/nonexistent/gnuplot", 5};
  TimeSeriesSpec spec{{{"pd", &r}}, {"q"}, {}, "t", ""};
  CHECK_THROWS_WITH(plotTimeSeries(spec, Output::toFile((dir / "q.jpg").string()), none),
                    Contains("unsupported extension '.jpg' (expected .png, .svg or .pdf)"));
  CHECK_THROWS_WITH(plotTimeSeries(spec, Output::toFile((dir / "q").string()), none),
                    Contains("unsupported extension ''"));
  spec.channels = {"q", "qdd"};
  CHECK_THROWS_WITH(plotTimeSeries(spec, Output::toTerminal(), none),
                    Contains("run 'pd' has no channel 'qdd' (it has: t, q, q_d, tau, x, x_d)"));
  spec.channels = {"q"};
  spec.components = {3};
  CHECK_THROWS_WITH(plotTimeSeries(spec, Output::toTerminal(), none), Contains("component 3"));
  CHECK_THROWS_WITH(plotTimeSeries(TimeSeriesSpec{}, Output::toTerminal(), none), Contains("no runs"));

  AnimationSpec anim{{"pd", &r}, snapshotsOf(r, 5), {}, "x", ""};
  CHECK_THROWS_WITH(animateArm(anim, Output::toFile((dir / "arm.png").string()), none),
                    Contains("unsupported extension '.png' (expected .gif)"));
  anim.frames.rows.back() = 5000;
  CHECK_THROWS_WITH(animateArm(anim, Output::toFile((dir / "arm.gif").string()), none),
                    Contains("snapshot row 5000 outside the recording's rows 0..200"));

  XYSpec xy{{{{"pd", &r}, {}}}, {}, "t", "", ""};
  CHECK_THROWS_WITH(plotXY(xy, Output::toTerminal(), none),
                    Contains("channel 't' of run 'pd' has 1 component(s); the XY path needs at least 2"));
  CHECK(fs::is_empty(dir));
}

TEST_CASE("gnuplot failing or hanging is an error, and leaves no file behind", "[plot]") {
  Recording r = syntheticRun(0.5);
  TimeSeriesSpec spec{{{"pd", &r}}, {"q"}, {}, "t", "q"};
  fs::path tools = freshDir("fake-tools");
  fs::path dir = freshDir("failing");
  fs::path target = dir / "q.svg";
  std::ofstream(target) << "previous content";

  SECTION("gnuplot's stderr is in the message") {
    std::string fake = fakeGnuplot(tools, "echo 'line 7: undefined variable: foo' >&2\nexit 1");
    CHECK_THROWS_WITH(plotTimeSeries(spec, Output::toFile(target.string()), GnuplotSettings{fake, 10}),
                      Contains("failed with exit code 1: line 7: undefined variable: foo"));
  }
  SECTION("a gnuplot that writes nothing") {
    std::string fake = fakeGnuplot(tools, "exit 0");
    CHECK_THROWS_WITH(plotTimeSeries(spec, Output::toFile(target.string()), GnuplotSettings{fake, 10}),
                      Contains("wrote nothing"));
  }
  SECTION("a hanging gnuplot is killed after the timeout") {
    fs::path pidFile = tools / "pid";
    std::string fake = fakeGnuplot(tools, "echo $$ > '" + pidFile.string() + "'\nexec sleep 60");
    CHECK_THROWS_WITH(plotTimeSeries(spec, Output::toFile(target.string()), GnuplotSettings{fake, 0.5}),
                      Contains("still running after 0.5 s; killed"));
    int pid = 0;
    std::ifstream(pidFile) >> pid;
    REQUIRE(pid > 0);
    CHECK(::kill(pid, 0) != 0);  // gone (killed and reaped)
  }
  // The old file is untouched and no temporary file is left next to it.
  CHECK(slurp(target) == "previous content");
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
}

TEST_CASE("time series of several runs and channels as PNG, SVG and PDF", "[plot][gnuplot]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: image tests skipped");
    return;
  }
  Recording fast = syntheticRun(1.0), slow = syntheticRun(0.3);
  fs::path dir = freshDir("timeseries");
  TimeSeriesSpec spec{{{"critically damped", &fast}, {"underdamped", &slow}}, {"q", "q_d"}, {}, "t",
                      "Joint tracking: q against q_d"};

  PlotResult png = plotTimeSeries(spec, Output::toFile((dir / "q.png").string(), 900, 640));
  REQUIRE(png.written());
  CHECK(png.path == (dir / "q.png").string());
  PngInfo info = readPng(slurp(png.path));
  CHECK(info.valid);
  CHECK(info.width == 900);
  CHECK(info.height == 640);

  PlotResult svg = plotTimeSeries(spec, Output::toFile((dir / "sub" / "q.svg").string()));
  REQUIRE(svg.written());
  std::string svgText = slurp(svg.path), err;
  CHECK(xmlRoot(svgText, &err) == "svg");
  INFO(err);
  CHECK_THAT(svgText, Contains("Joint tracking: q against q_d"));
  CHECK_THAT(svgText, Contains("q, q_d[2] [rad]"));

  PlotResult pdf = plotTimeSeries(spec, Output::toFile((dir / "q.pdf").string()));
  REQUIRE(pdf.written());
  std::string pdfText = slurp(pdf.path);
  CHECK(pdfText.compare(0, 5, "%PDF-") == 0);
  CHECK(pdfText.find("%%EOF") != std::string::npos);

  // One component only, one run: a single panel.
  spec.runs.pop_back();
  spec.components = {2};
  spec.channels = {"q", "q_d", "tau"};
  PlotResult one = plotTimeSeries(spec, Output::toFile((dir / "q2.png").string()));
  REQUIRE(one.written());
  CHECK(readPng(slurp(one.path)).valid);
  // Only the outputs, no temporary files.
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 4);  // q.png, q.pdf, q2.png, sub/
}

TEST_CASE("the terminal plot returns gnuplot's text, title and legend included", "[plot][gnuplot]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: terminal test skipped");
    return;
  }
  Recording r = syntheticRun(0.5);
  TimeSeriesSpec spec{{{"pd", &r}}, {"q", "q_d"}, {1}, "t", "it's `q1` @home"};
  PlotResult res = plotTimeSeries(spec, Output::toTerminal(90, 25));
  REQUIRE(res.written());
  std::ofstream(freshDir("terminal") / "q1.txt") << res.text;  // to look at
  CHECK(res.path.empty());
  CHECK_THAT(res.text, Contains("it's `q1` @home"));  // quotes and backquotes shown literally
  CHECK_THAT(res.text, Contains("q_d"));
  CHECK_THAT(res.text, Contains("t [s]"));
  // 25 lines of 90 columns.
  std::istringstream lines(res.text);
  std::string line;
  int count = 0;
  size_t widest = 0;
  while (std::getline(lines, line)) {
    ++count;
    widest = std::max(widest, line.size());
  }
  CHECK(count >= 24);
  CHECK(count <= 26);
  CHECK(widest <= 90);
}

TEST_CASE("a pose channel's panels carry each row's unit: m for the position, rad for the orientation", "[plot][gnuplot]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: per-component unit test skipped");
    return;
  }
  Recording r;
  r.addChannel("t", "s", 1);
  r.addChannel("e", "m", 6);
  r.channel("e").units = {"m", "m", "m", "rad", "rad", "rad"};  // as simulate records a pose task's
  for (int k = 0; k <= 10; ++k) {
    r.channel("t").data.push_back(k / 10.0);
    for (int i = 0; i < 6; ++i) r.channel("e").data.push_back(0.1 * i * std::exp(-k / 5.0));
  }
  TimeSeriesSpec spec{{{"pose", &r}}, {"e"}, {3, 4}, "t", "pose error"};
  PlotResult res = plotTimeSeries(spec, Output::toTerminal(90, 40));
  REQUIRE(res.written());
  CHECK_THAT(res.text, Contains("e[3] [m]"));
  CHECK_THAT(res.text, Contains("e[4] [rad]"));
  CHECK_THAT(res.text, !Contains("e[4] [m]"));
}

TEST_CASE("a log value axis shows every decade of a condition number from 1 to 1e10", "[plot][gnuplot]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: log-axis test skipped");
    return;
  }
  // cond(t) = 10^(10 t) over t in [0, 1]: on a linear axis everything below 1e9 sits on the zero
  // line (lab 04's spike is invisible); on a log axis each decade gets its own tick.
  Recording r;
  r.addChannel("t", "s", 1);
  r.addChannel("condition", "", 1);
  for (int k = 0; k <= 100; ++k) {
    r.channel("t").data.push_back(k / 100.0);
    r.channel("condition").data.push_back(std::pow(10.0, k / 10.0));
  }
  TimeSeriesSpec spec{{{"run", &r}}, {"condition"}, {}, "t", "condition"};
  PlotResult linear = plotTimeSeries(spec, Output::toTerminal(90, 30));
  spec.logY = true;
  PlotResult log = plotTimeSeries(spec, Output::toTerminal(90, 30));
  REQUIRE(linear.written());
  REQUIRE(log.written());
  for (const char* decade : {"1e+02", "1e+04", "1e+06", "1e+08"}) {
    CHECK_THAT(log.text, Contains(decade));
    CHECK_THAT(linear.text, !Contains(decade));
  }
}

TEST_CASE("the XY stroboscope picture and an overlay of runs", "[plot][gnuplot]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: XY tests skipped");
    return;
  }
  Recording fast = syntheticRun(1.0), slow = syntheticRun(0.3);
  fs::path dir = freshDir("xy");
  auto target = twoLinkJoints(1.0, 0.8)[2];
  XYSpec spec{{{{"critically damped", &fast}, snapshotsOf(fast, 10)}}, {target}, "x", "x_d",
              "Tip path and arm"};
  PlotResult png = plotXY(spec, Output::toFile((dir / "xy.png").string()));
  REQUIRE(png.written());
  PngInfo info = readPng(slurp(png.path));
  CHECK(info.valid);
  CHECK(info.width == 800);
  // The default canvas follows the picture: this motion is taller (y from 0 to 1.9 m) than wide.
  CHECK(info.height > 1000);
  CHECK(info.height <= 1040);

  spec.runs.push_back({{"underdamped", &slow}, snapshotsOf(slow, 6)});
  PlotResult overlayPng = plotXY(spec, Output::toFile((dir / "xy_overlay.png").string(), 700, 800));
  REQUIRE(overlayPng.written());
  info = readPng(slurp(overlayPng.path));
  CHECK(info.valid);
  CHECK(info.width == 700);
  CHECK(info.height == 800);
  PlotResult overlay = plotXY(spec, Output::toFile((dir / "xy_overlay.svg").string()));
  REQUIRE(overlay.written());
  std::string err;
  CHECK(xmlRoot(slurp(overlay.path), &err) == "svg");
  INFO(err);

  PlotResult text = plotXY(spec, Output::toTerminal());
  REQUIRE(text.written());
  CHECK_THAT(text.text, Contains("Tip path and arm"));
  CHECK_THAT(text.text, Contains("target"));

  // A constant x_d (a set point) is marked as the target, not drawn as a path.
  spec.targets.clear();
  text = plotXY(spec, Output::toTerminal(100, 50));
  REQUIRE(text.written());
  CHECK_THAT(text.text, Contains("target"));
  CHECK_THAT(text.text, !Contains("desired path"));
}

TEST_CASE("the arm animation is a GIF with one frame per snapshot", "[plot][gnuplot]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: animation test skipped");
    return;
  }
  Recording r = syntheticRun(0.5);
  fs::path dir = freshDir("gif");
  AnimationSpec spec{{"pd", &r}, snapshotsOf(r, 12), {twoLinkJoints(1.0, 0.8)[2]}, "x", ""};
  PlotResult gif = animateArm(spec, Output::toFile((dir / "arm.gif").string(), 400, 400));
  REQUIRE(gif.written());
  int frames = gifFrames(slurp(gif.path));
  CHECK(frames == 12);
}

TEST_CASE("a host program that ignores SIGCHLD still gets its plots", "[plot][gnuplot]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: test skipped");
    return;
  }
  Recording r = syntheticRun(0.5);
  TimeSeriesSpec spec{{{"pd", &r}}, {"q"}, {}, "t", "reaped elsewhere"};
  auto previous = ::signal(SIGCHLD, SIG_IGN);  // children are reaped by the kernel: no exit code
  PlotResult res = plotTimeSeries(spec, Output::toTerminal());
  ::signal(SIGCHLD, previous);
  REQUIRE(res.written());
  CHECK_THAT(res.text, Contains("reaped elsewhere"));
}

TEST_CASE("torques of any finite size are drawn or named, never a gnuplot error", "[plot][gnuplot][hostile]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: test skipped");
    return;
  }
  // A solution's torques: the largest double at every sample (gnuplot takes it for undefined:
  // "all points y value undefined"), the smallest subnormal (a range it cannot widen), and a mix
  // of both with -0 and ordinary values.
  const double huge = 1.7976931348623157e308, tiny = 5e-324;
  const std::vector<std::pair<std::string, std::vector<double>>> cases = {
      {"huge", {huge, huge}}, {"subnormal", {tiny, -tiny}}, {"mixed", {-huge, -0.0, tiny, 1e300, huge, 2.0}}};
  for (const auto& [name, values] : cases) {
    INFO(name);
    Recording r = syntheticRun(0.5, 12);
    auto& tau = r.channel("tau").data;
    for (std::size_t k = 0; k < tau.size(); ++k) tau[k] = values[k % values.size()];
    TimeSeriesSpec spec{{{"hostile", &r}}, {"tau"}, {}, "t", "torques"};
    PlotResult res;
    REQUIRE_NOTHROW(res = plotTimeSeries(spec, Output::toTerminal(90, 40)));
    REQUIRE(res.written());
    // Where nothing can be drawn, the panel says so instead of gnuplot failing.
    if (name == "huge") CHECK_THAT(res.text, Contains("no finite value to draw"));
    if (name == "subnormal") CHECK(res.text.find("no finite value to draw") == std::string::npos);
    const fs::path png = freshDir("hostile_" + name) / "tau.png";
    REQUIRE_NOTHROW(plotTimeSeries(spec, Output::toFile(png.string())));
    CHECK(fs::exists(png));
  }
}
