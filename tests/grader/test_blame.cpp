// Whose fault an error is follows where it was raised, never its text (issue 22): a lab whose
// own controller closure fails is not graded even when the submission carries the lab's very
// file name; a student's error stays the student's even when its text quotes the lab's path or
// a lab closure called the failing function; a lab's error that quotes the student's file name
// is the lab's. The same verdict in a graded submission, its results.json, a class and a
// practice run.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <sstream>

#include "grader/grading/grading.hpp"
#include "grader/practice/practice.hpp"
#include "support.hpp"

using namespace osclab::grader;
using osclab::test::readText;
using osclab::test::TempDir;
using osclab::test::writeText;
using Catch::Matchers::Contains;

namespace {

// An instructor's lab as docs/authoring.md shows it: a lab-side controller closure keeping an
// integral state and calling the student's function with an extra argument. `p.fault` picks a
// bug of the lab's own, raised in the closure after t = 0.5 s.
const char* kLab = R"lua(
local arm = osclab.two_link_arm{}
local function run(student, p)
  local integral = vec{ 0, 0 }
  local closure = function(ctx)
    if p.fault == "index" and ctx.t > 0.5 then local y = p.no_such_param.x end
    if p.fault == "quote" and ctx.t > 0.5 then error("the lab cannot use " .. student.file) end
    if p.fault == "catch" and ctx.t > 0.5 then
      local ok = pcall(student.pd, ctx, vec{ 0, 0 })   -- a fault the lab catches ...
      error("the lab's own error after a caught one")  -- ... then one of its own
    end
    local e = ctx.q_d - ctx.q
    if p.fault == "pass" then return student.pd(ctx, e) end  -- the student's torques, passed on
    integral = integral + ctx.dt * e
    return student.pd(ctx, e) + 2 * integral
  end
  return osclab.simulate{ plant = arm, model = arm, q0 = vec{ 0, 0 }, duration = 0.8, rate = 100,
                          trajectory = osclab.set_point{ q = vec{ 0.2, 0.3 } },
                          controller = { name = "pd plus integral", torque = closure } }
end
return osclab.lab{
  id = "11_x", title = "Blame", solution = "../solutions/11_x.lua",
  functions = { { name = "pd", result = "vector", receives = "ctx, e", returns = "tau (2)" } },
  experiments = {
    { name = "track", uses = { "pd" }, params = { fault = FAULT }, run = run },
  },
  checks = {
    { name = "completes", experiment = "track", points = 2,
      check = function(out) return osclab.expect.completed(out) end },
  },
}
)lua";

const char* kReference =
    "local M = {}\nfunction M.pd(ctx, e) return 100 * e - 20 * ctx.qd + ctx.g end\nreturn M\n";

struct Course {
  TempDir dir;
  std::string lab, solution;
};

// labs/11_x.lua with `fault` ("none", "index", "quote", "catch", or "pass": no fault, the
// closure returns the student's torques as they are), its reference
// solutions/11_x.lua, and `student` as <dir>/class/<name>.
void makeCourse(Course& c, const std::string& fault) {
  std::string text = kLab;
  text.replace(text.find("FAULT"), 5, "\"" + fault + "\"");
  c.lab = c.dir / "labs/11_x.lua";
  writeText(c.lab, text);
  writeText(c.dir / "solutions/11_x.lua", kReference);
}

GradeReport gradeAs(const Lab& lab, const Course& c, const std::string& name, const std::string& source) {
  const std::string path = c.dir / ("class/" + name);
  writeText(path, source);
  return gradeOneSubmission(lab, path, computeReferences(lab, ""), "", 1);
}

int practise(const Lab& lab, const std::string& solution, std::string& out) {
  TempDir dir;
  PracticeOptions o;
  o.solution = solution;
  o.outputDirectory = dir.path.string();
  o.jobs = 1;
  o.report = false;
  std::ostringstream os, err;
  const int code = practiceRun(lab, o, os, err);
  out = os.str() + err.str();
  return code;
}

// A student's pd that raises `error(message)` after t = 0.5 s.
std::string failingPd(const std::string& body) {
  return "local M = {}\nfunction M.pd(ctx, e)\n  if ctx.t > 0.5 then " + body +
         " end\n  return 100 * e - 20 * ctx.qd + ctx.g\nend\nreturn M\n";
}

}  // namespace

