// The 3-D picture and the orientation-error plot: the arms after real ones at known poses drawn
// to PNG, and the pixels checked against the orthographic projection of their joint positions
// (the arm where the projection puts it in the top, front and side panels, and nowhere else), the
// triads' colours at their frames, and the orientation error of a run whose error is known.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "engine/arm.hpp"
#include "engine/model.hpp"
#include "engine/orientation.hpp"
#include "formats.hpp"
#include "pixels.hpp"
#include "plot/plot.hpp"

namespace fs = std::filesystem;
using namespace osclab;
using namespace osclab::plot;
using namespace osclab::test;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double kPiForTests = 3.14159265358979323846;

fs::path freshDir3(const std::string& name) {
  fs::path d = fs::current_path() / "plot_test_output" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

bool gnuplotThere() {
  std::string why;
  return !findGnuplot({}, &why).empty();
}

/// A pose-task recording of `rows` samples: t, x (the tip at `tip` the whole time, with the
/// rotation vector of R) and a constant x_d at `target` with orientation Rd; e = x_d - x with
/// the rotation-vector error.
Recording poseRun(const Vec3& tip, const Mat3& R, const Vec3& target, const Mat3& Rd, int rows = 11) {
  Recording r;
  const std::vector<std::string> units = {"m", "m", "m", "rad", "rad", "rad"};
  r.addChannel("t", "s", 1);
  for (const char* name : {"x", "x_d", "e"}) {
    r.addChannel(name, "m", 6);
    r.channel(name).units = units;
  }
  Vec3 v = logMap(R), vd = logMap(Rd), ev = rotationVectorError(Rd, R);
  for (int k = 0; k < rows; ++k) {
    r.channel("t").data.push_back(0.1 * k);
    auto push = [&](const char* name, const Vec3& a, const Vec3& b) {
      auto& d = r.channel(name).data;
      d.insert(d.end(), {a.x(), a.y(), a.z(), b.x(), b.y(), b.z()});
    };
    push("x", tip, v);
    push("x_d", target, vd);
    push("e", target - tip, ev);
  }
  return r;
}

/// Distance from pixel (px, py) to the segment a-b (pixels).
double segmentDistance(double px, double py, std::pair<double, double> a, std::pair<double, double> b) {
  double dx = b.first - a.first, dy = b.second - a.second, len2 = dx * dx + dy * dy;
  double s = len2 > 0 ? std::clamp(((px - a.first) * dx + (py - a.second) * dy) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(px - (a.first + s * dx), py - (a.second + s * dy));
}

struct ArmCase {
  const char* name;
  ArmDescription arm;
  const char* pose;
};

}  // namespace

TEST_CASE("the 3-D picture draws the arm where the orthographic projections put it", "[plot][gnuplot][3d]") {
  if (!gnuplotThere()) {
    WARN("gnuplot not installed: 3-D picture tests skipped");
    return;
  }
  ArmCase c = GENERATE(ArmCase{"ur5e", ur5eArm(), "ready"}, ArmCase{"panda", pandaArm(), "ready"},
                       ArmCase{"spatial", spatialArm(), "ready"});
  INFO(c.name);
  Model model(c.arm);
  model.setState(c.arm.poses.at(c.pose), Vec::Zero(c.arm.dof()));
  const std::vector<Vec3> joints = model.jointPositions();
  const Vec3 tip = joints.back();
  const Mat3 R = model.endEffectorOrientation();
  // The target away from the arm, turned 90 degrees about z: its triad is not hidden by the arm.
  const Vec3 target = tip + Vec3(0.0, 0.35, 0.25);
  const Mat3 Rd = expMap(Vec3(0, 0, kPiForTests / 2)) * R;
  Recording rec = poseRun(tip, R, target, Rd);

  Plot3DSpec spec;
  spec.runs.push_back({{"osc", &rec}, ArmSnapshots{{rec.rows() - 1}, {joints}}});
  spec.toolFrames.push_back({tip, R});  // the end effector's own frame, pale
  spec.triadLength = 0.12;
  spec.title = std::string(c.name) + " at '" + c.pose + "'";
  fs::path dir = freshDir3(std::string("3d_") + c.name);
  const Output out = Output::toFile((dir / "arm3d.png").string());
  PlotResult res = plot3D(spec, out);
  REQUIRE(res.written());
  Pixels img = decodePngPixels(slurp(res.path));
  const Plot3DLayout layout = plot3DLayout(spec, out);
  REQUIRE(img.width == layout.width);
  REQUIRE(img.height == layout.height);
  REQUIRE(layout.panels.size() == 3);

  // One scale for every panel and both of its axes: metres per pixel agree to rounding.
  const PanelMapping& first = layout.panels.front();
  const double scale = (first.h1 - first.h0) / (first.right - first.left);
  for (const PanelMapping& m : layout.panels) {
    INFO(m.name);
    CHECK_THAT((m.h1 - m.h0) / (m.right - m.left), WithinRel(scale, 1e-12));
    CHECK_THAT((m.v1 - m.v0) / (m.bottom - m.top), WithinRel(scale, 1e-12));
  }
  CHECK(layout.panels[0].horizontal == 0);  // top: x right, y up
  CHECK(layout.panels[0].vertical == 1);
  CHECK(layout.panels[1].horizontal == 0);  // front: x right, z up
  CHECK(layout.panels[1].vertical == 2);
  CHECK(layout.panels[2].horizontal == 1);  // side: y right, z up
  CHECK(layout.panels[2].vertical == 2);

  for (const PanelMapping& m : layout.panels) {
    INFO(m.name);
    std::vector<std::pair<double, double>> px;
    for (const Vec3& p : joints) {
      px.push_back(m.pixelOf(p));
      // Inside the panel, clear of its border.
      CHECK(px.back().first > m.left + 3);
      CHECK(px.back().first < m.right - 3);
      CHECK(px.back().second > m.top + 3);
      CHECK(px.back().second < m.bottom - 3);
    }
    // Every joint of the arm is on a dark link line or joint circle at its projected pixel.
    for (size_t k = 0; k < px.size(); ++k) {
      INFO("joint " << k << " at pixel " << px[k].first << ", " << px[k].second);
      CHECK(anyNear(img, px[k].first, px[k].second, 3, isDark));
    }
    // Halfway along each link of visible length, too.
    for (size_t k = 0; k + 1 < px.size(); ++k) {
      double mx = (px[k].first + px[k + 1].first) / 2, my = (px[k].second + px[k + 1].second) / 2;
      INFO("link " << k + 1 << " midpoint at " << mx << ", " << my);
      CHECK(anyNear(img, mx, my, 3, isDark));
    }
    // And nowhere else: every dark pixel of the plot area is near the projected arm (links,
    // joint circles, the base's square), so a wrong projection (swapped or mirrored axes) fails.
    // (Where the target's coloured lines cross, antialiasing mixes them to a dark grey: not looked at.)
    const auto targetPixel = m.pixelOf(target);
    int dark = 0, stray = 0;
    for (int y = static_cast<int>(m.top) + 3; y < m.bottom - 3; ++y)
      for (int x = static_cast<int>(m.left) + 3; x < m.right - 3; ++x) {
        if (!isDark(img.at(x, y)) || std::hypot(x - targetPixel.first, y - targetPixel.second) < 10) continue;
        ++dark;
        double nearest = 1e9;
        for (size_t k = 0; k + 1 < px.size(); ++k) nearest = std::min(nearest, segmentDistance(x, y, px[k], px[k + 1]));
        if (nearest > 9 && ++stray <= 3) WARN("stray dark pixel at " << x << ", " << y);
      }
    CHECK(dark > 20);
    CHECK(stray == 0);

    // The target frame's axes in red, green, blue halfway along each axis that the view does
    // not see end-on.
    for (int a = 0; a < 3; ++a) {
      auto mid = m.pixelOf(target + 0.06 * Rd.col(a));
      auto origin = m.pixelOf(target);
      if (std::hypot(mid.first - origin.first, mid.second - origin.second) < 8) continue;  // seen end-on
      // An axis drawn later along the same projected direction covers this one.
      bool covered = false;
      for (int b = a + 1; b < 3; ++b) {
        auto other = m.pixelOf(target + 0.06 * Rd.col(b));
        covered = covered || std::hypot(other.first - mid.first, other.second - mid.second) < 4;
      }
      if (covered) continue;
      INFO("axis " << a << " midpoint at " << mid.first << ", " << mid.second);
      CHECK(anyNear(img, mid.first, mid.second, 3, a == 0 ? isRed : a == 1 ? isGreen : isBlue));
    }
    // The end effector's frame at the tip, in pale colours, where it is not seen end-on.
    int paleAxes = 0;
    for (int a = 0; a < 3; ++a) {
      auto mid = m.pixelOf(tip + 0.06 * R.col(a));
      auto origin = m.pixelOf(tip);
      if (std::hypot(mid.first - origin.first, mid.second - origin.second) < 8) continue;
      paleAxes += anyNear(img, mid.first, mid.second, 3, [a](Rgb c) { return isPale(c, a); });
    }
    CHECK(paleAxes >= 1);
  }
  // The isometric view (left of the panels) shows the arm too.
  int isoDark = 0;
  for (int y = 40; y < layout.panels.back().bottom; ++y)
    for (int x = 20; x < layout.panels.front().left - 80; ++x) isoDark += isDark(img.at(x, y));
  CHECK(isoDark > 50);
}

TEST_CASE("the 3-D picture overlays runs, draws moving desired frames, and refuses what it cannot draw",
          "[plot][gnuplot][3d]") {
  // A pose trajectory: the desired orientation turns about z while the tip moves along y.
  Recording rec;
  rec.addChannel("t", "s", 1);
  rec.addChannel("x", "m", 6);
  rec.addChannel("x_d", "m", 6);
  for (int k = 0; k <= 50; ++k) {
    double s = k / 50.0;
    rec.channel("t").data.push_back(s);
    auto& x = rec.channel("x").data;
    x.insert(x.end(), {0.4, -0.2 + 0.4 * s, 0.5, 0, 0, 0});
    auto& xd = rec.channel("x_d").data;
    xd.insert(xd.end(), {0.4, -0.2 + 0.4 * s, 0.52, 0, 0, s});
  }
  std::vector<Vec3> line = {Vec3::Zero(), Vec3(0, 0, 0.3), Vec3(0.4, 0, 0.5)};
  Plot3DSpec spec;
  spec.runs.push_back({{"a", &rec}, ArmSnapshots{{0, 25, 50}, {line, line, line}}});
  spec.runs.push_back({{"b", &rec}, {}});
  spec.frames.push_back({Vec3(0.2, 0.2, 0.2), Mat3::Identity()});
  GnuplotSettings none{"/nonexistent/gnuplot", 5};
  fs::path dir = freshDir3("3d_errors");

  SECTION("bad input is an error with or without gnuplot") {
    CHECK_THROWS_WITH(plot3D(spec, Output::toTerminal(), none), Contains("needs an image file"));
    Plot3DSpec flat = spec;
    flat.path = "t";
    CHECK_THROWS_WITH(plot3D(flat, Output::toFile((dir / "a.png").string()), none),
                      Contains("channel 't' of run 'a' has 1 component(s); the 3-D path needs at least 3"));
    CHECK_THROWS_WITH(plot3D(Plot3DSpec{}, Output::toFile((dir / "a.png").string()), none), Contains("no runs"));
    CHECK_THROWS_WITH(plot3D(spec, Output::toFile((dir / "a.png").string(), 200, 150), none),
                      Contains("too small for its four panels"));
    CHECK(plot3D(spec, Output::toFile((dir / "a.png").string()), none).status == PlotResult::Status::Skipped);
    CHECK(fs::is_empty(dir));
  }
  SECTION("an overlay as PNG and SVG") {
    if (!gnuplotThere()) return;
    PlotResult png = plot3D(spec, Output::toFile((dir / "overlay.png").string(), 1000, 800));
    REQUIRE(png.written());
    PngInfo info = readPng(slurp(png.path));
    CHECK(info.width == 1000);
    CHECK(info.height == 800);
    PlotResult svg = plot3D(spec, Output::toFile((dir / "overlay.svg").string()));
    REQUIRE(svg.written());
    std::string text = slurp(svg.path), err;
    CHECK(xmlRoot(text, &err) == "svg");
    // Both runs, the moving desired path, and the desired frames at the snapshots plus the explicit one.
    for (const char* s : {"a: arm at 3 snapshots", "b: tip path", "a: desired path (x_d)", "target frames", "top (x-y)",
                          "front (x-z)", "side (y-z)", "isometric view"})
      CHECK_THAT(text, Contains(s));
  }
}

TEST_CASE("the orientation error of a run whose error is known", "[plot][3d]") {
  // The error turns about the axis u = (2, -1, 2)/3 by theta(t) = 60 deg (1 - t): the angle is
  // theta in degrees, the components theta u.
  const Vec3 u = Vec3(2, -1, 2) / 3;
  Recording rec;
  rec.addChannel("t", "s", 1);
  rec.addChannel("e", "m", 6);
  rec.channel("e").units = {"m", "m", "m", "rad", "rad", "rad"};
  for (int k = 0; k <= 10; ++k) {
    double t = 0.1 * k, theta = kPiForTests / 3 * (1 - t);
    Vec3 ev = rotationVectorError(expMap(theta * u), Mat3::Identity());
    rec.channel("t").data.push_back(t);
    auto& e = rec.channel("e").data;
    e.insert(e.end(), {0.01, 0, 0, ev.x(), ev.y(), ev.z()});
  }
  OrientationErrorSeries s = orientationErrorSeries({"osc", &rec});
  REQUIRE(s.angle.size() == 11);
  for (size_t k = 0; k < s.angle.size(); ++k) {
    double theta = 60 * (1 - s.t[k]);
    CHECK_THAT(s.angle[k], WithinAbs(theta, 1e-10));
    for (int i = 0; i < 3; ++i) CHECK_THAT(s.components[k][i], WithinAbs(theta * u[i], 1e-10));
  }

  // Runs without orientation rows: a clear error naming the run and what it has.
  Recording planar;
  planar.addChannel("t", "s", 1);
  planar.addChannel("e", "m", 2);
  planar.channel("t").data = {0, 1};
  planar.channel("e").data = {0, 0, 0, 0};
  CHECK_THROWS_WITH(orientationErrorSeries({"two-link", &planar}),
                    Contains("run 'two-link': channel 'e' has 2 component(s); the orientation error needs a pose task's"));
  Recording joint;
  joint.addChannel("t", "s", 1);
  joint.addChannel("e", "rad", 6);
  joint.channel("t").data = {0};
  joint.channel("e").data = {0, 0, 0, 0, 0, 0};
  CHECK_THROWS_WITH(orientationErrorSeries({"ur5e joint", &joint}), Contains("a joint-space error"));
  Recording none;
  none.addChannel("t", "s", 1);
  none.channel("t").data = {0};
  CHECK_THROWS_WITH(orientationErrorSeries({"free", &none}),
                    Contains("run 'free' has no channel 'e' (a run records its error 'e' only when it follows a trajectory)"));

  if (!gnuplotThere()) return;
  fs::path dir = freshDir3("orientation_error");
  PlotResult one = plotOrientationError({{{"osc", &rec}}, "e", "Orientation error"},
                                        Output::toFile((dir / "one.svg").string()));
  REQUIRE(one.written());
  std::string text = slurp(one.path), err;
  CHECK(xmlRoot(text, &err) == "svg");
  for (const char* label : {"angle |e_R| [deg]", "rotation vector e_R [deg]", "e_R x", "e_R z", "Orientation error"})
    CHECK_THAT(text, Contains(label));
  PlotResult many = plotOrientationError({{{"rotation vector", &rec}, {"Euler", &rec}}, "e", ""},
                                         Output::toFile((dir / "two.png").string()));
  REQUIRE(many.written());
  CHECK(readPng(slurp(many.path)).height == 60 + 4 * 260);  // angle and one panel per component
  CHECK_THROWS_WITH(plotOrientationError({{{"two-link", &planar}}, "e", ""}, Output::toFile((dir / "x.png").string())),
                    Contains("pose task"));
}

TEST_CASE("a spatial arm's animation is drawn in the isometric view, a planar arm's in its plane",
          "[plot][gnuplot][3d]") {
  std::string why;
  const std::string gnuplot = findGnuplot({}, &why);
  if (gnuplot.empty()) {
    WARN("gnuplot not installed: animation test skipped");
    return;
  }
  // A gnuplot that keeps a copy of the script it ran, to see which view it was asked for.
  fs::path dir = freshDir3("3d_animation");
  const fs::path script = dir / "last.gp", wrapper = dir / "gnuplot-wrapper";
  std::ofstream(wrapper) << "#!/bin/sh\ncp \"$1\" '" << script.string() << "'\nexec '" << gnuplot << "' \"$@\"\n";
  fs::permissions(wrapper, fs::perms::owner_all);
  GnuplotSettings keep{wrapper.string(), 30};

  Recording rec;
  rec.addChannel("t", "s", 1);
  rec.addChannel("x", "m", 3);
  ArmSnapshots frames, flat;
  for (int k = 0; k <= 10; ++k) {
    double a = 0.1 * k;
    Vec3 tip(0.5 * std::cos(a), 0.5 * std::sin(a), 0.4);
    rec.channel("t").data.push_back(0.1 * k);
    auto& x = rec.channel("x").data;
    x.insert(x.end(), {tip.x(), tip.y(), tip.z()});
    frames.rows.push_back(k);
    frames.joints.push_back({Vec3::Zero(), Vec3(0, 0, 0.4), tip});
    flat.rows.push_back(k);
    flat.joints.push_back({Vec3::Zero(), Vec3(tip.x(), tip.y(), 0)});
  }
  AnimationSpec spec{{"spatial", &rec}, frames, {Vec3(0.5, 0, 0.4)}, "x", ""};
  PlotResult gif = animateArm(spec, Output::toFile((dir / "arm3d.gif").string()), keep);
  REQUIRE(gif.written());
  CHECK(gifFrames(slurp(gif.path)) == 11);
  std::string text = slurp(script);
  CHECK_THAT(text, Contains("set view equal xyz"));
  CHECK_THAT(text, Contains("splot"));
  // All joints at z = 0: the plane picture, as before.
  spec.frames = flat;
  REQUIRE(animateArm(spec, Output::toFile((dir / "arm2d.gif").string()), keep).written());
  text = slurp(script);
  CHECK_THAT(text, !Contains("splot"));
  CHECK_THAT(text, Contains("set size ratio -1"));
}
