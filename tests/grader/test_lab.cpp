// Loading lab scripts: the declarations, and the errors a lab author sees.
#include <catch2/catch.hpp>

#include "grader/lab/lab.hpp"
#include "support.hpp"

using namespace osclab::grader;
using osclab::test::fixture;
using osclab::test::TempDir;
using osclab::test::writeText;
using Catch::Matchers::Contains;

namespace {

// A lab script whose osclab.lab{} table is `body`, written to a temp folder.
std::string labWith(const TempDir& dir, const std::string& body, const std::string& before = "") {
  const std::string path = dir / "lab.lua";
  writeText(path, before + "return osclab.lab{ id = 't', title = 'T', functions = { { name = 'f' } },\n" + body + " }\n");
  return path;
}

const char* kExperiment = "experiments = { { name = 'e', run = function(s, p) return { x = 1 } end } },\n";

}  // namespace

TEST_CASE("the fixture lab's declarations are read as written", "[lab]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  CHECK(lab->id == "mini_lab");
  CHECK(lab->title == "Mini lab: the grader's test fixture");
  REQUIRE(lab->functions.size() == 3);
  CHECK(lab->functions[1].name == "scale");
  CHECK(lab->functions[1].points == 3);
  REQUIRE(lab->experiments.size() == 3);
  CHECK(lab->experiments[2].controller == "student pd");
  CHECK(lab->experiments[0].uses == std::vector<std::string>{"add"});
  REQUIRE(lab->checks.size() == 7);
  CHECK(lab->totalPoints() == 10);
  CHECK(lab->checks[2].visibility == Visibility::Hidden);
  CHECK(lab->checks[4].visibility == Visibility::AfterDueDate);
  // Only the functions that declare a second parameter not named `_` need the reference's run.
  CHECK_FALSE(lab->checks[0].usesReference);  // function(out, _, c)
  CHECK_FALSE(lab->checks[1].usesReference);  // function(out)
  CHECK(lab->checks[3].usesReference);        // function(out, ref, c)
  CHECK(lab->limits.callSeconds == 1);
  // Paths are resolved against the lab's folder.
  CHECK(lab->solution == fixture("mini_solution.lua"));
}

TEST_CASE("a check reads the reference when it names a second parameter, or takes ...", "[lab]") {
  CHECK(checkUsesReference({"out", "ref", "c"}, false));
  CHECK(checkUsesReference({"out", "ref"}, false));
  CHECK(checkUsesReference({"out"}, true));
  CHECK(checkUsesReference({"out", "_", "c"}, true));
  CHECK_FALSE(checkUsesReference({"out", "_", "c"}, false));
  CHECK_FALSE(checkUsesReference({"out", "_ref", "c"}, false));
  CHECK_FALSE(checkUsesReference({"out"}, false));
  CHECK_FALSE(checkUsesReference({}, false));
}

TEST_CASE("checks with the same merged params share a run, others get their own", "[lab]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  const RunKey adds = lab->runOf(lab->checks[0]), twice = lab->runOf(lab->checks[1]), other = lab->runOf(lab->checks[2]);
  CHECK(adds.key() == twice.key());
  CHECK(adds.name == "arith");
  CHECK(other.key() != adds.key());
  CHECK(other.name == "arith_variant1");
  CHECK(other.params["a"] == -7);
  CHECK(other.params["b"] == 0.5);
}

