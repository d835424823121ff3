// A grader fault is never a student's score: a lab whose own code errors or loops, a check that
// errors, a missing reference solution; and the gradebook status of each kind of outcome.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "grader/grading/grading.hpp"
#include "support.hpp"

using namespace osclab::grader;
using osclab::test::fixture;
using osclab::test::readText;
using osclab::test::TempDir;
using osclab::test::writeText;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

GradeReport grade(const Lab& lab, const std::string& file) {
  Solution s{file, std::filesystem::path(file).filename().string(), false};
  return gradeSubmission(lab, s, computeReferences(lab, ""), "", 1);
}

RunRecord failed(const std::string& kind, bool student = true) {
  RunRecord r;
  r.kind = kind;
  r.error = kind;
  r.studentFault = student;
  return r;
}

}  // namespace

TEST_CASE("a lab's own fault: the submission is not graded, whatever the solution", "[faults]") {
  struct Case {
    const char* lab;
    const char* reason;
  };
  for (const Case& k : {Case{"experiment_error", "experiment_error.lua:14: attempt to index a nil value"},
                        Case{"experiment_loop", "experiment_loop.lua: experiment 'sum' did not finish: the lab's own code ran more than 2e9 instructions or 4 s"},
                        Case{"check_error", "check 'adds' raised an error"}}) {
    INFO(k.lab);
    auto lab = Lab::load(fixture(std::string("faults/") + k.lab + ".lua"));
    // The loop of experiment_loop only starts for a correct add: the starter is graded as usual.
    std::vector<std::string> solutions = {"mini_solution.lua"};
    if (std::string(k.lab) != "experiment_loop") solutions.push_back("mini_starter.lua");
    for (const std::string& solution : solutions) {
      INFO(solution);
      const GradeReport r = grade(*lab, fixture(solution));
      CHECK(!r.graded);
      CHECK(r.graderError);
      CHECK(r.status == "grader_error");
      CHECK(r.score == 0);
      CHECK(r.maxScore == 3);
      CHECK_THAT(r.problem, Contains(k.reason));
      for (const auto& c : r.checks) CHECK(c.graderProblem);
      const auto j = nlohmann::json::parse(resultsJson(r));
      CHECK_THAT(j["output"].get<std::string>(), StartsWith("Not graded: grader error"));
      CHECK(j["extra_data"]["status"] == "grader_error");
      CHECK(j["tests"].empty());
    }
  }
}

TEST_CASE("a lab copied away from its reference solution: not graded, the reason names the file", "[faults]") {
  TempDir dir;
  writeText(dir / "mini_lab.lua", readText(fixture("mini_lab.lua")));
  auto lab = Lab::load(dir / "mini_lab.lua");
  const GradeReport r = grade(*lab, fixture("mini_solution.lua"));
  CHECK(r.graderError);
  CHECK(r.score == 0);
  CHECK_THAT(r.problem, Contains("the reference solution") && Contains("mini_solution.lua does not exist"));
}

TEST_CASE("a class under a lab's fault: every row grader_error, the reference included", "[faults][batch]") {
  auto lab = Lab::load(fixture("faults/experiment_error.lua"));
  TempDir dir;
  writeText(dir / "class/ann.lua", readText(fixture("mini_solution.lua")));
  writeText(dir / "class/ben.lua", readText(fixture("mini_starter.lua")));
  BatchOptions o;
  o.jobs = 2;
  o.gradebook = dir / "g.csv";
  o.jsonDirectory = dir / "json";
  o.progress = false;
  const auto rows = gradeBatch(*lab, dir / "class", o);
  REQUIRE(rows.size() == 2);
  for (const auto& row : rows) {
    INFO(row.student);
    CHECK(row.status == "grader_error");
    CHECK_THAT(row.reason, Contains("attempt to index a nil value"));
    const auto j = nlohmann::json::parse(readText(dir / ("json/" + row.student + ".json")));
    CHECK(j["extra_data"]["status"] == "grader_error");
  }
  CHECK_THAT(readText(dir / "g.csv"), Contains("ann,") && Contains(",grader_error,"));
}

TEST_CASE("gradebook statuses: graded when every run completed, else the first outcome in the documented order",
          "[faults][status]") {
  const RunRecord ok = [] {
    RunRecord r;
    r.ok = true;
    return r;
  }();
  auto status = [](std::vector<RunRecord> runs) {
    std::vector<const RunRecord*> p;
    for (const RunRecord& r : runs) p.push_back(&r);
    return submissionStatus(p);
  };
  CHECK(status({}) == "graded");
  CHECK(status({ok, ok}) == "graded");
  CHECK(status({ok, failed("runtime error")}) == "runtime_error");
  CHECK(status({failed("bad result"), failed("missing")}) == "runtime_error");
  CHECK(status({failed("runtime error"), failed("memory limit")}) == "memory");
  CHECK(status({failed("memory limit"), failed("timeout"), ok}) == "timeout");
  CHECK(status({failed("timeout"), failed("crashed")}) == "crashed");
  CHECK(status({failed("crashed"), failed("forbidden")}) == "forbidden");
  CHECK(status({failed("forbidden"), failed("syntax error")}) == "syntax_error");
  CHECK(status({failed("output too large")}) == "memory");
  // Failures that are not the student's never make a student status.
  CHECK(status({ok, failed("lab error", false)}) == "graded");
}

TEST_CASE("a lab's fault that the solution never reaches leaves it graded as usual", "[faults]") {
  // experiment_loop loops only after a correct add; a syntax error never gets there.
  auto lab = Lab::load(fixture("faults/experiment_loop.lua"));
  const GradeReport starter = grade(*lab, fixture("mini_starter.lua"));
  CHECK(starter.graded);
  CHECK(starter.status == "graded");
  CHECK(starter.score == 0);
  auto errors = Lab::load(fixture("faults/experiment_error.lua"));
  const GradeReport syntax = grade(*errors, fixture("subs/syntax_error.lua"));
  CHECK(syntax.graded);
  CHECK(syntax.status == "syntax_error");
  CHECK(syntax.score == 0);
}
