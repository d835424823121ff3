// `osclab mutants`: the command an instructor runs on a lab, its report, --json, --min-score
// and its usage errors, on the weak fixture lab (tests/grader/fixtures/mutants/weak_lab.lua: its
// five mutants, three killed, are worked out in its header).
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "run.hpp"

using namespace osclab::test;
using Catch::Matchers::Contains;

TEST_CASE("osclab mutants reports each mutant and the score, --min-score fails below it", "[app][mutants]") {
  const std::string lab = fixture("mutants/weak_lab.lua");
  TempDir dir;
  Result r = runOsclab("mutants '" + lab + "' --jobs 2 --json '" + (dir / "m.json") + "'");
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("Mutation analysis: Weak lab: a check at rest only") &&
                        Contains("damped.lua: 5 mutants, each graded as osclab grade does, hidden checks included") &&
                        Contains("  killed    #1  sign  ") && Contains("by 1 check: \"force at rest\"") &&
                        Contains("SURVIVED  #5  sign") && Contains("mutation score: 3/5 = 60.0 % (2 survived)") &&
                        Contains("graded 5 mutants and the solution in "));
  // Piped: no progress bar (no carriage returns) on stderr.
  CHECK(r.err.find('\r') == std::string::npos);
  const auto j = nlohmann::json::parse(readText(dir / "m.json"));
  CHECK(j["total"]["killed"] == 3);
  CHECK(j["total"]["survived"] == 2);
  CHECK(j["mutants"].size() == 5);
  CHECK(j["mutants"][4]["status"] == "survived");
  CHECK(j["mutants"][4]["line"] == 3);

  CHECK(runOsclab("mutants '" + lab + "' --min-score 60").code == 0);
  Result below = runOsclab("mutants '" + lab + "' --min-score 61%");
  CHECK(below.code == 1);
  CHECK_THAT(below.err, Contains("the mutation score 60 % is below --min-score 61 %"));
}

TEST_CASE("osclab mutants: bad options and unwritable outputs are refused before grading", "[app][mutants][errors]") {
  const std::string lab = fixture("mutants/weak_lab.lua");
  Result score = runOsclab("mutants '" + lab + "' --min-score ninety");
  CHECK(score.code == 2);
  CHECK_THAT(score.err, Contains("--min-score: expected a percentage from 0 to 100, got 'ninety'"));
  Result high = runOsclab("mutants '" + lab + "' --min-score 120");
  CHECK(high.code == 2);
  Result solution = runOsclab("mutants '" + lab + "' --solution /nonexistent/s.lua");
  CHECK(solution.code == 2);
  CHECK_THAT(solution.err, Contains("--solution: expected a solution file, found nothing at '/nonexistent/s.lua'"));
  TempDir dir;
  writeText(dir / "file", "x");
  Result json = runOsclab("mutants '" + lab + "' --json '" + (dir / "file") + "/m.json'");
  CHECK(json.code == 3);
  CHECK_THAT(json.err, Contains("--json") && Contains("nothing was run"));
  // A wrong solution loses points itself: its mutants would say nothing about the checks.
  writeText(dir / "wrong.lua", "local M = {}\nfunction M.damped(k, b, x, v) return k * x end\nreturn M\n");
  Result wrong = runOsclab("mutants '" + lab + "' --solution '" + (dir / "wrong.lua") + "'");
  CHECK(wrong.code == 2);
  CHECK_THAT(wrong.err, Contains("wrong.lua gets 0 of 1 points") && Contains("needs a solution that passes every check"));
}
