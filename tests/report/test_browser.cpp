// Reports opened in headless Chromium, checked for what a person would see: no console error and
// no request beyond the file itself; the tip drawn at t = 0 where the recording's x(0) is; two
// slider positions differing where the arm moved and nowhere else; a phone's width; a diverged
// run; and a solution whose file name and printed line are markup, shown as text.
//
// The pages are made once by the test "report.pages" (a ctest fixture; the hidden test case
// "[.pages]" below): lab 03 with its reference solution, and with tests/report/fixtures/
// evil_diverging_03.lua under a file name that is markup.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <atomic>
#include <array>
#include <functional>
#include <vector>

#include "browser.hpp"

namespace fs = std::filesystem;
using namespace osclab::test;

namespace {

const fs::path kPages = OSCLAB_REPORT_PAGES;
const std::string kEvilName = "evil<img src=x onerror=alert(1)>.lua";

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Moves the page's slider by its URL (`#t=...`) and returns once the page's own hashchange
/// listener, registered before this one, has drawn the new time: an event to wait for, not a delay.
void setHash(Browser& b, const std::string& hash) {
  b.evaluate("new Promise(function(r){ window.addEventListener('hashchange', function(){ r(); }, { once: true }); "
             "location.hash = '" + hash + "'; })");
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// One row of a CSV the run wrote (row 0: the first sample), by column name.
struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  explicit Csv(const fs::path& p) {
    std::istringstream in(readText(p));
    std::string line;
    std::getline(in, line);
    std::istringstream h(line);
    for (std::string c; std::getline(h, c, ',');) names.push_back(c);
    while (std::getline(in, line)) {
      std::vector<double> row;
      std::istringstream r(line);
      for (std::string c; std::getline(r, c, ',');) row.push_back(std::strtod(c.c_str(), nullptr));
      rows.push_back(row);
    }
  }
  double at(std::size_t row, const std::string& name) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return rows.at(row).at(i);
    throw std::runtime_error("no column " + name);
  }
  /// The last row at or before time t.
  std::size_t rowAt(double t) const {
    std::size_t k = 0;
    while (k + 1 < rows.size() && at(k + 1, "t [s]") <= t + 1e-12) ++k;
    return k;
  }
};

std::string url(const fs::path& page, const std::string& hash = "") { return "file://" + page.string() + hash; }

/// The page's declared 2-D viewport and the canvas box of an experiment, in CSS pixels.
struct View {
  double left, top, width, height;
  double x0, x1, y0, y1;
  /// World (x, y) [m] to screenshot pixels: the page's mapping (report.js, `transform`),
  /// written here again from its definition: one scale for both axes, centred.
  std::pair<double, double> pixel(double x, double y) const {
    const double s = std::min(width / (x1 - x0), height / (y1 - y0));
    const double ox = (width - s * (x1 - x0)) / 2, oy = (height - s * (y1 - y0)) / 2;
    return {left + ox + s * (x - x0), top + oy + s * (y1 - y)};
  }
};

View viewOf(Browser& b, const std::string& experiment) {
  const Json j = b.evaluate(
      "(function(){ var s = [].find.call(document.querySelectorAll('section.experiment'), function(e){ return "
      "e.querySelector('h2').textContent === '" + experiment + "'; });"
      "var c = s.querySelector('canvas.arm'); c.scrollIntoView({block: 'start'}); var r = c.getBoundingClientRect();"
      "return {left: r.left, top: r.top, width: r.width, height: r.height, vp: c.getAttribute('data-viewport')}; })()");
  std::istringstream vp(j.at("vp").get<std::string>());
  View v{j["left"], j["top"], j["width"], j["height"], 0, 0, 0, 0};
  vp >> v.x0 >> v.x1 >> v.y0 >> v.y1;
  return v;
}

/// Whether a pixel is near `rgb` (anti-aliasing and blending leave a few levels either way).
bool near(const std::uint8_t* p, int r, int g, int b, int tolerance = 40) {
  return std::abs(p[0] - r) <= tolerance && std::abs(p[1] - g) <= tolerance && std::abs(p[2] - b) <= tolerance;
}

/// The two-link arm's joints (l1 = l2 = 1 m, lab 03): base, elbow, tip.
std::vector<std::pair<double, double>> twoLink(double q1, double q2) {
  return {{0, 0}, {std::cos(q1), std::sin(q1)}, {std::cos(q1) + std::cos(q1 + q2), std::sin(q1) + std::sin(q1 + q2)}};
}

