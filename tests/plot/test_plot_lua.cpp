// The plot functions from Lua (lua_bindings/wrap_plot.cpp): real runs of osclab.simulate drawn
// to files checked by the format readers, the arm drawn from the plant's joint positions, the
// options' errors, and a missing gnuplot giving nil and the reason.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>

#include "formats.hpp"
#include "pixels.hpp"
#include "lua_bindings/osclab_lua.hpp"
#include "plot/plot.hpp"

extern "C" {
#include <lauxlib.h>
#include <lualib.h>
}

namespace fs = std::filesystem;
using namespace osclab;
using namespace osclab::test;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

/// A lab-like state with two finished runs: `ct` (computed torque) and `pd` (joint PD), both
/// from q0 = (0.2, 1.6) to the set point (1, 0.8) on the two-link arm.
class LuaFixture {
 public:
  explicit LuaFixture(const std::string& name) {
    dir_ = fs::current_path() / "plot_test_output" / ("lua_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    L = luaL_newstate();
    luaL_openlibs(L);
    osclab::lua::openOsclab(L);
    lua_pop(L, 1);
    osclab::lua::setOutputDirectory(L, dir_.string());
    run(R"(
      arm = osclab.two_link_arm{}
      local target = osclab.set_point{ q = vec{ 1.0, 0.8 } }
      ct = osclab.simulate{ plant = arm, controller = osclab.computed_torque{ kp = 100, kv = 20 },
                            trajectory = target, q0 = vec{ 0.2, 1.6 }, duration = 1.0, rate = 200 }
      pd = osclab.simulate{ plant = arm, controller = osclab.joint_pd{ kp = 60, kv = 6, gravity_compensation = true },
                            trajectory = target, q0 = vec{ 0.2, 1.6 }, duration = 1.0, rate = 200,
                            label = "joint PD" }
    )");
  }
  ~LuaFixture() { lua_close(L); }

  /// Runs a chunk; returns "" or the error message.
  std::string run(const std::string& code) {
    if (luaL_loadbuffer(L, code.data(), code.size(), "=test") != LUA_OK || lua_pcall(L, 0, 0, 0) != LUA_OK) {
      std::string msg = lua_tostring(L, -1) ? lua_tostring(L, -1) : "?";
      lua_pop(L, 1);
      return msg;
    }
    return "";
  }
  /// Evaluates `return <expr>` and gives its first value as a string ("nil" for nil).
  std::string eval(const std::string& expr) {
    std::string code = "return " + expr;
    if (luaL_loadbuffer(L, code.data(), code.size(), "=test") != LUA_OK || lua_pcall(L, 0, 2, 0) != LUA_OK) {
      std::string msg = std::string("error: ") + (lua_tostring(L, -1) ? lua_tostring(L, -1) : "?");
      lua_pop(L, 1);
      return msg;
    }
    std::string out = lua_isnil(L, -2) ? "nil" : luaL_tolstring(L, -2, nullptr);
    lua_settop(L, 0);
    return out;
  }
  /// The second return value of `expr`, as a string.
  std::string second(const std::string& expr) {
    std::string code = "return select(2, " + expr + ")";
    if (luaL_loadbuffer(L, code.data(), code.size(), "=test") != LUA_OK || lua_pcall(L, 0, 1, 0) != LUA_OK) {
      lua_settop(L, 0);
      return "error";
    }
    std::string out = lua_isnil(L, -1) ? "nil" : lua_tostring(L, -1);
    lua_settop(L, 0);
    return out;
  }
  const fs::path& dir() const { return dir_; }
  lua_State* L = nullptr;

 private:
  fs::path dir_;
};

bool haveGnuplot() {
  std::string why;
  return !plot::findGnuplot({}, &why).empty();
}

}  // namespace

