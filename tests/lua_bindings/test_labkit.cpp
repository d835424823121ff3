// osclab.labkit's figure and summary helpers (lua_bindings/labkit.lua): what they write against
// the direct calls they stand for, and the notes against the rule they implement.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lua_fixture.hpp"

using osclab::test::LuaFixture;

namespace {

/// A lab-script state with osclab.labkit, as a lab gets it (grader/lab.cpp openLabHelpers).
struct LabkitFixture : LuaFixture {
  LabkitFixture() {
    lua_getglobal(L, "osclab");
    osclab::lua::pushLabkit(L);
    lua_setfield(L, -2, "labkit");
    lua_pop(L, 1);
    run(R"(kit = osclab.labkit
      res = osclab.simulate{ plant = osclab.two_link_arm(), controller = osclab.computed_torque{ kp = 100, kv = 20 },
        trajectory = osclab.set_point{ q = {0.4, 0.2} }, duration = 0.2, label = "ct" })");
  }
};

std::string outFile(const std::string& name) { return std::string(OSCLAB_TEST_OUT) + "/" + name; }

std::string contents(const std::string& name) {
  std::ifstream f(outFile(name), std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

TEST_CASE("labkit.plot_notes: one note per experiment whose plots were skipped, in name order", "[lua][labkit]") {
  LabkitFixture lua;
  lua.run(R"(
    lines = { "first" }
    back = kit.plot_notes({ b = { plots_skipped = "no gnuplot" }, a = { plots_skipped = "bad title" },
                            c = { rms = 1 }, d = 3 }, lines)
    fresh = kit.plot_notes({ x = { plots_skipped = "why" } })
    none = kit.plot_notes({ c = { rms = 1 } }, { "only" }))");
  CHECK(lua.boolean("back == lines"));
  CHECK(lua.number("#lines") == 3);
  CHECK(lua.string("lines[1]") == "first");
  CHECK(lua.string("lines[2]") == "plots of a skipped: bad title");
  CHECK(lua.string("lines[3]") == "plots of b skipped: no gnuplot");
  CHECK(lua.number("#fresh") == 1);
  CHECK(lua.string("fresh[1]") == "plots of x skipped: why");
  CHECK(lua.number("#none") == 1);
}

TEST_CASE("labkit.figures: nothing in a graded run; in a practice run the files of the direct calls", "[lua][labkit]") {
  LabkitFixture lua;
  std::filesystem::remove_all(outFile("labkit"));
  SECTION("a graded run (run.plots false) draws nothing and skips nothing") {
    lua.run(R"(called = false
      why = kit.figures({ name = "labkit/graded", plots = false }, function(f) called = true; f.csv(res) end))");
    CHECK_FALSE(lua.boolean("called"));
    CHECK(lua.boolean("why == nil"));
    CHECK_FALSE(std::filesystem::exists(outFile("labkit/graded.csv")));
  }
  SECTION("CSVs and a plot named after the experiment, byte for byte those of the direct calls") {
    lua.run(R"(
      why = kit.figures({ name = "labkit/practice", plots = true }, function(f)
        f.csv(res)
        f.csv(res, "_again")
        f.joints(res, "Joint angles")
        f.joints({ res, res }, "Joint 2 of two runs", 2)
      end)
      res:csv("labkit/direct.csv")
      res:plot{ "q", title = "Joint angles", file = "labkit/direct_q.png" }
      osclab.plot{ results = { res, res }, channel = "q", components = 2, title = "Joint 2 of two runs",
                   file = "labkit/direct_q2.png" })");
    CHECK(lua.boolean("why == nil"));
    const std::string csv = contents("labkit/direct.csv");
    REQUIRE_FALSE(csv.empty());
    CHECK(contents("labkit/practice.csv") == csv);
    CHECK(contents("labkit/practice_again.csv") == csv);
    const std::string png = contents("labkit/direct_q.png");
    if (!png.empty()) {  // gnuplot installed: the same picture
      CHECK(contents("labkit/practice_q.png") == png);
      CHECK(contents("labkit/practice_q2.png") == contents("labkit/direct_q2.png"));
    }
  }
  SECTION("a figure that fails: its error is returned, the figures after it are not drawn") {
    lua.run(R"(
      why = kit.figures({ name = "labkit/failing", plots = true }, function(f)
        f.csv(res)
        f.joints(res, "no such joint", 5)
        f.csv(res, "_after")
      end))");
    CHECK_THAT(lua.string("why"), Catch::Matchers::Contains("component"));
    CHECK(std::filesystem::exists(outFile("labkit/failing.csv")));
    CHECK_FALSE(std::filesystem::exists(outFile("labkit/failing_after.csv")));
  }
}