struct Box {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  void add(double x, double y, double margin) {
    x0 = std::min(x0, x - margin), y0 = std::min(y0, y - margin), x1 = std::max(x1, x + margin), y1 = std::max(y1, y + margin);
  }
  bool contains(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

std::string scratch() { return (kPages.parent_path() / "profiles").string(); }

}  // namespace

TEST_CASE("make the pages the browser tests open", "[.pages]") {
  fs::remove_all(kPages);
  fs::create_directories(kPages);
  const std::string lab = std::string(OSCLAB_SOURCE_TREE) + "/labs/03_jacobian_transpose.lua";
  REQUIRE(run("'" OSCLAB_EXE "' '" + lab + "' --out '" + (kPages / "reference").string() + "' >/dev/null 2>&1") == 0);
  fs::copy_file(fs::path(OSCLAB_REPORT_FIXTURES) / "evil_diverging_03.lua", kPages / kEvilName);
  // Exit 1: the checks fail (the runs diverge).
  REQUIRE(run("cd '" + kPages.string() + "' && '" OSCLAB_EXE "' '" + lab + "' --solution '" + kEvilName +
              "' --out evil >/dev/null 2>&1") == 1);
  REQUIRE(fs::exists(kPages / "reference" / "report.html"));
  REQUIRE(fs::exists(kPages / "evil" / "report.html"));
  // A spatial arm (the UR5e), for the 3-D view.
  fs::copy_file(fs::path(OSCLAB_REPORT_FIXTURES) / "view_solution.lua", kPages / "view_solution.lua");
  REQUIRE(run("cd '" + kPages.string() + "' && '" OSCLAB_EXE "' '" OSCLAB_REPORT_FIXTURES "/spatial_lab.lua' --solution "
              "view_solution.lua --out spatial >/dev/null 2>&1") == 0);
  REQUIRE(fs::exists(kPages / "spatial" / "report.html"));
}

TEST_CASE("lab 03's report opens with no console error, requests nothing but itself, and draws the tip at t = 0 where the recording says x(0) is", "[browser]") {
  Browser b(scratch());
  const fs::path page = kPages / "reference" / "report.html";
  b.open(url(page, "#t=0"), 1280, 800);
  CHECK(b.errors().empty());
  for (const std::string& r : b.requests()) CHECK((r.rfind(url(page), 0) == 0 || r.rfind("data:", 0) == 0));
  // One animation per experiment that simulated something: all of lab 03's but `jacobian`.
  CHECK(b.evaluate("document.documentElement.getAttribute('data-report-ready')") == "5");
  CHECK(b.evaluate("document.querySelectorAll('svg.plot line.cursor').length").get<int>() >= 5 * 6);
  CHECK(b.evaluate("document.querySelector('#checks').textContent.indexOf('regulation with gravity compensation') >= 0") == true);

  const Csv csv(kPages / "reference" / "regulation.csv");
  const View v = viewOf(b, "regulation");
  const Image shot = decodePng(b.screenshot());
  const auto [px, py] = v.pixel(csv.at(0, "x1 [m]"), csv.at(0, "x2 [m]"));
  INFO("x(0) = (" << csv.at(0, "x1 [m]") << ", " << csv.at(0, "x2 [m]") << ") m at pixel (" << px << ", " << py << ")");
  // The tip is a disc of radius 6 px in the first run's colour (#1f77b4): its centre within 2 px.
  int hits = 0;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx) hits += near(shot.at(int(std::lround(px)) + dx, int(std::lround(py)) + dy), 0x1f, 0x77, 0xb4);
  CHECK(hits == 25);
  // ... and not elsewhere: 20 px away along x the canvas is the background or the arm's link.
  CHECK_FALSE(near(shot.at(int(std::lround(px)) + 20, int(std::lround(py)) - 20), 0x1f, 0x77, 0xb4));
  // The screenshot docs/images/report_03.png is copied from (tools/update-docs-screenshots.sh):
  // lab 03's line out of reach, the Jacobian transpose beside the inverse Jacobian at t = 1.2 s.
  setHash(b, "t=1.2");
  viewOf(b, "near_singular");
  b.evaluate("window.scrollBy(0, -60)");
  fs::create_directories(OSCLAB_SCREENSHOT_DIR);
  std::ofstream(fs::path(OSCLAB_SCREENSHOT_DIR) / "report_03.png", std::ios::binary) << b.screenshot();
  CHECK(b.errors().empty());
}