TEST_CASE("plots of simulated runs from Lua land in the output folder as valid files", "[plot][lua][gnuplot]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: Lua image tests skipped");
    return;
  }
  LuaFixture f("files");

  std::string png = f.eval(R"(ct:plot{ "q", "q_d", title = "Computed torque: q against q_d", file = "q.png" })");
  CHECK(png == (f.dir() / "q.png").string());
  PngInfo info = readPng(slurp(png));
  CHECK(info.valid);
  CHECK(info.width == 900);

  std::string svg = f.eval(R"(osclab.plot{ results = { ct, pd }, channel = "q", components = 2,
                                           title = "q2 of two controllers", file = "cmp/q2.svg" })");
  CHECK(svg == (f.dir() / "cmp" / "q2.svg").string());
  std::string err, text = slurp(svg);
  CHECK(xmlRoot(text, &err) == "svg");
  INFO(err);
  CHECK_THAT(text, Contains("joint PD"));            // the legend names the runs
  CHECK_THAT(text, Contains("computed_torque"));

  std::string xy = f.eval(R"(osclab.plot_xy{ results = { ct, pd }, target = vec{ math.cos(1) + math.cos(1.8),
                                               math.sin(1) + math.sin(1.8) }, snapshots = 8,
                                               title = "Tip paths", file = "xy.png", size = { 700, 700 } })");
  info = readPng(slurp(xy));
  CHECK(info.valid);
  CHECK(info.width == 700);
  CHECK(info.height == 700);

  std::string pdf = f.eval(R"(ct:plot_xy{ target = { 0.3, 1.8 }, file = "xy.pdf" })");
  CHECK(slurp(pdf).compare(0, 5, "%PDF-") == 0);

  std::string gif = f.eval(R"(osclab.animate{ result = ct, frames = 9, file = "arm.gif" })");
  CHECK(gifFrames(slurp(gif)) == 9);
  CHECK(gifFrames(slurp(f.eval(R"(pd:animate{ frames = 4, file = "pd.gif" })"))) == 4);

  std::string quick = f.eval(R"(osclab.plot_terminal{ results = { ct }, channel = "tau_cmd", title = "Quick look at tau",
                                                     print = false, width = 80, height = 20 })");
  CHECK_THAT(quick, Contains("Quick look at tau"));
  CHECK_THAT(f.eval(R"(ct:plot_terminal{ "e", print = false })"), Contains("e[2]"));
}

TEST_CASE("a reference curve from Lua is drawn over the run's channel in each component's panel", "[plot][lua][gnuplot]") {
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: reference-curve test skipped");
    return;
  }
  LuaFixture f("reference");
  // Computed torque with kp = 100, kv = 20 is critically damped (wn = 10): each joint's error
  // from rest is e(0) (1 + wn t) exp(-wn t), the curve lab 06 draws beside its run.
  REQUIRE(f.run(R"(
    local t, e = ct.t, ct.e
    local rows = {}
    for k = 1, #t do
      local decay = (1 + 10 * t[k]) * math.exp(-10 * t[k])
      rows[k] = { e[1][1] * decay, e[1][2] * decay }
    end
    closed = { t = t, y = mat(rows), label = "closed form" }
  )") == "");
  const std::string svg = f.eval(R"(ct:plot{ "e", reference = closed, file = "e_closed_form.svg" })");
  std::string err, text = slurp(svg);
  CHECK(xmlRoot(text, &err) == "svg");
  INFO(err);
  CHECK_THAT(text, Contains("closed form[1]") && Contains("closed form[2]"));  // one in each panel's legend
  CHECK_THAT(text, Contains("e[1]") && Contains("e[2]"));
  const std::string png = f.eval(R"(ct:plot{ "e", reference = { closed, { t = ct.t, y = 0 * ct.t, label = "zero" } },
                                             file = "e_closed_form.png" })");
  CHECK(readPng(slurp(png)).valid);
  const std::string quick = f.eval(R"(ct:plot_terminal{ "e", components = 1, reference = closed, print = false })");
  CHECK_THAT(quick, Contains("closed form[1]"));
  CHECK_THAT(quick, !Contains("closed form[2]"));
  // Errors: shapes, values, the panels it would not fit.
  CHECK_THAT(f.run("ct:plot{ 'e', reference = { t = ct.t, y = mat{ { 1, 2 } } }, file = 'x.png' }"),
             Contains("option 'reference': field 'y': 1 rows for " ) && Contains("values of t (one row per t"));
  CHECK_THAT(f.run("ct:plot{ 'e', reference = { t = { 0, 1 }, y = { 0, 0/0 } }, file = 'x.png' }"),
             Contains("option 'reference': field 'y': values must be finite"));
  CHECK_THAT(f.run("ct:plot{ 'e', reference = { { t = { 0, 1 }, y = { 0, 1 } }, 3 }, file = 'x.png' }"),
             Contains("option 'reference' item 2: a table { t = ..., y = ..., label = ... } expected, got number"));
  CHECK_THAT(f.run("ct:plot{ 'e', reference = { t = { 0, 1 }, y = mat{ { 0, 0, 0 }, { 1, 1, 1 } } }, file = 'x.png' }"),
             Contains("reference 'reference' has 3 components, but the panels of 'e' have 2"));
  CHECK_THAT(f.run("ct:plot{ 'e', reference = { t = { 0, 1 }, z = { 0, 1 } }, file = 'x.png' }"),
             Contains("option 'reference': unknown field 'z'"));
}

