// What a student reads when their code goes wrong: the mistake named as theirs (function, file
// and line, what it returned, what was expected), each error once with the checks it cost, and
// no lab traceback unless asked for (issue 13). Lines are computed from the solution's text,
// tostring's output from the API itself.
#include <catch2/catch.hpp>

#include <regex>
#include <sstream>

#include "grader/lab/lab.hpp"
#include "grader/practice/practice.hpp"
#include "grader/lab/runner.hpp"
#include "support.hpp"

extern "C" {
#include <lauxlib.h>
}

using namespace osclab::grader;
using Catch::Matchers::Contains;
using osclab::test::fixture;
using osclab::test::TempDir;
using osclab::test::writeText;

namespace {

struct Practice {
  int code;
  std::string out;
};

Practice practise(const std::string& labFile, const std::string& solution, bool verbose = false) {
  auto lab = Lab::load(fixture(labFile));
  TempDir out;
  PracticeOptions o;
  o.solution = solution;
  o.outputDirectory = out.path.string();
  o.jobs = 2;
  o.verbose = verbose;
  std::ostringstream os, err;
  const int code = practiceRun(*lab, o, os, err);
  return {code, os.str() + err.str()};
}

/// The 1-based line of `text` that contains `needle` (the reference a student would look up).
int lineOf(const std::string& text, const std::string& needle) {
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n)
    if (line.find(needle) != std::string::npos) return n;
  FAIL("no line with " << needle);
  return 0;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + what.size())) ++n;
  return n;
}

const char* kInverse = "function M.inverse(A) return A:inverse() end\n";

}  // namespace

TEST_CASE("a function returning the wrong kind of value is named with its file and line", "[messages]") {
  TempDir dir;
  const std::string path = dir / "mine.lua";
  const std::string text = "local M = {}\n\n"
                           "function M.inverse(A)\n"
                           "  return { { 0.5, 0 }, { 0, 0.25 } }   -- a table, not a matrix\n"
                           "end\n"
                           "function M.controller(ctx)\n"
                           "  local tau = 100 * (ctx.q_d - ctx.q)   -- and no return\n"
                           "end\n"
                           "return M\n";
  writeText(path, text);
  const Practice p = practise("messages/lab.lua", path);
  INFO(p.out);
  CHECK(p.code == 1);  // the student's fault: not a grader error (3)
  const std::string at = path + ":" + std::to_string(lineOf(text, "function M.inverse"));
  CHECK_THAT(p.out, Contains("inverse (" + at + ") returned a table; expected a matrix (the inverse of A (2x2)): "
                             "build one with mat{...}"));
  const std::string ctl = path + ":" + std::to_string(lineOf(text, "function M.controller"));
  CHECK_THAT(p.out, Contains("controller (" + ctl + ") returned nothing (nil); expected a vector (tau (2))"));
  CHECK_THAT(p.out, !Contains("[C]") && !Contains("stack traceback") && !Contains("lab error"));
}

TEST_CASE("a controller's wrong torques name the student's function and line", "[messages]") {
  TempDir dir;
  const std::string path = dir / "mine.lua";
  const std::string text = std::string("local M = {}\n") + kInverse +
                           "function M.controller(ctx)\n  return vec{ 1, 2, 3 }\nend\nreturn M\n";
  writeText(path, text);
  const Practice p = practise("messages/lab.lua", path);
  INFO(p.out);
  const std::string at = path + ":" + std::to_string(lineOf(text, "function M.controller"));
  CHECK(p.code == 1);  // the student's torques: the student's fault, not a grader error (3)
  CHECK_THAT(p.out, Contains("at t = 0 s: controller 'controller (" + at + ")' returned 3 torques, expected 2"));
  CHECK_THAT(p.out, !Contains("function defined at"));
}

TEST_CASE("one error is printed once, with the checks it cost", "[messages]") {
  TempDir dir;
  const std::string path = dir / "mine.lua";
  writeText(path, std::string("local M = {}\n") + kInverse +
                      "function M.controller(ctx)\n  return ctx.xd\nend\nreturn M\n");
  const Practice p = practise("messages/lab.lua", path);
  INFO(p.out);
  // Both control runs stop on the same line: one message for the two, naming what it cost.
  const std::string error = "Context has no field 'xd'";
  CHECK(count(p.out, error) == 1);
  CHECK_THAT(p.out, Contains("control_a, control_b: "));
  CHECK_THAT(p.out, Contains("this cost 2 checks (3 points): 'control a completes', 'control b completes'"));
  CHECK(count(p.out, "stopped with the error above") == 2);
  // Suggested by meaning first (xd is the task velocity xdot), then by spelling.
  CHECK_THAT(p.out, Contains("did you mean 'xdot' or 'qd'"));
}

TEST_CASE("a check without a message is not named twice", "[messages]") {
  TempDir dir;
  const std::string path = dir / "mine.lua";
  writeText(path, "local M = {}\nfunction M.inverse(A) return A end\n"
                  "function M.controller(ctx) return 100 * (ctx.q_d - ctx.q) - 20 * ctx.qd + ctx.g end\nreturn M\n");
  const Practice p = practise("messages/lab.lua", path);
  INFO(p.out);
  CHECK_THAT(p.out, Contains("FAIL  0/1    the inverse is right"));
  CHECK(count(p.out, "the inverse is right") == 1);
  CHECK_THAT(p.out, Contains("Test Failed\n") && Contains("||A^-1 - inverse(A)||: expected <= 1e-12"));
}