TEST_CASE("two slider positions differ where the arm moved and nowhere else", "[browser]") {
  Browser b(scratch());
  const fs::path page = kPages / "reference" / "report.html";
  b.open(url(page, "#t=0"), 1280, 800);
  const View v = viewOf(b, "regulation");
  const Image a = decodePng(b.screenshot());
  const double t1 = 1.0;
  setHash(b, "t=" + std::to_string(t1));
  REQUIRE(viewOf(b, "regulation").top == v.top);  // the same scroll position
  const Image c = decodePng(b.screenshot());
  REQUIRE(a.width == c.width);
  REQUIRE(a.height == c.height);

  // Where things may change: the arm at both times and the tip's trail in between (from the
  // recorded q through the two-link kinematics, 10 px of margin for line widths and discs),
  // the slider, the clock, and each plot's cursor at both times.
  const Csv csv(kPages / "reference" / "regulation.csv");
  Box arm;
  for (std::size_t k = 0; k <= csv.rowAt(t1); k += 5) {
    const auto joints = twoLink(csv.at(k, "q1 [rad]"), csv.at(k, "q2 [rad]"));
    const bool atShownTime = k == 0 || k + 5 > csv.rowAt(t1);
    for (std::size_t j = atShownTime ? 0 : 2; j < joints.size(); ++j) {
      const auto [x, y] = v.pixel(joints[j].first, joints[j].second);
      arm.add(x, y, 10);
    }
  }
  const auto last = twoLink(csv.at(csv.rowAt(t1), "q1 [rad]"), csv.at(csv.rowAt(t1), "q2 [rad]"));
  for (const auto& [wx, wy] : last) {
    const auto [x, y] = v.pixel(wx, wy);
    arm.add(x, y, 10);
  }
  std::vector<Box> allowed{arm};
  const Json boxes = b.evaluate(
      "(function(){ var s = [].find.call(document.querySelectorAll('section.experiment'), function(e){ return "
      "e.querySelector('h2').textContent === 'regulation'; }); var out = [];"
      "[s.querySelector('input.time'), s.querySelector('output.clock')].forEach(function(e){ var r = "
      "e.getBoundingClientRect(); out.push([r.left, r.top, r.right, r.bottom]); });"
      "document.querySelectorAll('svg.plot').forEach(function(svg){ var r = svg.getBoundingClientRect(), k = r.width / 6000;"
      "var x0 = +svg.getAttribute('data-x0'), x1 = +svg.getAttribute('data-x1'), t1 = +svg.getAttribute('data-t1');"
      "[0, " + std::to_string(t1) + "].forEach(function(t){ var x = r.left + k * (x0 + (x1 - x0) * Math.min(1, t / t1));"
      "out.push([x - 3, r.top, x + 3, r.bottom]); }); }); return out; })()");
  for (const Json& r : boxes) {
    Box box;
    box.add(r[0].get<double>(), r[1].get<double>(), 1);
    box.add(r[2].get<double>(), r[3].get<double>(), 1);
    allowed.push_back(box);
  }
  int changedInArm = 0, changedElsewhere = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const std::uint8_t *p = a.at(x, y), *q = c.at(x, y);
      if (p[0] == q[0] && p[1] == q[1] && p[2] == q[2]) continue;
      bool inAllowed = false;
      for (const Box& box : allowed) inAllowed = inAllowed || box.contains(x + 0.5, y + 0.5);
      if (arm.contains(x + 0.5, y + 0.5)) ++changedInArm;
      if (!inAllowed) {
        if (changedElsewhere < 5) UNSCOPED_INFO("changed outside the moving parts at pixel (" << x << ", " << y << ")");
        ++changedElsewhere;
      }
    }
  CHECK(changedElsewhere == 0);
  CHECK(changedInArm > 500);
  // The tip left its place at t = 0 (the background or the trail there now) and is at x(t1).
  const auto [p0x, p0y] = v.pixel(csv.at(0, "x1 [m]"), csv.at(0, "x2 [m]"));
  const auto [p1x, p1y] = v.pixel(csv.at(csv.rowAt(t1), "x1 [m]"), csv.at(csv.rowAt(t1), "x2 [m]"));
  CHECK(near(a.at(int(std::lround(p0x)), int(std::lround(p0y))), 0x1f, 0x77, 0xb4, 10));
  CHECK_FALSE(near(c.at(int(std::lround(p0x)), int(std::lround(p0y))), 0x1f, 0x77, 0xb4, 10));
  CHECK(near(c.at(int(std::lround(p1x)), int(std::lround(p1y))), 0x1f, 0x77, 0xb4, 10));
  CHECK(b.errors().empty());
}

TEST_CASE("a spatial arm's view draws the tip where the camera puts x(t), and turning the view moves it there", "[browser]") {
  Browser b(scratch());
  const fs::path page = kPages / "spatial" / "report.html";
  b.open(url(page, "#t=1.2"), 1280, 800);
  CHECK(b.errors().empty());
  const Csv csv(kPages / "spatial" / "move.csv");
  const std::size_t last = csv.rowAt(1.2);
  const double p[3] = {csv.at(last, "x1 [m]"), csv.at(last, "x2 [m]"), csv.at(last, "x3 [m]")};
  // Turn the view with its controls, as a person drags the sliders.
  auto turn = [&](int azimuth, int elevation) {
    b.evaluate("(function(){ var s = document.querySelector('section.experiment');"
               "var a = s.querySelector('input.azimuth'), e = s.querySelector('input.elevation');"
               "a.value = '" + std::to_string(azimuth) + "'; a.dispatchEvent(new Event('input'));"
               "e.value = '" + std::to_string(elevation) + "'; e.dispatchEvent(new Event('input')); })()");
    const Json j = b.evaluate(
        "(function(){ var c = document.querySelector('section.experiment canvas.arm'); c.scrollIntoView({block: 'start'});"
        "var r = c.getBoundingClientRect(); return {left: r.left, top: r.top, width: r.width, height: r.height,"
        "vp: c.getAttribute('data-view-viewport')}; })()");
    View v{j["left"], j["top"], j["width"], j["height"], 0, 0, 0, 0};
    std::istringstream vp(j.at("vp").get<std::string>());
    vp >> v.x0 >> v.x1 >> v.y0 >> v.y1;
    // The orthographic camera at azimuth a, elevation e, z up (report.js, `project`), written
    // here again from its definition: screen right = (-sin a, cos a, 0), screen up =
    // cos e z - sin e (cos a x + sin a y).
    const double a = azimuth * M_PI / 180, e = elevation * M_PI / 180;
    const double depth = std::cos(a) * p[0] + std::sin(a) * p[1];
    return v.pixel(-std::sin(a) * p[0] + std::cos(a) * p[1], std::cos(e) * p[2] - std::sin(e) * depth);
  };
  auto tipAt = [&](const Image& shot, std::pair<double, double> at) {
    int hits = 0;  // the tip: a disc of radius 6 px in the first run's colour (#1f77b4)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx)
        hits += near(shot.at(int(std::lround(at.first)) + dx, int(std::lround(at.second)) + dy), 0x1f, 0x77, 0xb4);
    return hits;
  };
  // From the front (looking along +x: y to the right, z up) and from the side (along -y).
  const auto front = turn(0, 0);
  const Image frontShot = decodePng(b.screenshot());
  const auto side = turn(90, 0);
  const Image sideShot = decodePng(b.screenshot());
  INFO("x(1.2) = (" << p[0] << ", " << p[1] << ", " << p[2] << ") m; front pixel (" << front.first << ", " << front.second
                    << "), side pixel (" << side.first << ", " << side.second << ")");
  CHECK(tipAt(frontShot, front) == 25);
  CHECK(tipAt(sideShot, side) == 25);
  // The two views put the tip at different places on screen, and each shows it only at its own.
  REQUIRE(std::hypot(front.first - side.first, front.second - side.second) > 20);
  CHECK(tipAt(frontShot, side) < 5);
  CHECK(tipAt(sideShot, front) < 5);
  CHECK(b.errors().empty());
}