TEST_CASE("plot options from Lua are checked, with errors naming the option and the line", "[plot][lua]") {
  LuaFixture f("errors");
  // Errors that come before gnuplot is looked for: the same with or without it.
  CHECK_THAT(f.run("ct:plot{ 'q', file = 'q.png', colour = 'red' }"),
             StartsWith("test:1:") && Contains("unknown option 'colour'") &&
                 Contains("valid options: channel, channels, components, x, title, log_y, reference, file, size"));
  CHECK_THAT(f.run("osclab.plot_xy{ results = { ct }, snapshot = 3, file = 'xy.png' }"),
             Contains("unknown option 'snapshot'; did you mean 'snapshots'?"));
  CHECK_THAT(f.run("ct:plot{ 'q', file = 'q.bmp' }"),
             Contains("unsupported extension '.bmp' (expected .png, .svg or .pdf)"));
  CHECK_THAT(f.run("ct:plot{ file = 'q.png' }"), Contains("no channels to plot"));
  CHECK_THAT(f.run("ct:plot{ 'qq', file = 'q.png' }"), Contains("has no channel 'qq' (it has: t, q"));
  CHECK_THAT(f.run("ct:plot{ 'q' }"), Contains("missing option 'file'"));
  CHECK_THAT(f.run("osclab.plot{ results = { ct, 3 }, channel = 'q', file = 'q.png' }"),
             Contains("option 'results': item 2: Result expected, got number"));
  CHECK_THAT(f.run("osclab.plot{ channel = 'q', file = 'q.png' }"), Contains("missing option 'results'"));
  CHECK_THAT(f.run("osclab.animate{ result = ct, frames = 1, file = 'a.gif' }"),
             Contains("option 'frames': a number of frames from 2 to 1000 expected, got 1"));
  CHECK_THAT(f.run("osclab.animate{ result = ct, file = 'a.png' }"), Contains("unsupported extension '.png' (expected .gif)"));
  CHECK_THAT(f.run("ct:plot_xy{ targets = { { 1 } }, file = 'xy.png' }"),
             Contains("option 'targets': item 1: a point of 2 or 3 finite numbers expected, got 1 numbers"));
  CHECK_THAT(f.run("ct:plot_xy{ 'x', file = 'xy.png' }"), Contains("give options by name"));
  CHECK_THAT(f.run("ct:plot{ 'q', file = 'q.png', size = { 0, 10 } }"), Contains("option 'size'"));
  CHECK_THAT(f.run("osclab.plot(ct)"), Contains("table of options expected, got Result"));
  CHECK_THAT(f.run(R"(
    local s = osclab.simulate{ plant = osclab.spring_mass_damper{}, controller = osclab.zero_torque{}, duration = 0.1 }
    osclab.animate{ result = s, file = 'a.gif' })"),
             Contains("only arms can be animated"));
  // Nothing was written.
  bool anyFile = false;
  for (auto& e : fs::recursive_directory_iterator(f.dir())) anyFile |= e.is_regular_file();
  CHECK_FALSE(anyFile);
}

