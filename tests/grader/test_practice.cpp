// The practice run (`osclab LAB.lua [--solution FILE]`): its runs go on one lane per core, and
// what it prints and writes is the same as with one lane.
#include <catch2/catch.hpp>

#include <regex>
#include <sstream>

#include "grader/practice/practice.hpp"
#include "support.hpp"

using namespace osclab::grader;
using osclab::test::fixture;
using osclab::test::readText;
using osclab::test::TempDir;

namespace {

struct Practice {
  int code;
  std::string out, err, csv;
};

Practice practise(const Lab& lab, const std::string& solution, int jobs) {
  TempDir dir;
  PracticeOptions o;
  o.solution = solution;
  o.outputDirectory = dir.path.string();
  o.jobs = jobs;
  std::ostringstream out, err;
  Practice p;
  p.code = practiceRun(lab, o, out, err);
  // The output folder differs between runs: name it alike.
  p.out = std::regex_replace(out.str(), std::regex(dir.path.string()), "OUT");
  p.err = err.str();
  p.csv = readText(dir / "control.csv");
  return p;
}

}  // namespace

TEST_CASE("a practice run prints and writes the same with one job or several", "[practice][jobs]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  for (const std::string& solution : {std::string(), fixture("subs/slow_pd.lua"), fixture("subs/missing_scale.lua")}) {
    INFO("solution " << (solution.empty() ? "(the reference)" : solution));
    const Practice one = practise(*lab, solution, 1);
    CHECK_FALSE(one.csv.empty());  // the control experiment's CSV (run.plots)
    for (int jobs : {2, 3}) {
      INFO("jobs " << jobs);
      const Practice more = practise(*lab, solution, jobs);
      CHECK(more.code == one.code);
      CHECK(more.out == one.out);
      CHECK(more.err == one.err);
      CHECK(more.csv == one.csv);
    }
  }
  // What the runs gave, so that equal outputs are not equally empty: the reference passes the
  // visible checks, slow_pd gets half of the settling-time check, missing_scale fails the
  // vector checks (one of which compares against the reference's run).
  CHECK_THAT(practise(*lab, "", 2).out, Catch::Matchers::Contains("visible score: 8/8"));
  CHECK_THAT(practise(*lab, fixture("subs/slow_pd.lua"), 2).out, Catch::Matchers::Contains("PART"));
  CHECK_THAT(practise(*lab, fixture("subs/missing_scale.lua"), 2).out,
             Catch::Matchers::Contains("does not define the function 'scale'"));
}

TEST_CASE("the practice header gives each function's points, 1 point in the singular", "[practice][points]") {
  TempDir dir;
  osclab::test::writeText(dir / "lab.lua", R"lua(
return osclab.lab{ id = "p", title = "Points", solution = "ref.lua",
  functions = { { name = "one", receives = "x", points = 1 }, { name = "two", receives = "x", points = 2 } },
  experiments = { { name = "a", uses = { "one" }, run = function(s) return { y = s.one(1) } end },
                  { name = "b", uses = { "two" }, run = function(s) return { y = s.two(1) } end } },
  checks = { { name = "one is right", experiment = "a", points = 1, check = function(o) return o.y == 1 end },
             { name = "two is right", experiment = "b", points = 2, check = function(o) return o.y == 2 end } } }
)lua");
  osclab::test::writeText(dir / "ref.lua", "local M = {}\nfunction M.one(x) return x end\nfunction M.two(x) return 2 * x end\nreturn M\n");
  osclab::test::writeText(dir / "mine.lua", "local M = {}\nfunction M.one(x) error('no') end\nfunction M.two(x) return 2 * x end\nreturn M\n");
  auto lab = Lab::load(dir / "lab.lua");
  TempDir out;
  PracticeOptions o;
  o.solution = dir / "mine.lua";
  o.outputDirectory = out.path.string();
  o.jobs = 1;
  o.report = false;
  std::ostringstream os, err;
  CHECK(practiceRun(*lab, o, os, err) == 1);
  INFO(os.str() << err.str());
  CHECK_THAT(os.str(), Catch::Matchers::Contains("implements one(x)  [1 point]\n") &&
                           Catch::Matchers::Contains("implements two(x)  [2 points]\n") &&
                           Catch::Matchers::Contains("this cost 1 check (1 point)"));
}