TEST_CASE("lab script errors name the file, the line or field, what was expected and found", "[lab][errors]") {
  TempDir dir;
  SECTION("a syntax error gives file:line") {
    const std::string p = dir / "lab.lua";
    writeText(p, "local x = \nreturn osclab.lab{ id = }\n");
    CHECK_THROWS_WITH(Lab::load(p), Contains("lab.lua:2:"));
  }
  SECTION("reading an undefined global is an error with a traceback of the lab's code") {
    const std::string p = labWith(dir, kExperiment, "local function helper() return undefined_thing end\nhelper()\n");
    CHECK_THROWS_WITH(Lab::load(p), Contains("lab.lua:1: undefined global 'undefined_thing'") &&
                                        Contains("stack traceback:") && Contains("lab.lua:2"));
  }
  SECTION("the traceback shows the lab's frames, not the bindings' C functions") {
    const std::string p = labWith(dir, kExperiment, "osclab.two_link_arm{ l1 = 'long' }\n");
    try {
      Lab::load(p);
      FAIL("expected a LabError");
    } catch (const LabError& e) {
      CHECK_THAT(e.what(), Contains("lab.lua:1:"));
      CHECK_THAT(e.what(), !Contains("[C]"));
    }
  }
  SECTION("an unknown field lists the valid ones") {
    const std::string p = labWith(dir, std::string(kExperiment) +
        "checks = { { name = 'c', experiment = 'e', points = 1, tolerence = 1, check = function(o) return true end } }");
    CHECK_THROWS_WITH(Lab::load(p), Contains("checks[1]: unknown field 'tolerence'") && Contains("tolerance"));
  }
  SECTION("a check on an unknown experiment names the ones there are") {
    const std::string p = labWith(dir, std::string(kExperiment) +
        "checks = { { name = 'c', experiment = 'nope', points = 1, check = function(o) return true end } }");
    CHECK_THROWS_WITH(Lab::load(p), Contains("checks[1].experiment: expected one of e, got 'nope'"));
  }
  SECTION("a mistyped param of a check is caught") {
    const std::string p = dir / "lab.lua";
    writeText(p, "return osclab.lab{ id = 't', title = 'T', functions = { { name = 'f' } },\n"
                 "experiments = { { name = 'e', params = { target = 1 }, run = function(s, p) return {} end } },\n"
                 "checks = { { name = 'c', experiment = 'e', points = 1, params = { targte = 2 }, check = function(o) return true end } } }\n");
    CHECK_THROWS_WITH(Lab::load(p), Contains("checks[1].params.targte: not a param of experiment 'e' (its params: target)"));
  }
  SECTION("points must be numbers") {
    const std::string p = labWith(dir, std::string(kExperiment) +
        "checks = { { name = 'c', experiment = 'e', points = 'two', check = function(o) return true end } }");
    CHECK_THROWS_WITH(Lab::load(p), Contains("checks[1].points: expected a number, got a string"));
  }
  SECTION("visibility must be one of Gradescope's") {
    const std::string p = labWith(dir, std::string(kExperiment) +
        "checks = { { name = 'c', experiment = 'e', points = 1, visibility = 'secret', check = function(o) return true end } }");
    CHECK_THROWS_WITH(Lab::load(p), Contains("visibility: expected \"visible\", \"hidden\"") && Contains("got \"secret\""));
  }
  SECTION("function points that disagree with the checks' points") {
    // docs/authoring.md: a function's points are those of the checks on the experiments that
    // use it; functions sharing experiments declare all or none, and agree together.
    const std::string p = dir / "lab.lua";
    auto lab = [&](const std::string& functions, const std::string& uses, double checkPoints) {
      writeText(p, "return osclab.lab{ id = 't', title = 'T', functions = { " + functions + " },\n"
                   "experiments = { { name = 'e', uses = { " + uses + " }, run = function(s, p) return { x = 1 } end },\n"
                   "                { name = 'free', run = function(s, p) return { x = 1 } end } },\n"
                   "checks = { { name = 'c', experiment = 'e', points = " + std::to_string(checkPoints) +
                   ", check = function(o) return true end },\n"
                   "           { name = 'other', experiment = 'free', points = 4, check = function(o) return true end } } }\n");
      return p;
    };
    // One function: declared 5, its experiment's checks give 2 (the 4 points of 'free' use no function).
    CHECK_THROWS_WITH(Lab::load(lab("{ name = 'f', points = 5 }", "'f'", 2)),
                      Contains("lab.lua: functions[1].points: 'f' declares 5 points, but the checks on e give 2"));
    CHECK_NOTHROW(Lab::load(lab("{ name = 'f', points = 2 }", "'f'", 2)));
    CHECK(Lab::load(lab("{ name = 'f', points = 2 }", "'f'", 2))->totalPoints() == 6);
    // A function no experiment uses can only declare 0.
    CHECK_THROWS_WITH(Lab::load(lab("{ name = 'f', points = 1 }, { name = 'g' }", "'g'", 2)),
                      Contains("'f' declares 1 point, but no experiment uses it"));
    // Two functions sharing the experiment: their points together.
    CHECK_NOTHROW(Lab::load(lab("{ name = 'f', points = 1.5 }, { name = 'g', points = 0.5 }", "'f', 'g'", 2)));
    CHECK_THROWS_WITH(Lab::load(lab("{ name = 'f', points = 2 }, { name = 'g', points = 1 }", "'f', 'g'", 2)),
                      Contains("functions[1].points: 'f' and 'g' share experiments and declare 3 points together, "
                               "but the checks on e give 2"));
    // ... all or none.
    CHECK_THROWS_WITH(Lab::load(lab("{ name = 'f', points = 2 }, { name = 'g' }", "'f', 'g'", 2)),
                      Contains("'f' declares points but 'g' does not, though they share experiments: declare points "
                               "for all of 'f' and 'g' or for none"));
    CHECK_NOTHROW(Lab::load(lab("{ name = 'f' }, { name = 'g' }", "'f', 'g'", 2)));
  }
  SECTION("a script that does not return osclab.lab{}") {
    const std::string p = dir / "lab.lua";
    writeText(p, "return { id = 'x' }\n");
    CHECK_THROWS_WITH(Lab::load(p), Contains("must end with `return osclab.lab{ ... }`, it returned a table"));
  }
  SECTION("a missing script") {
    CHECK_THROWS_WITH(Lab::load(dir / "nope.lua"), Contains("nope.lua: no such lab script"));
  }
  SECTION("a bad id") {
    const std::string p = dir / "lab.lua";
    writeText(p, "return osclab.lab{ id = 'a b', title = 'T', functions = {}, " + std::string(kExperiment) + "}\n");
    CHECK_THROWS_WITH(Lab::load(p), Contains("osclab.lab.id: expected letters, digits"));
  }
}