TEST_CASE("the report fits a phone's width", "[browser]") {
  Browser b(scratch());
  b.open(url(kPages / "reference" / "report.html"), 390, 844, true);
  CHECK(b.errors().empty());
  // Nothing wider than the screen (the table scrolls inside its own box), the animation as wide
  // as the page leaves it, and its controls within the screen.
  CHECK(b.evaluate("document.documentElement.scrollWidth").get<int>() <= 390);
  const Json r = b.evaluate(
      "(function(){ var c = document.querySelector('canvas.arm').getBoundingClientRect(); var s = "
      "document.querySelector('input.time').getBoundingClientRect(); return [c.left, c.right, s.left, s.right, c.height]; })()");
  CHECK(r[0].get<double>() >= 0);
  CHECK(r[1].get<double>() <= 390);
  CHECK(r[1].get<double>() - r[0].get<double>() >= 300);
  CHECK(r[2].get<double>() >= 0);
  CHECK(r[3].get<double>() <= 390);
  CHECK(r[4].get<double>() > 100);
}

TEST_CASE("a diverged run's report opens, says where it diverged, and shows the solution's markup (file name, printed line) as text, never run", "[browser]") {
  Browser b(scratch());
  const fs::path page = kPages / "evil" / "report.html";
  b.open(url(page, "#t=100"), 1280, 800);
  CHECK(b.errors().empty());
  // The recording ends where the run diverged: the page names that time beside the run.
  const Csv csv(kPages / "evil" / "regulation.csv");
  const double end = csv.rows.back().at(0);
  const std::string text = b.evaluate(
      "[].find.call(document.querySelectorAll('section.experiment'), function(e){ return "
      "e.querySelector('h2').textContent === 'regulation'; }).querySelector('.legend .diverged').textContent").get<std::string>();
  // The run diverged at the sample after the last one recorded (1 ms later at 1 kHz).
  INFO(text);
  REQUIRE(text.rfind("diverged at t = ", 0) == 0);
  const double shown = std::strtod(text.c_str() + std::strlen("diverged at t = "), nullptr);
  CHECK(shown >= end - 5e-4);
  CHECK(shown <= end + 1e-3 + 5e-4);
  CHECK(b.evaluate("document.querySelector('#experiments').textContent.indexOf('diverged') >= 0") == true);
  // Student strings are untrusted: escaped, they add no element and run nothing.
  CHECK(b.evaluate("document.title") == "Lab 03: Jacobian transpose control");
  CHECK(b.evaluate("document.querySelectorAll('script').length") == 2);  // the page's data and its script
  CHECK(b.evaluate("document.querySelectorAll('img').length") == 0);
  CHECK(b.evaluate("document.querySelector('code.solution').textContent") == kEvilName);
  CHECK(b.evaluate("[].some.call(document.querySelectorAll('pre.note'), function(p){ return p.textContent.indexOf("
                   "\"</pre><script>document.title='owned'</script>\") >= 0; })") == true);
}

TEST_CASE("osclab grade --out writes report.html with every check and animates only the visible checks' runs", "[report]") {
  const fs::path dir = kPages.parent_path() / "grade-out";
  fs::remove_all(dir);
  const std::string lab = std::string(OSCLAB_SOURCE_TREE) + "/labs/03_jacobian_transpose.lua";
  const std::string solution = std::string(OSCLAB_SOURCE_TREE) + "/solutions/03_jacobian_transpose.lua";
  REQUIRE(run("'" OSCLAB_EXE "' grade '" + lab + "' '" + solution + "' --out '" + (dir / "graded").string() +
              "' >/dev/null 2>&1") == 0);
  const std::string html = readText(dir / "graded" / "report.html");
  REQUIRE(!html.empty());
  // Every check, hidden ones named as the terminal report names them, with their points.
  CHECK(html.find("jacobian with other lengths and poses  [hidden]") != std::string::npos);
  CHECK(html.find("regulation with gravity compensation  [visible]") != std::string::npos);
  // Runs: the visible checks' (regulation among them), never a hidden check's (its inputs).
  CHECK(html.find("<h2>regulation</h2>") != std::string::npos);
  CHECK(html.find("_hidden") == std::string::npos);
  // --no-report: none, for grading and for a practice run.
  REQUIRE(run("'" OSCLAB_EXE "' grade '" + lab + "' '" + solution + "' --out '" + (dir / "quiet").string() +
              "' --no-report >/dev/null 2>&1") == 0);
  CHECK_FALSE(fs::exists(dir / "quiet" / "report.html"));
  REQUIRE(run("'" OSCLAB_EXE "' '" + lab + "' --out '" + (dir / "practice").string() + "' --no-report >/dev/null 2>&1") == 0);
  CHECK(fs::exists(dir / "practice" / "regulation.csv"));
  CHECK_FALSE(fs::exists(dir / "practice" / "report.html"));
}