TEST_CASE("a lab closure's own error is not graded, even for a submission named like the lab's file",
          "[faults][blame]") {
  Course c;
  makeCourse(c, "index");
  auto lab = Lab::load(c.lab);
  // The very name handouts ask for: the lab's error text "labs/11_x.lua:6: ..." contains it.
  const GradeReport r = gradeAs(*lab, c, "11_x.lua", kReference);
  INFO(r.problem);
  CHECK(r.graderError);
  CHECK(r.status == "grader_error");
  CHECK_THAT(r.problem, Contains("attempt to index a nil value"));
  const auto j = nlohmann::json::parse(resultsJson(r));
  CHECK(j["extra_data"]["status"] == "grader_error");
  CHECK(j["tests"].empty());
  // Named otherwise: the same verdict.
  CHECK(gradeAs(*lab, c, "mysub.lua", kReference).status == "grader_error");
  // The practice run of the same file: a lab error, exit 3.
  std::string out;
  CHECK(practise(*lab, c.dir / "class/11_x.lua", out) == kPracticeGraderError);
  INFO(out);
  // A class of them: every row grader_error.
  BatchOptions o;
  o.jobs = 2;
  o.gradebook = c.dir / "g.csv";
  o.progress = false;
  writeText(c.dir / "class/ann/11_x.lua", kReference);
  const auto rows = gradeBatch(*lab, c.dir / "class", o);
  REQUIRE(rows.size() == 3);
  for (const auto& row : rows) CHECK(row.status == "grader_error");
}

TEST_CASE("a lab's error that quotes the student's file name is the lab's", "[faults][blame]") {
  Course c;
  makeCourse(c, "quote");
  auto lab = Lab::load(c.lab);
  const GradeReport r = gradeAs(*lab, c, "mine.lua", kReference);
  INFO(r.problem);
  CHECK(r.status == "grader_error");
  CHECK_THAT(r.problem, Contains("the lab cannot use mine.lua"));
}

TEST_CASE("a student's error caught by the lab, then the lab's own: the lab's", "[faults][blame]") {
  Course c;
  makeCourse(c, "catch");
  auto lab = Lab::load(c.lab);
  const GradeReport r = gradeAs(*lab, c, "mine.lua", failingPd("error('mine fails')"));
  INFO(r.problem);
  CHECK(r.status == "grader_error");
  CHECK_THAT(r.problem, Contains("the lab's own error after a caught one"));
}

TEST_CASE("a student's error stays the student's: quoting the lab's path, or called by a lab closure",
          "[faults][blame]") {
  Course c;
  makeCourse(c, "none");
  auto lab = Lab::load(c.lab);
  struct Case {
    const char* body;
    const char* shown;
  };
  for (const Case& k : {Case{"error('labs/11_x.lua:10: x')", "labs/11_x.lua:10: x"},
                        Case{"error('labs/03_jacobian_transpose.lua:10: x', 0)", "labs/03_jacobian_transpose.lua:10: x"},
                        Case{"local y = nil; return y.x", "attempt to index a nil value"}}) {
    INFO(k.body);
    for (const char* name : {"11_x.lua", "mine.lua"}) {
      INFO(name);
      const GradeReport r = gradeAs(*lab, c, name, failingPd(k.body));
      INFO(r.problem);
      CHECK(r.graded);
      CHECK_FALSE(r.graderError);
      CHECK(r.status == "runtime_error");
      CHECK(r.score == 0);
      REQUIRE(r.checks.size() == 1);
      CHECK_THAT(r.checks[0].output, Contains(k.shown));
    }
  }
  std::string out;
  CHECK(practise(*lab, c.dir / "class/mine.lua", out) == 1);  // the student's: exit 1, not 3
}

TEST_CASE("torques a student returned that the simulation refuses are the student's, passed on by a lab closure",
          "[faults][blame]") {
  Course c;
  makeCourse(c, "pass");
  auto lab = Lab::load(c.lab);
  // Three torques for a two-link arm: refused by the controller binding, which notes the very
  // vector the student's call returned (the closure passed it on untouched).
  const GradeReport r = gradeAs(*lab, c, "three.lua", "local M = {}\nfunction M.pd(ctx, e) return vec{ 1, 2, 3 } end\nreturn M\n");
  INFO(r.problem);
  CHECK_FALSE(r.graderError);
  CHECK(r.status == "runtime_error");
  REQUIRE(r.checks.size() == 1);
  CHECK_THAT(r.checks[0].output, Contains("returned 3 torques, expected 2"));
  // The closure adding its integral term to them: the size mismatch refuses both operands of
  // `+`, one of them the vector the student's call returned -- the student's, never a way to
  // turn a wrong answer into "not graded".
  Course plain;
  makeCourse(plain, "none");
  auto lab2 = Lab::load(plain.lab);
  const GradeReport added = gradeAs(*lab2, plain, "three.lua",
                                    "local M = {}\nfunction M.pd(ctx, e) return vec{ 1, 2, 3 } end\nreturn M\n");
  INFO(added.problem);
  CHECK_FALSE(added.graderError);
  CHECK(added.status == "runtime_error");
  REQUIRE(added.checks.size() == 1);
  CHECK_THAT(added.checks[0].output, Contains("size mismatch in vector(3) + vector(2)"));
  // The reference through the same closure: graded, full marks (the closure itself is sound).
  CHECK(gradeAs(*lab, c, "ref.lua", kReference).fullMarks());
}