TEST_CASE("lab arguments reach the script as ... and osclab.args", "[lab]") {
  TempDir dir;
  const std::string p = dir / "lab.lua";
  writeText(p, "local first = ...\n"
               "assert(first == 'fast', 'first argument: ' .. tostring(first))\n"
               "assert(osclab.args[1] == 'fast')\n"
               "assert(osclab.args.kp == 400 and math.type(osclab.args.kp) == 'integer')\n"
               "assert(osclab.args.name == 'x1')\n"
               "return osclab.lab{ id = 't', title = 'T', functions = {}, " + std::string(kExperiment) + "}\n");
  CHECK_NOTHROW(Lab::load(p, {"fast", "kp=400", "name=x1"}));
}

TEST_CASE("osclab.expect writes expected and seen values", "[lab][expect]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  lua_State* L = lab->L();
  auto run = [&](const std::string& code) {
    REQUIRE(luaL_loadstring(L, code.c_str()) == LUA_OK);
    std::string error;
    REQUIRE(protectedCall(L, 0, 2, error));
    std::pair<bool, std::string> r{lua_toboolean(L, -2) != 0, lua_tostring(L, -1) ? lua_tostring(L, -1) : ""};
    lua_settop(L, 0);
    return r;
  };
  auto [ok1, d1] = run("return osclab.expect.near(vec{1, 2.05}, vec{1, 2}, 0.01, 'final q')");
  CHECK_FALSE(ok1);
  CHECK(d1 == "final q: expected [1, 2] ± 0.01, seen [1, 2.05] (off by 0.05)");
  auto [ok2, d2] = run("return osclab.expect.near(3, 3.0005, 1e-3)");
  CHECK(ok2);
  auto [ok3, d3] = run("return osclab.expect.at_most(0 / 0, 1e-3, 'final error')");
  CHECK_FALSE(ok3);  // NaN never passes
  CHECK(d3 == "final error: expected <= 0.001, seen nan");
  auto [ok4, d4] = run("return osclab.expect.near(vec{1, 2, 3}, {1, 2}, 1)");
  CHECK_FALSE(ok4);
  CHECK(d4 == "expected 2 values [1, 2], seen 3 values [1, 2, 3]");
  auto [ok5, d5] = run("return osclab.expect.near(nil, 1, 1, 'x')");
  CHECK_FALSE(ok5);
  CHECK(d5 == "x: expected 1 ± 1, seen nothing (nil)");
  auto [ok6, d6] = run("return osclab.expect.all({ true, 'a' }, { false, 'b failed' }, { osclab.expect.at_most(2, 1, 'c') })");
  CHECK_FALSE(ok6);
  CHECK(d6 == "b failed; c: expected <= 1, seen 2");
  // The three spellings of expect.all, including calls cut to their first result.
  auto [ok8, d8] = run("return osclab.expect.all(osclab.expect.near(1, 2, 0.1, 'a'), osclab.expect.at_most(3, 5, 'b'))");
  CHECK_FALSE(ok8);
  CHECK(d8 == "a: expected 2 ± 0.1, seen 1 (off by 1)");
  auto [ok9, d9] = run("local ok, d = osclab.expect.near(1, 1, 0.1); local ok2, d2 = osclab.expect.at_least(0, 1, 'c')\n"
                       "return osclab.expect.all(ok, d, ok2, d2)");
  CHECK_FALSE(ok9);
  CHECK(d9 == "c: expected >= 1, seen 0");
  auto [ok10, d10] = run("return osclab.expect.all(osclab.expect.completed({ status = 'completed' }), osclab.expect.near(1, 1, 0))");
  CHECK(ok10);
  CHECK(d10 == "all passed");
  auto [ok7, d7] = run("return osclab.expect.at_least(mat{{1, 2}}, 1, 'x')");
  CHECK_FALSE(ok7);
  CHECK(d7 == "x: expected >= 1, seen a userdata");
}

