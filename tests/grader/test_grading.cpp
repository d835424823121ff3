// Grading one submission: every check in its worker, partial credit, broken submissions losing
// only what they break, and the same verdicts twice.
#include <catch2/catch.hpp>

#include <chrono>
#include <regex>

#include "grader/grading/grading.hpp"
#include "grader/sandbox/student_state.hpp"
#include "support.hpp"

using namespace osclab::grader;
using osclab::test::fixture;
using osclab::test::TempDir;
using Catch::Matchers::Contains;

namespace {

GradeReport grade(const Lab& lab, const std::string& file, int jobs = 0) {
  Solution s{file, std::filesystem::path(file).filename().string(), false};
  TempDir out;
  return gradeSubmission(lab, s, computeReferences(lab, out.path.string()), out.path.string(), jobs);
}

// Reports with their timings taken out: results.json's execution_time, JUnit's time attributes.
std::string withoutTimings(const std::string& text) {
  std::string s = std::regex_replace(text, std::regex("\"execution_time\": [0-9.e+-]+"), "\"execution_time\": T");
  return std::regex_replace(s, std::regex("time=\"[0-9.]+\""), "time=\"T\"");
}

const CheckReport& check(const GradeReport& r, const std::string& name) {
  for (const auto& c : r.checks)
    if (c.name == name) return c;
  FAIL("no check named " << name);
  throw;
}

double scoreOf(const GradeReport& r, const std::vector<std::string>& names) {
  double s = 0;
  for (const auto& n : names) s += check(r, n).score;
  return s;
}

const std::vector<std::string> kArith = {"adds", "adds twice", "adds other numbers"};
const std::vector<std::string> kVector = {"scales like the reference", "scales by another factor"};
const std::vector<std::string> kControl = {"settles", "settles fast (partial credit)"};

}  // namespace

TEST_CASE("the reference solution gets full marks, hidden checks included", "[grading]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  GradeReport r = grade(*lab, fixture("mini_solution.lua"));
  INFO(textReport(r, false));
  CHECK(r.graded);
  CHECK(r.maxScore == 10);
  CHECK(r.score == 10);
  CHECK(r.fullMarks());
  CHECK(r.problem.empty());
  for (const auto& c : r.checks) CHECK(c.passed);
  CHECK(check(r, "adds").number == "1.1");
  CHECK(check(r, "adds other numbers").number == "1.3");
  CHECK(check(r, "settles").number == "3.1");
  CHECK(check(r, "adds other numbers").visibility == "hidden");
}

TEST_CASE("the starter gets nothing for what it leaves undone", "[grading]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  GradeReport r = grade(*lab, fixture("mini_starter.lua"));
  INFO(textReport(r, false));
  CHECK(r.score == 0);
  // The failure says what was expected and what was seen.
  CHECK_THAT(check(r, "adds").output, Contains("Test Failed: add(a, b) should return a + b") &&
                                          Contains("add(2, 3): expected 5 ± 1e-12, seen 0"));
  CHECK_THAT(check(r, "scales like the reference").output, Contains("expected [3, 6] ± 1e-12, seen [0, 0]"));
}

TEST_CASE("a broken submission loses what it breaks and keeps the rest", "[grading][broken]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));

  SECTION("a syntax error: zero everywhere, the message names the file and line") {
    GradeReport r = grade(*lab, fixture("subs/syntax_error.lua"));
    CHECK(r.score == 0);
    CHECK(r.status == "syntax_error");
    for (const auto& c : r.checks) CHECK_THAT(c.output, Contains("syntax_error.lua:4:"));
    CHECK_THAT(r.problem, Contains("syntax_error.lua:4:"));
  }
  SECTION("a missing function: zero for the checks that call it, full marks for the rest") {
    GradeReport r = grade(*lab, fixture("subs/missing_scale.lua"));
    INFO(textReport(r, false));
    CHECK(scoreOf(r, kVector) == 0);
    CHECK(scoreOf(r, kArith) == 4);
    CHECK(scoreOf(r, kControl) == 3);
    CHECK(r.score == 7);
    CHECK(r.status == "runtime_error");
    CHECK_THAT(check(r, "scales like the reference").output, Contains("scale"));
  }
  SECTION("a wrong return type: zero for what it affects, with what was wrong") {
    GradeReport r = grade(*lab, fixture("subs/wrong_type.lua"));
    INFO(textReport(r, false));
    CHECK(scoreOf(r, kVector) == 0);
    CHECK(r.score == 7);
    CHECK_THAT(check(r, "scales like the reference").output, Contains("function"));
  }
  SECTION("a runtime error inside a controller: that experiment fails with the student's file:line") {
    GradeReport r = grade(*lab, fixture("subs/runtime_error.lua"));
    INFO(textReport(r, false));
    CHECK(scoreOf(r, kControl) == 0);
    CHECK(r.score == 7);
    CHECK_THAT(check(r, "settles").output, Contains("runtime_error.lua:5:"));
  }
  SECTION("an endless loop: stopped, zero for its checks, the others graded") {
    GradeReport r = grade(*lab, fixture("subs/hangs.lua"));
    INFO(textReport(r, false));
    CHECK(scoreOf(r, kArith) == 0);
    CHECK(r.score == 6);
    CHECK(r.status == "timeout");
    CHECK_THAT(check(r, "adds").output, Contains("timeout") && Contains("hangs.lua") && Contains("add"));
  }
  SECTION("a worker that dies in the lab's code, not the solution's, is a grader error: not graded") {
    // The fixture lab's experiment exits its worker when add returns -999: outside the
    // solution's code, so not the student's crash.
    GradeReport r = grade(*lab, fixture("subs/crashes.lua"));
    INFO(textReport(r, false));
    CHECK(!r.graded);
    CHECK(r.graderError);
    CHECK(r.status == "grader_error");
    CHECK(r.score == 0);
    CHECK_THAT(r.problem, Contains("experiment 'arith'") && Contains("died outside the solution's code"));
    for (const auto& c : r.checks) CHECK(c.graderProblem);
  }
  SECTION("partial credit: a slow but correct controller gets half of the settling-time check") {
    GradeReport r = grade(*lab, fixture("subs/slow_pd.lua"));
    INFO(textReport(r, false));
    CHECK(check(r, "settles").score == 2);
    CHECK(check(r, "settles fast (partial credit)").score == 0.5);
    CHECK_THAT(check(r, "settles fast (partial credit)").output, Contains("Partial credit (50%)"));
    CHECK(r.score == 9.5);
    CHECK(r.status == "graded");  // every run completed; a check lost points
  }
}

