// `osclab gradescope`: the zip holds setup.sh and run_autograder, and run_autograder writes
// results.json for a submission, and also when the grader itself cannot run.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "run.hpp"

using namespace osclab::test;
using Catch::Matchers::Contains;

TEST_CASE("the autograder zip grades a submission into results/results.json", "[app][gradescope]") {
  TempDir dir;
  Result made = runOsclab("gradescope " + fixture("mini_lab.lua") + " -o " + (dir / "autograder.zip"));
  INFO(made.out << made.err);
  REQUIRE(made.code == 0);
  // Gradescope unpacks the zip into /autograder/source; a temp folder stands in for /autograder.
  REQUIRE(shell("cd '" + dir.path.string() + "' && mkdir -p ag/source && cd ag/source && unzip -q ../../autograder.zip") == 0);
  for (const char* f : {"setup.sh", "run_autograder", "course/mini_lab.lua", "course/mini_solution.lua",
                        "osclab/CMakeLists.txt", "osclab/grader/grading.cpp", "osclab/app/main.cpp"})
    CHECK(std::filesystem::exists(dir / ("ag/source/" + std::string(f))));
  CHECK(shell("test -x '" + (dir / "ag/source/run_autograder") + "' && test -x '" + (dir / "ag/source/setup.sh") + "'") == 0);
  // Installed with the project's install rules, so the front end finds its core (osclab-core) in libexec/osclab
  // (test_front_end.cpp runs them).
  CHECK_THAT(readText(dir / "ag/source/setup.sh"), Contains("apt-get install") && Contains("libsimbody-dev") &&
                                                       Contains("--target osclab\n") && Contains("cmake --install \"$here/build\"\n"));

  writeText(dir / "ag/submission/my_lab.lua", readText(fixture("subs/missing_scale.lua")));
  const std::string env = "OSCLAB_AUTOGRADER_ROOT='" + (dir / "ag") + "' OSCLAB_BIN='" + OSCLAB_EXE + "'";
  REQUIRE(shell(env + " '" + (dir / "ag/source/run_autograder") + "' >/dev/null 2>&1") == 0);
  const auto j = nlohmann::json::parse(readText(dir / "ag/results/results.json"));
  CHECK(j["score"] == 7);
  CHECK(j["tests"].size() == 7);

  // The grader missing altogether: results.json still appears, score 0 with the reason.
  const std::string broken = "OSCLAB_AUTOGRADER_ROOT='" + (dir / "ag") + "' OSCLAB_BIN=/nonexistent/osclab";
  REQUIRE(shell(broken + " '" + (dir / "ag/source/run_autograder") + "' >/dev/null 2>&1") == 0);
  const auto f = nlohmann::json::parse(readText(dir / "ag/results/results.json"));
  CHECK(f["score"] == 0);
  CHECK_THAT(f["output"].get<std::string>(), Contains("could not grade") && Contains("exited with code 127"));
  for (const char* key : {"score", "execution_time", "output", "output_format", "test_output_format", "visibility",
                          "stdout_visibility", "extra_data", "tests", "leaderboard"})
    CHECK(f.contains(key));
}

TEST_CASE("gradescope refuses a lab without a reference solution, saying so", "[app][gradescope]") {
  TempDir dir;
  writeText(dir / "lab.lua", "return osclab.lab{ id = 'x', title = 'X', functions = {},\n"
                             "experiments = { { name = 'e', run = function() return {} end } } }\n");
  Result r = runOsclab("gradescope lab.lua -o a.zip", dir.path.string());
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("reference solution is not declared"));
  CHECK_FALSE(std::filesystem::exists(dir / "a.zip"));
}