TEST_CASE("osclab.labkit: the lab helpers against closed forms and the engine's own summary", "[lab][labkit]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  lua_State* L = lab->L();
  auto number = [&](const std::string& code) {
    REQUIRE(luaL_loadstring(L, code.c_str()) == LUA_OK);
    std::string error;
    INFO(code);
    REQUIRE(protectedCall(L, 0, 1, error));
    double v = lua_tonumber(L, -1);
    lua_settop(L, 0);
    return v;
  };
  using Catch::Matchers::WithinAbs;
  SECTION("merge: later tables over earlier ones, a new table, nil skipped") {
    CHECK(number("local a = { x = 1, y = 2 }; local m = osclab.labkit.merge(a, nil, { y = 3, z = 4 })\n"
                 "return (m.x == 1 and m.y == 3 and m.z == 4 and a.y == 2 and m ~= a) and 1 or 0") == 1);
  }
  SECTION("two_link_ik: forward kinematics of the answer is the target, on both elbows") {
    // x = l1 (cos q1) + l2 cos(q1 + q2), y likewise with sin (theory.md).
    const char* fk = "local kit = osclab.labkit\n"
                     "local function fk(q, l1, l2) return { l1 * math.cos(q[1]) + l2 * math.cos(q[1] + q[2]),"
                     " l1 * math.sin(q[1]) + l2 * math.sin(q[1] + q[2]) } end\n";
    CHECK_THAT(number(std::string(fk) + "local q = kit.two_link_ik({ 0.9, 1.1 }, 1.0, 0.8)\n"
                      "local x = fk(q, 1.0, 0.8); return math.max(math.abs(x[1] - 0.9), math.abs(x[2] - 1.1))"),
               WithinAbs(0, 1e-12));
    CHECK(number(std::string(fk) + "return kit.two_link_ik({ 0.9, 1.1 }, 1.0, 0.8)[2]") > 0);
    CHECK(number(std::string(fk) + "return kit.two_link_ik({ 0.9, 1.1 }, 1.0, 0.8, 'up')[2]") < 0);
    CHECK_THAT(number(std::string(fk) + "local q = kit.two_link_ik({ 1.2, -0.5 }, 1, 1, 'up')\n"
                      "local x = fk(q, 1, 1); return math.max(math.abs(x[1] - 1.2), math.abs(x[2] + 0.5))"),
               WithinAbs(0, 1e-12));
    // Out of reach: the arm stretched (q2 = 0) and pointing at the target.
    CHECK_THAT(number(std::string(fk) + "return kit.two_link_ik({ 3, 4 }, 1, 1)[2]"), WithinAbs(0, 1e-15));
    CHECK_THAT(number(std::string(fk) + "return kit.two_link_ik({ 3, 4 }, 1, 1)[1] - math.atan(4, 3)"), WithinAbs(0, 1e-15));
  }
  SECTION("path_distance: the largest row distance and its row; a shorter path is infinitely far") {
    CHECK(number("local d, at = osclab.labkit.path_distance(mat{ {0, 0}, {1, 1}, {2, 2} }, mat{ {0, 0}, {4, 5}, {2, 3} })\n"
                 "return (d == 5 and at == 2) and 1 or 0") == 1);  // (3, 4) apart in row 2
    CHECK(number("local d, at = osclab.labkit.path_distance(mat{ {0, 0}, {1, 1} }, mat{ {0, 0} })\n"
                 "return (d == math.huge and at == 1) and 1 or 0") == 1);
  }
  SECTION("final_x and tip_path agree with the Result's own final_x and x channel") {
    const char* sim = "local kit = osclab.labkit\n"
                      "local res = osclab.simulate{ plant = osclab.two_link_arm{}, controller = osclab.joint_pd{ kp = 50, kv = 10 },\n"
                      "  trajectory = osclab.set_point{ q = vec{ 0.5, 0.5 } }, q0 = vec{ 0, 0.3 }, duration = 0.05, rate = 1000 }\n";
    CHECK(number(std::string(sim) + "return (kit.final_x(res) - res.final_x):norm()") == 0);
    CHECK(number(std::string(sim) + "local p = kit.tip_path(res, 10); local x = res.x\n"
                                    "local n = p:size(); local worst = 0\n"
                                    "for k = 1, n do worst = math.max(worst, math.abs(p[k][1] - x[1 + 10 * (k - 1)][1]),"
                                    " math.abs(p[k][2] - x[1 + 10 * (k - 1)][2])) end\n"
                                    "return (n == math.floor((#x - 1) / 10) + 1) and worst or -1") == 0);
  }
  SECTION("model_at: Lambda = (J M^-1 J^T)^-1 from its own M and J, and qdd = M^-1 (tau - C qd - g)") {
    CHECK_THAT(number("local m = osclab.labkit.model_at(osclab.two_link_arm{}, vec{ 0.3, 1.1 }, vec{ 0.5, -0.2 }, vec{ 1, 2 })\n"
                      "local L = (m.J * m.M:inverse() * m.J:transpose()):inverse()\n"
                      "local qdd = m.M:inverse() * (vec{ 1, 2 } - m.Cqd - m.g)\n"
                      "return (L - m.Lambda):norm() / m.Lambda:norm() + (qdd - m.qdd):norm() / qdd:norm()"),
               WithinAbs(0, 1e-12));
  }
}