TEST_CASE("grading the same submission twice gives identical results apart from timings", "[grading][determinism]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  for (const char* file : {"mini_solution.lua", "subs/slow_pd.lua", "subs/missing_scale.lua"}) {
    GradeReport a = grade(*lab, fixture(file)), b = grade(*lab, fixture(file));
    auto strip = [](std::string json) {
      return std::regex_replace(json, std::regex("\"execution_time\": [0-9.e+-]+"), "\"execution_time\": T");
    };
    CHECK(strip(resultsJson(a)) == strip(resultsJson(b)));
    CHECK(a.score == b.score);
  }
}

TEST_CASE("a submission with no .lua file is told what it holds and how to fix it", "[grading]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  TempDir dir;
  CHECK_THROWS_WITH(findSolutionFile(*lab, dir.path.string()),
                    Contains("holds no .lua file (it is empty; expected your solution, e.g. mini_lab.lua)"));
  osclab::test::writeText(dir / "lab11_final.LUA", "return {}");
  CHECK_THROWS_WITH(findSolutionFile(*lab, dir.path.string()),
                    Contains("holds no .lua file; found: lab11_final.LUA; rename lab11_final.LUA to lab11_final.lua"));
  TempDir txt;
  osclab::test::writeText(txt / "03_jacobian_transpose.lua.txt", "return {}");
  osclab::test::writeText(txt / "notes.pdf", "%PDF");
  CHECK_THROWS_WITH(findSolutionFile(*lab, txt.path.string()),
                    Contains("found: 03_jacobian_transpose.lua.txt, notes.pdf; rename 03_jacobian_transpose.lua.txt "
                             "to 03_jacobian_transpose.lua"));
  TempDir other;
  osclab::test::writeText(other / "report.pdf", "%PDF");
  CHECK_THROWS_WITH(findSolutionFile(*lab, other.path.string()),
                    Contains("found: report.pdf; expected your solution, e.g. mini_lab.lua"));
}

TEST_CASE("a submission folder: its only .lua file, or the one named after the lab", "[grading]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  TempDir dir;
  CHECK_THROWS_WITH(findSolutionFile(*lab, dir.path.string()), Contains("holds no .lua file"));
  osclab::test::writeText(dir / "notes.lua", "return {}");
  CHECK(findSolutionFile(*lab, dir.path.string()) == dir / "notes.lua");
  osclab::test::writeText(dir / "other.lua", "return {}");
  CHECK_THROWS_WITH(findSolutionFile(*lab, dir.path.string()), Contains("several .lua files (notes.lua, other.lua)"));
  osclab::test::writeText(dir / "mini_lab.lua", "return {}");
  CHECK(findSolutionFile(*lab, dir.path.string()) == dir / "mini_lab.lua");
  CHECK_THROWS_WITH(findSolutionFile(*lab, dir / "absent"), Contains("no such file or folder"));
}