TEST_CASE("print of vectors and matrices in a solution shows them as tostring does", "[messages]") {
  TempDir dir;
  const std::string path = dir / "mine.lua";
  writeText(path, "local M = {}\nfunction M.inverse(A) print(vec{ 1, 2.5 }, A, 3, nil) return A:inverse() end\n"
                  "function M.controller(ctx) return 100 * (ctx.q_d - ctx.q) - 20 * ctx.qd + ctx.g end\nreturn M\n");
  const Practice p = practise("messages/lab.lua", path);
  // The reference text: the API's own tostring of the same values, in a lab's state.
  auto lab = Lab::load(fixture("messages/lab.lua"));
  lua_State* L = lab->L();
  REQUIRE(luaL_dostring(L, "return tostring(vec{ 1, 2.5 }) .. '\\t' .. tostring(mat{ { 2, 0 }, { 0, 4 } })") == LUA_OK);
  const std::string expected = std::string(lua_tostring(L, -1)) + "\t3\tnil";
  lua_settop(L, 0);
  INFO(p.out);
  CHECK_THAT(expected, Contains("vec{ 1, 2.5 }"));
  std::string printed = expected;
  printed = std::regex_replace(printed, std::regex("\n"), "\n    ");  // the report indents each line
  CHECK_THAT(p.out, Contains("inverse: your code printed:\n    " + printed));
}

TEST_CASE("a lab's own error shows its traceback only with --verbose", "[messages]") {
  const Practice quiet = practise("messages/lab_error.lua", "");
  INFO(quiet.out);
  CHECK(quiet.code == kPracticeGraderError);
  CHECK_THAT(quiet.out, Contains("lab_error.lua:2: attempt to index a nil value (field 'missing')"));
  CHECK_THAT(quiet.out, !Contains("stack traceback") && Contains("--verbose shows the lab's traceback"));
  const Practice verbose = practise("messages/lab_error.lua", "", true);
  INFO(verbose.out);
  CHECK_THAT(verbose.out, Contains("stack traceback"));
}

TEST_CASE("a declared function the reference solution lacks is a lab error at load time", "[messages][lab]") {
  CHECK_THROWS_WITH(Lab::load(fixture("messages/missing_in_reference.lua")),
                    Contains("missing_in_reference.lua: functions[2]: the reference solution") &&
                        Contains("reference.lua does not define 'posture_controller'"));
  CHECK_NOTHROW(Lab::load(fixture("messages/lab.lua")));  // its reference defines both
}

TEST_CASE("the singular poses a run met are noted under the table and in report.html", "[messages][singularity]") {
  auto lab = Lab::load(fixture("messages/singular.lua"));
  TempDir out;
  PracticeOptions o;
  o.outputDirectory = out.path.string();
  o.jobs = 2;
  std::ostringstream os, err;
  const int code = practiceRun(*lab, o, os, err);
  const std::string text = os.str() + err.str();
  INFO(text);
  CHECK(code == 0);
  // The line out of reach: the crossings, from the Lua result's events (the lab's check counts
  // them there), summed up once with the first in full.
  CHECK_THAT(text, Contains("PASS  1/1    the crossings are in result.events"));
  const std::regex crossed("line: the arm passed through a singular pose [0-9]+ times between t = [0-9.]+ s and t = "
                           "[0-9.]+ s \\(result.events lists them\\)\\. The first at t = [0-9.]+ s \\(det J went from "
                           "[-0-9.e]+ at t = [0-9.]+ s to [-0-9.e]+ at t = [0-9.]+ s; q2 went through 0\\)");
  CHECK(std::regex_search(text, crossed));
  // Started at q2 = 0: why the arm did not move, and what to do.
  CHECK_THAT(text, Contains("stuck: singular J at t = 0 s: InverseJacobian: J is singular") &&
                       Contains("so tau = g(q): the arm does not move towards the target. Start it off the singular pose"));
  CHECK_THAT(text, Contains("PASS  1/1    the arm at q2 = 0 stays"));
  const std::string page = osclab::test::readText(out / "report.html");
  CHECK_THAT(page, Contains("line: the arm passed through a singular pose") &&
                       Contains("the arm does not move towards the target"));
}

TEST_CASE("lab 03's jacobian check names no worst case when every case is exact", "[messages][labs]") {
  auto lab = Lab::load(fixture("../../../labs/03_jacobian_transpose.lua"));
  int index = -1;
  for (std::size_t i = 0; i < lab->checks.size(); ++i)
    if (lab->checks[i].experiment == "jacobian" && index < 0) index = static_cast<int>(i);
  REQUIRE(index >= 0);
  auto judged = [&](const osclab::grader::Json& outcome) {
    RunRecord run;
    run.ok = true;
    run.outcome = outcome;
    return judge(*lab, index, run, nullptr);
  };
  const CheckVerdict exact = judged({{"deviation", 0.0}, {"worst", ""}});
  INFO(exact.output);
  CHECK(exact.passed);
  CHECK_THAT(exact.output, Contains("(0 in every case)") && !Contains("worst at )"));
  const CheckVerdict off = judged({{"deviation", 0.5}, {"worst", "q = (0.1, 0.2), l1 = 1, l2 = 1"}});
  INFO(off.output);
  CHECK_FALSE(off.passed);
  CHECK_THAT(off.output, Contains("(worst at q = (0.1, 0.2), l1 = 1, l2 = 1)"));
}