/// What a screenshot of the live view holding the two-link arm still at q = (0.5, 0.9) shows,
/// given the camera the view's log reports: the window, and the arm's colour at the middle of
/// each link and at the tip, the background above the base.
struct HeldArmShot {
  bool window = false, upperArm = false, forearm = false, tip = false, background = false;
  bool right() const { return window && upperArm && forearm && tip && background; }
};

/// The visualizer's window in a capture: the white rectangle on the black root window, its
/// pixel bounds [x0, x1] x [y0, y1]; false when there is none (wider than 100 pixels).
bool findWindow(const Image& shot, int& x0, int& x1, int& y0, int& y1) {
  x0 = shot.width, x1 = -1, y0 = shot.height, y1 = -1;
  for (int y = 0; y < shot.height; ++y)
    for (int x = 0; x < shot.width; ++x)
      if (near(shot.at(x, y), 255, 255, 255, 3)) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  return x1 > x0 + 100;
}

HeldArmShot lookAtHeldArm(const Image& shot, double cx, double cy, double distance, double fov) {
  HeldArmShot seen;
  int x0, x1, y0, y1;
  seen.window = findWindow(shot, x0, x1, y0, y1);
  if (!seen.window) return seen;
  // Perspective: a point in the plane z = 0 lands (p - c) * (H / 2) / (distance tan(fov / 2)) from
  // the window's centre (y up on screen).
  const double k = (y1 - y0 + 1) / 2.0 / (distance * std::tan(fov / 2));
  auto pixel = [&](double x, double y) { return std::pair<double, double>{(x0 + x1) / 2.0 + (x - cx) * k, (y0 + y1) / 2.0 - (y - cy) * k}; };
  auto armColoured = [&](std::pair<double, double> at) {
    // The run's colour, shaded by the light: blue well above red.
    for (int dy = -3; dy <= 3; ++dy)
      for (int dx = -3; dx <= 3; ++dx) {
        const std::uint8_t* p = shot.at(int(std::lround(at.first)) + dx, int(std::lround(at.second)) + dy);
        if (p[2] > 90 && p[2] > p[0] + 50) return true;
      }
    return false;
  };
  const double q1 = 0.5, q2 = 0.9;
  const double ex = std::cos(q1), ey = std::sin(q1), tx = ex + std::cos(q1 + q2), ty = ey + std::sin(q1 + q2);
  seen.upperArm = armColoured(pixel(ex / 2, ey / 2));
  seen.forearm = armColoured(pixel((ex + tx) / 2, (ey + ty) / 2));
  seen.tip = armColoured(pixel(tx, ty));
  // ... and not where the arm is not: above the base, left of the forearm.
  const auto [nx, ny] = pixel(0.2, 1.2);
  seen.background = near(shot.at(int(std::lround(nx)), int(std::lround(ny))), 255, 255, 255, 10);
  return seen;
}

/// A shell script's lines that start a virtual display of its own (Xvfb picks a free number
/// itself: two tests at once never share one, as `xvfb-run -a` can) and export DISPLAY; $xvfb
/// is its pid.
std::string ownDisplay(const fs::path& dir) {
  const std::string fifo = (dir / "display.fifo").string();
  return "rm -f '" + fifo + "'; mkfifo '" + fifo + "'\n"
         "Xvfb -displayfd 5 -screen 0 1024x768x24 -nolisten tcp 5>'" + fifo + "' 2>/dev/null & xvfb=$!\n"
         "read -r n < '" + fifo + "'; export DISPLAY=:$n\n";
}

/// Whether one capture of the view shows what it should, given the view's log so far.
using CaptureJudge = std::function<bool(const Image& shot, const std::string& log)>;

/// What watchView saw: the script's exit status, the view's log, the last capture.
struct ViewWatch {
  int status = -1;
  std::string log;
  fs::path last;
};