TEST_CASE("a folder zipped on a Mac: the archiver's metadata files are not solutions", "[grading]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  TempDir dir;
  // What Finder's "Compress" puts beside my_answer.lua: AppleDouble files in __MACOSX/ (and, on
  // a disk without resource forks, ._ files beside the real ones).
  osclab::test::writeText(dir / "my_answer.lua", "return {}");
  std::filesystem::create_directories(dir.path / "__MACOSX");
  osclab::test::writeText(dir.path / "__MACOSX" / "._my_answer.lua", "Mac OS X        ATTR (AppleDouble metadata)");
  osclab::test::writeText(dir / "._my_answer.lua", "Mac OS X        ATTR (AppleDouble metadata)");
  CHECK(findSolutionFile(*lab, dir.path.string()) == dir / "my_answer.lua");
}

TEST_CASE("only the reference runs that checks read are asked for", "[grading][references]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  std::vector<std::string> asked;
  ReferenceProvider recording = [&](const std::vector<RunKey>& keys) {
    for (const RunKey& k : keys) asked.push_back(k.name);
    return computeReferences(*lab, "")(keys);
  };
  Solution s{fixture("mini_solution.lua"), "mini_solution.lua", false};
  GradeReport r = gradeSubmission(*lab, s, recording, "", 1);
  CHECK(r.fullMarks());
  // "adds" takes (out, _, c) and the other arith checks (out): no reference run of arith. The
  // vector checks read ref; "settles" declares ref without reading it, which still costs the run.
  CHECK(asked == std::vector<std::string>{"vector", "vector_variant1", "control"});
}

TEST_CASE("grading with one job or several gives the same report apart from timings", "[grading][jobs][determinism]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  // hangs.lua: an endless loop meets the wall clock or the instruction budget first depending
  // on the machine's load, and the message is the same either way.
  for (const char* file : {"mini_solution.lua", "subs/slow_pd.lua", "subs/missing_scale.lua", "subs/crashes.lua",
                           "subs/runtime_error.lua", "subs/wrong_type.lua", "subs/syntax_error.lua",
                           "subs/hangs.lua"}) {
    INFO(file);
    const GradeReport one = grade(*lab, fixture(file), 1);
    CHECK(one.lanes == 1);
    for (int jobs : {2, 3}) {
      INFO("jobs " << jobs);
      const GradeReport more = grade(*lab, fixture(file), jobs);
      CHECK(more.lanes == jobs);  // the mini lab has more runs than that: every lane is started
      CHECK(withoutTimings(resultsJson(more)) == withoutTimings(resultsJson(one)));
      CHECK(withoutTimings(junitXml(more)) == withoutTimings(junitXml(one)));
      CHECK(osclab::test::strictXmlProblem(junitXml(more)) == "");
      CHECK(textReport(more, false) == textReport(one, false));
      CHECK(more.score == one.score);
    }
  }
  // The default: one lane per core, never more lanes than runs.
  CHECK(defaultGradingJobs() >= 1);
  const GradeReport automatic = grade(*lab, fixture("mini_solution.lua"));
  CHECK(automatic.lanes == std::min(defaultGradingJobs(), 8));  // mini lab: 5 student + 3 reference runs
  CHECK(automatic.fullMarks());
}

TEST_CASE("a machine so loaded that the hang guard fires before the CPU-time limit: not graded, "
          "never a timeout of the student's", "[grading][load]") {
  // One call of about 4e6 Lua instructions (20 ms idle). Every read of the sandbox's wall clock
  // is made 6 ms late in the workers (forked from here, so they inherit it): the call's 20 s
  // hang guard (4 x its 5 s of CPU time) passes long before it has used its CPU time.
  TempDir dir;
  osclab::test::writeText(dir / "busy_lab.lua", R"(
return osclab.lab{
  id = "busy_lab", title = "One long call", solution = "busy_solution.lua",
  limits = { call_seconds = 0.5 },
  functions = { { name = "work", receives = "nothing", returns = "a number", points = 1 } },
  experiments = { { name = "work", uses = { "work" }, run = function(student) return { n = student.work() } end } },
  checks = { { name = "works", experiment = "work", points = 1,
               check = function(out) return osclab.expect.near(out.n, 500000500000, 0, "the sum") end } },
}
)");
  osclab::test::writeText(dir / "busy_solution.lua",
                          "return { work = function() local s = 0; for k = 1, 1000000 do s = s + k end return s end }");
  auto lab = Lab::load(dir / "busy_lab.lua");
  const GradeReport idle = grade(*lab, dir / "busy_solution.lua");
  CHECK(idle.graded);
  CHECK(idle.fullMarks());
  osclab::grader::simulateDeschedulingForTests(std::chrono::milliseconds(6));
  const GradeReport loaded = grade(*lab, dir / "busy_solution.lua");
  osclab::grader::simulateDeschedulingForTests(std::chrono::nanoseconds(0));
  INFO(textReport(loaded, false));
  CHECK_FALSE(loaded.graded);
  CHECK(loaded.graderError);
  CHECK(loaded.status == "grader_error");
  CHECK_THAT(loaded.problem, Contains("the machine was overloaded") && Contains("hang guard"));
  CHECK_THAT(loaded.problem, !Contains("timeout"));
}