TEST_CASE("without gnuplot a Lua plot returns nil and the reason, and the script goes on", "[plot][lua]") {
  LuaFixture f("skipped");
  ::setenv("OSCLAB_GNUPLOT", "/nonexistent/gnuplot", 1);
  CHECK(f.eval("ct:plot{ 'q', file = 'q.png' }") == "nil");
  CHECK_THAT(f.second("ct:plot{ 'q', file = 'q.png' }"),
             StartsWith("skipped: gnuplot not found (install gnuplot-nox)"));
  CHECK(f.eval("osclab.animate{ result = ct, file = 'a.gif' }") == "nil");
  CHECK(f.eval("osclab.plot_terminal{ results = { ct }, channel = 'q' }") == "nil");
  CHECK(f.run("ct:csv('run.csv')").empty());  // the CSV is still written
  ::unsetenv("OSCLAB_GNUPLOT");
  CHECK(fs::exists(f.dir() / "run.csv"));
  CHECK_FALSE(fs::exists(f.dir() / "q.png"));
}

TEST_CASE("spatial arms from Lua: the 3-D picture, plot_xy drawing it too, and the orientation error",
          "[plot][lua][3d]") {
  LuaFixture f("spatial");
  // The UR5e from 'ready' to a pose 5 cm away in each axis and turned 0.3 rad about z, under
  // operational-space computed torque (a perfect model).
  REQUIRE(f.run(R"(
    ur5e = osclab.ur5e_arm()
    local q0 = ur5e:pose("ready")
    local m = ur5e:model(q0)
    R_target = osclab.exp_map{ 0, 0, 0.3 } * m.R
    p_target = m.p + vec{ 0.05, 0.05, 0.05 }
    local v = osclab.log_map(R_target)
    local x_target = vec{ p_target[1], p_target[2], p_target[3], v[1], v[2], v[3] }
    osc = osclab.simulate{ plant = ur5e, q0 = q0, duration = 0.4, rate = 500, label = "OSC",
                           controller = osclab.cartesian_computed_torque{ kp = 100, kv = 20 },
                           trajectory = osclab.set_point{ x = x_target } }
    free = osclab.simulate{ plant = ur5e, q0 = q0, duration = 0.1, rate = 500, controller = osclab.zero_torque{} }
  )") == "");
  CHECK(f.eval("osc.status") == "completed");

  // Errors first (they come before gnuplot is looked for).
  CHECK_THAT(f.run("osc:plot_3d{ snapshot = 3, file = 'a.png' }"),
             StartsWith("test:1:") && Contains("unknown option 'snapshot'; did you mean 'snapshots'?"));
  CHECK_THAT(f.run("osc:plot_3d{ targets = { { p = p_target, R = mat{{1, 0, 0}, {0, 2, 0}, {0, 0, 1}} } }, file = 'a.png' }"),
             Contains("option 'targets': item 1: R: a rotation matrix expected"));
  CHECK_THAT(f.run("osc:plot_3d{ target = { 1, 2, 3, 4 }, file = 'a.png' }"),
             Contains("option 'target': a point of 3 numbers or a pose of 6 (position, rotation vector) expected, got 4"));
  CHECK_THAT(f.run("osc:plot_3d{ frames = { { 1, 2, 3 } }, file = 'a.png' }"),
             Contains("option 'frames': item 1: a pose { x, y, z, rx, ry, rz } or { p = ..., R = ... } expected, got a point"));
  CHECK_THAT(f.run("osc:plot_3d{ tool_frames = true, file = 'a.png' }"),
             Contains("option 'tool_frames': \"last\", \"all\" or false expected, got true"));
  CHECK_THAT(f.run("osc:plot_3d{ tool_frames = 'every', file = 'a.png' }"), Contains("expected one of: last, all"));
  CHECK_THAT(f.run("ct:plot_3d{ file = 'a.png' }"),
             Contains("has 2 component(s); the 3-D path needs at least 3 (x, y, z) (a planar arm's picture is the XY plot, plot_xy)"));
  CHECK_THAT(f.run("ct:plot_orientation_error{ file = 'oe.png' }"),
             Contains("run 'computed_torque': channel 'e' has 2 component(s); the orientation error needs a pose task's"));
  CHECK_THAT(f.run("free:plot_orientation_error{ file = 'oe.png' }"), Contains("has no channel 'e'"));
  CHECK_THAT(f.run("osclab.plot_orientation_error{ results = { osc }, colour = 1, file = 'oe.png' }"),
             Contains("valid options: channel, title, file, size, results"));
  if (!haveGnuplot()) {
    WARN("gnuplot not installed: Lua 3-D image tests skipped");
    return;
  }
  std::string png = f.eval(R"(osc:plot_3d{ snapshots = 4, targets = { { p = p_target, R = R_target } },
                                           title = "UR5e to a pose", file = "ur5e_3d.png" })");
  CHECK(png == (f.dir() / "ur5e_3d.png").string());
  PngInfo info = readPng(slurp(png));
  CHECK(info.valid);
  CHECK(info.width == 1200);
  CHECK(info.height == 1000);
  // plot_xy on a spatial arm draws the same 3-D picture, not a plane view.
  std::string xy = f.eval(R"(osc:plot_xy{ snapshots = 4, file = "ur5e_xy.svg" })");
  std::string err, text = slurp(xy);
  CHECK(xmlRoot(text, &err) == "svg");
  for (const char* s : {"isometric view", "top (x-y)", "front (x-z)", "side (y-z)", "target frame", "end-effector frame ("})
    CHECK_THAT(text, Contains(s));
  text = slurp(f.eval(R"(osc:plot_3d{ snapshots = 3, tool_frames = "all", file = "tools.svg" })"));
  CHECK_THAT(text, Contains("end-effector frames ("));
  text = slurp(f.eval(R"(osc:plot_3d{ snapshots = 3, tool_frames = false, file = "no_tools.svg" })"));
  CHECK_THAT(text, !Contains("end-effector frame"));
  // Overlays, and the 2-D arm's plot_xy is still the planar picture (800 wide, one panel).
  std::string both = f.eval(R"(osclab.plot_3d{ results = { osc, free }, snapshots = 3, size = { 1000, 800 }, file = "both.png" })");
  CHECK(readPng(slurp(both)).width == 1000);
  std::string planar = f.eval(R"(ct:plot_xy{ file = "planar.svg" })");
  text = slurp(planar);
  CHECK(readPng(slurp(f.eval(R"(ct:plot_xy{ file = "planar.png" })"))).width == 800);
  CHECK_THAT(text, !Contains("isometric view"));

  // The picture of docs/plots.md (tools/update-docs-screenshots.sh copies it to docs/images/): a
  // pose trajectory, 15 cm along a line while turning 0.6 rad about z, drawn with its desired
  // frames at the snapshots.
  REQUIRE(f.run(R"(
    local q0 = ur5e:pose("ready")
    local m = ur5e:model(q0)
    local path = osclab.straight_line{ from = m.p, to = m.p + vec{ 0.0, 0.15, 0.1 }, duration = 1 }
    track = osclab.simulate{ plant = ur5e, q0 = q0, duration = 1.2, rate = 500, label = "OSC",
      controller = osclab.cartesian_computed_torque{ kp = 100, kv = 20 },
      trajectory = osclab.pose_trajectory{ path = path, from = m.R, to = osclab.exp_map{ 0, 0, 0.6 } * m.R, duration = 1 } }
  )") == "");
  std::string docsPicture = f.eval(R"(track:plot_3d{ snapshots = 5,
      title = "UR5e: operational-space control along a pose trajectory", file = "plot_3d_ur5e.png" })");
  Pixels pic = decodePngPixels(slurp(docsPicture));
  CHECK(pic.width == 1200);
  fs::create_directories(OSCLAB_SCREENSHOT_DIR);
  fs::copy_file(docsPicture, fs::path(OSCLAB_SCREENSHOT_DIR) / "plot_3d_ur5e.png", fs::copy_options::overwrite_existing);

  std::string oe = f.eval(R"(osc:plot_orientation_error{ title = "UR5e orientation error", file = "oe.svg" })");
  text = slurp(oe);
  CHECK(xmlRoot(text, &err) == "svg");
  for (const char* s : {"UR5e orientation error", "angle |e_R| [deg]", "rotation vector e_R [deg]", "e_R z"})
    CHECK_THAT(text, Contains(s));
  std::string two = f.eval(R"(osclab.plot_orientation_error{ results = { osc, osc }, file = "oe2.png" })");
  CHECK(readPng(slurp(two)).height == 60 + 4 * 260);
}