/// Runs `command` (osclab's arguments, after any environment settings) with --view on a
/// virtual display of its own. No delay decides the verdict: once the log says every run was
/// shown (every frame and the camera were sent to the visualizer), the screen is captured every
/// 0.2 s until `judge` accepts a capture or 100 captures were refused (a hang guard); then the
/// view is stopped with SIGINT. With `crashFirst`, the visualizer is first killed with SIGSEGV
/// (as its own crashes end it) and the captures wait for the reopened window.
ViewWatch watchView(const std::string& name, const std::string& command, const CaptureJudge& judge,
                    bool crashFirst = false) {
  const fs::path dir = kPages.parent_path() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string d = dir.string();
  const std::string shown = crashFirst ? "[ $(grep -c 'every run was shown' '" + d + "/log') -ge 2 ]"
                                       : "grep -q 'every run was shown' '" + d + "/log'";
  const std::string script =
      ownDisplay(dir) +
      command + " --out '" + d + "/out' --view > '" + d + "/log' 2>&1 & pid=$!\n"
      "for i in $(seq 1 600); do grep -q 'every run was shown' '" + d + "/log' && break; sleep 0.1; done\n" +
      (crashFirst ? "pkill -SEGV -P $pid simbody-visuali\n"
                    "for i in $(seq 1 600); do " + shown + " && break; sleep 0.1; done\n"
                  : "") +
      "for i in $(seq 1 100); do\n"
      "  import -window root '" + d + "/capture.png' && mv '" + d + "/capture.png' '" + d + "/shot-'$i'.png'\n"
      "  [ -f '" + d + "/seen' ] && break; sleep 0.2\n"
      "done\n"
      "kill -INT $pid; wait $pid; echo $? > '" + d + "/exit'; kill $xvfb\n";
  std::ofstream(dir / "run.sh") << script;
  ViewWatch watch;
  std::atomic<bool> ended{false};
  std::thread view([&] {
    watch.status = run("timeout 300 bash '" + (dir / "run.sh").string() + "' >/dev/null 2>&1");
    ended = true;
  });
  for (int i = 1; i <= 100; ++i) {
    const fs::path shot = dir / ("shot-" + std::to_string(i) + ".png");
    while (!fs::exists(shot) && !ended) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!fs::exists(shot)) break;  // the script ended without it
    watch.last = shot;
    if (judge(decodePng(readText(shot)), readText(dir / "log"))) break;
  }
  std::ofstream(dir / "seen") << "1";
  view.join();
  watch.log = readText(dir / "log");
  return watch;
}

/// The planar camera the view's log reports last: centre (cx, cy), distance, field of view.
bool planarCamera(const std::string& log, double& cx, double& cy, double& distance, double& fov) {
  const auto at = log.rfind("camera: centre (");
  return at != std::string::npos &&
         std::sscanf(log.c_str() + at, "camera: centre (%lf, %lf), distance %lf m, field of view %lf rad", &cx, &cy,
                     &distance, &fov) == 4;
}

/// Runs `args` (a lab or a script holding the two-link arm still at q = (0.5, 0.9)) with --view
/// (watchView) and checks that the arm's pixels are where the camera the log reports puts them.
/// Returns the last capture.
fs::path checkViewShowsHeldArm(const std::string& name, const std::string& args, const std::string& playing,
                               bool crashFirst = false) {
  auto look = [](const Image& shot, const std::string& log) {
    double cx = 0, cy = 0, distance = 0, fov = 0;
    return planarCamera(log, cx, cy, distance, fov) ? lookAtHeldArm(shot, cx, cy, distance, fov) : HeldArmShot{};
  };
  const ViewWatch watch = watchView(name, "'" OSCLAB_EXE "' " + args,
                                    [&](const Image& shot, const std::string& log) { return look(shot, log).right(); },
                                    crashFirst);
  const std::string& log = watch.log;
  INFO(log);
  CHECK(watch.status == 0);
  REQUIRE(log.find(playing) != std::string::npos);
  CHECK(log.find("failed") == std::string::npos);
  // simbody-visualizer also crashes by itself now and then (engine/view.cpp): reopened, not failed.
  if (!crashFirst && log.find("reopening it") != std::string::npos) WARN("the visualizer crashed by itself and was reopened");
  if (crashFirst) CHECK(log.find("(simbody-visualizer was killed by signal 11, Segmentation fault); reopening it") != std::string::npos);
  REQUIRE(log.find("camera: centre (") != std::string::npos);
  REQUIRE_FALSE(watch.last.empty());
  INFO("the last capture: " << watch.last.string());
  const HeldArmShot seen = look(decodePng(readText(watch.last)), log);
  REQUIRE(seen.window);
  CHECK(seen.upperArm);
  CHECK(seen.forearm);
  CHECK(seen.tip);
  CHECK(seen.background);
  return watch.last;
}

/// A pinhole camera as the spatial view's log reports it ("camera: from (e) at (c), up z, field
/// of view f rad"): a point p lands at the window's centre plus (p.r, -p.u) * k / (p.f), with
/// f, r, u the camera's forward, right and up directions and k = (H / 2) / tan(fov / 2) for a
/// window H pixels high (the field of view is vertical).
struct SpatialCamera {
  double eye[3], at[3], fov;
  bool read(const std::string& log) {
    const auto from = log.rfind("camera: from (");
    return from != std::string::npos &&
           std::sscanf(log.c_str() + from, "camera: from (%lf, %lf, %lf) at (%lf, %lf, %lf), up z, field of view %lf rad",
                       &eye[0], &eye[1], &eye[2], &at[0], &at[1], &at[2], &fov) == 7;
  }
  /// Where p is seen in a window spanning pixels [x0, x1] x [y0, y1]; false behind the camera.
  bool project(const double p[3], int x0, int x1, int y0, int y1, double& px, double& py) const {
    double f[3], r[3], u[3], v[3];
    for (int i = 0; i < 3; ++i) f[i] = at[i] - eye[i], v[i] = p[i] - eye[i];
    normalise(f);
    r[0] = f[1], r[1] = -f[0], r[2] = 0;  // f x z
    normalise(r);
    u[0] = r[1] * f[2] - r[2] * f[1], u[1] = r[2] * f[0] - r[0] * f[2], u[2] = r[0] * f[1] - r[1] * f[0];
    const double depth = dot(v, f);
    if (depth <= 0) return false;
    const double k = (y1 - y0 + 1) / 2.0 / std::tan(fov / 2);
    px = (x0 + x1) / 2.0 + dot(v, r) * k / depth;
    py = (y0 + y1) / 2.0 - dot(v, u) * k / depth;
    return true;
  }
  static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  static void normalise(double a[3]) {
    const double n = std::sqrt(dot(a, a));
    for (int i = 0; i < 3; ++i) a[i] /= n;
  }
};

/// The poses a view fixture printed: "pose NAME i x y z" lines, joint i of pose NAME.
std::vector<std::array<double, 3>> printedPose(const std::string& log, const std::string& name) {
  std::vector<std::array<double, 3>> joints;
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream in(line);
    std::string word, pose;
    int i = 0;
    std::array<double, 3> p{};
    if (in >> word >> pose >> i >> p[0] >> p[1] >> p[2] && word == "pose" && pose == name) joints.push_back(p);
  }
  return joints;
}

/// What a capture of a spatial arm held at its last pose shows: the window; the run's colour at
/// the middle of every link of the `end` pose; every joint of the `start` and `end` poses well
/// inside the window (the whole motion framed); no arm at the window's top corners.
struct SpatialShot {
  bool window = false, links = false, framed = false, background = false;
  std::string missing;  // the first link or joint that was not where it should be
  bool right() const { return window && links && framed && background; }
};

SpatialShot lookAtSpatialArm(const Image& shot, const std::string& log) {
  SpatialShot seen;
  SpatialCamera camera;
  const auto start = printedPose(log, "start"), end = printedPose(log, "end");
  if (!camera.read(log) || end.size() < 2) return seen;
  int x0, x1, y0, y1;
  seen.window = findWindow(shot, x0, x1, y0, y1);
  if (!seen.window) return seen;
  auto armColoured = [&](double px, double py) {
    for (int dy = -3; dy <= 3; ++dy)
      for (int dx = -3; dx <= 3; ++dx) {
        const int x = int(std::lround(px)) + dx, y = int(std::lround(py)) + dy;
        if (x < 0 || y < 0 || x >= shot.width || y >= shot.height) continue;
        // The run's blue, lit or in shadow (a link seen along its axis is dark: 9, 36, 54);
        // never the white background, the grey axes and joints, the black targets.
        const std::uint8_t* p = shot.at(x, y);
        if (p[2] > 40 && p[2] > p[0] + 25 && p[2] >= p[1]) return true;
      }
    return false;
  };
  seen.links = true;
  for (std::size_t j = 1; j < end.size() && seen.links; ++j) {
    const auto &a = end[j - 1], &b = end[j];
    const double mid[3] = {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
    if (std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]) < 0.03) continue;  // a joint on a joint
    double px = 0, py = 0;
    seen.links = camera.project(mid, x0, x1, y0, y1, px, py) && armColoured(px, py);
    if (!seen.links) seen.missing = "the middle of link " + std::to_string(j) + " at pixel (" + std::to_string(px) + ", " + std::to_string(py) + ")";
  }
  const int margin = (y1 - y0) / 20;
  seen.framed = true;
  for (const auto* pose : {&start, &end})
    for (const auto& p : *pose) {
      double px = 0, py = 0;
      const double q[3] = {p[0], p[1], p[2]};
      if (!camera.project(q, x0, x1, y0, y1, px, py) || px < x0 + margin || px > x1 - margin || py < y0 + margin ||
          py > y1 - margin) {
        if (seen.framed) seen.missing += " a joint outside the window at pixel (" + std::to_string(px) + ", " + std::to_string(py) + ")";
        seen.framed = false;
      }
    }
  seen.background = near(shot.at(x0 + margin, y0 + margin), 255, 255, 255, 10) &&
                    near(shot.at(x1 - margin, y0 + margin), 255, 255, 255, 10);
  return seen;
}

/// Runs tests/report/fixtures/view_spatial.lua for `arm` ("ur5e" or "panda") and `motion`
/// ("still": held at its ready pose; "moving": from another pose to it) with --view, and checks
/// the capture against the poses the script printed (lookAtSpatialArm).
void checkViewFramesSpatialArm(const std::string& arm, const std::string& motion) {
  const std::string command = "OSCLAB_VIEW_ARM=" + arm + " OSCLAB_VIEW_MOTION=" + motion + " '" OSCLAB_EXE "' '" +
                              std::string(OSCLAB_REPORT_FIXTURES) + "/view_spatial.lua'";
  const ViewWatch watch = watchView("view-" + arm + "-" + motion, command, [](const Image& shot, const std::string& log) {
    return lookAtSpatialArm(shot, log).right();
  });
  INFO(watch.log);
  CHECK(watch.status == 0);
  REQUIRE(watch.log.find("camera: from (") != std::string::npos);
  REQUIRE_FALSE(watch.last.empty());
  INFO("the last capture: " << watch.last.string());
  const SpatialShot seen = lookAtSpatialArm(decodePng(readText(watch.last)), watch.log);
  INFO(seen.missing);
  REQUIRE(seen.window);
  CHECK(seen.links);
  CHECK(seen.framed);
  CHECK(seen.background);
  fs::create_directories(OSCLAB_SCREENSHOT_DIR);
  fs::copy_file(watch.last, fs::path(OSCLAB_SCREENSHOT_DIR) / ("view_" + arm + "_" + motion + ".png"),
                fs::copy_options::overwrite_existing);
}

TEST_CASE("osclab --view under Xvfb shows the arm's pixels where its pose says", "[.view]") {
  const fs::path shot = checkViewShowsHeldArm(
      "view", "'" + std::string(OSCLAB_REPORT_FIXTURES) + "/view_lab.lua'", "view: playing still");
  fs::create_directories(OSCLAB_SCREENSHOT_DIR);
  fs::copy_file(shot, fs::path(OSCLAB_SCREENSHOT_DIR) / "view_still.png", fs::copy_options::overwrite_existing);
}

TEST_CASE("osclab SCRIPT.lua --view plays a scratch script's runs", "[.view]") {
  // The same still arm, simulated by a script that returns no lab.
  checkViewShowsHeldArm("view-scratch", "'" + std::string(OSCLAB_REPORT_FIXTURES) + "/view_scratch.lua'",
                        "view: playing view_scratch: held still");
}

TEST_CASE("osclab --view reopens a window whose visualizer crashed, on the same run", "[.view]") {
  checkViewShowsHeldArm("view-crash", "'" + std::string(OSCLAB_REPORT_FIXTURES) + "/view_lab.lua'", "view: playing still",
                        /*crashFirst=*/true);
}

TEST_CASE("osclab --view frames the whole UR5e and Panda, z up, still and moving", "[.view]") {
  // Before, the spatial arms were clipped by the visualizer's near plane (1 m away by default)
  // and the camera was fitted to the arm's x-y extent only: a window almost empty.
  for (const char* arm : {"ur5e", "panda"})
    for (const char* motion : {"still", "moving"}) {
      DYNAMIC_SECTION(arm << " " << motion) { checkViewFramesSpatialArm(arm, motion); }
    }
}

TEST_CASE("osclab --view ends with a message when its display goes away", "[.view]") {
  // Before, the view waited for a pick from a window that no longer existed, until Ctrl-C.
  const fs::path dir = kPages.parent_path() / "view-display-gone";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string d = dir.string();
  std::ofstream(dir / "run.sh")
      << ownDisplay(dir) + "'" OSCLAB_EXE "' '" + std::string(OSCLAB_REPORT_FIXTURES) + "/view_lab.lua' --out '" + d +
             "/out' --view > '" + d + "/log' 2>&1 & pid=$!\n"
             "for i in $(seq 1 600); do grep -q 'every run was shown' '" + d + "/log' && break; sleep 0.1; done\n"
             "kill $xvfb\nwait $pid; echo $? > '" + d + "/exit'\n";
  // No Ctrl-C is sent: the run ends by itself, or ctest's timeout says it hung.
  REQUIRE(run("bash '" + (dir / "run.sh").string() + "' >/dev/null 2>&1") == 0);
  const std::string log = readText(dir / "log");
  INFO(log);
  CHECK(log.find("every run was shown") != std::string::npos);
  CHECK(log.find("view: the window closed (simbody-visualizer exited with status 1: the window was closed or its "
                 "display went away); the view ends") != std::string::npos);
  CHECK(readText(dir / "exit") == "0\n");  // the practice run's verdict: the view never changes it
}

TEST_CASE("osclab --view without a display says so, and the report is still written", "[view]") {
  const fs::path dir = kPages.parent_path() / "view-no-display";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string lab = std::string(OSCLAB_REPORT_FIXTURES) + "/view_lab.lua";
  REQUIRE(run("env -u DISPLAY '" OSCLAB_EXE "' '" + lab + "' --out '" + (dir / "out").string() + "' --view > '" +
              (dir / "log").string() + "' 2>&1") == 0);
  const std::string log = readText(dir / "log");
  INFO(log);
  CHECK(log.find("osclab: --view: no display (DISPLAY is not set)") != std::string::npos);
  CHECK(log.find("report.html shows the same runs") != std::string::npos);
  CHECK(fs::exists(dir / "out" / "report.html"));
}

TEST_CASE("osclab SCRIPT.lua --view without a display says so and where the script's files are", "[view]") {
  const fs::path dir = kPages.parent_path() / "view-scratch-no-display";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string script = std::string(OSCLAB_REPORT_FIXTURES) + "/view_scratch.lua";
  // A scratch script has run completely: exit 0 whether or not a window could open.
  REQUIRE(run("env -u DISPLAY '" OSCLAB_EXE "' '" + script + "' --out '" + (dir / "out").string() + "' --view > '" +
              (dir / "log").string() + "' 2>&1") == 0);
  const std::string log = readText(dir / "log");
  INFO(log);
  CHECK(log.find("final error") != std::string::npos);
  CHECK(log.find("osclab: --view: no display (DISPLAY is not set)") != std::string::npos);
  CHECK(log.find("what the script wrote is in " + (dir / "out").string() + "/") != std::string::npos);
  CHECK(log.find("report.html") == std::string::npos);
}
