// The `osclab` command: exit codes, messages, practice runs and grading from the command line.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "run.hpp"
#include "support/xml.hpp"

using namespace osclab::test;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

TEST_CASE("osclab --version and --help answer at once with exit code 0", "[app]") {
  Result v = runOsclab("--version");
  CHECK(v.code == 0);
  CHECK_THAT(v.out, StartsWith("osclab "));
  Result h = runOsclab("--help");
  CHECK(h.code == 0);
  CHECK_THAT(h.out, Contains("osclab LAB.lua [--solution FILE]") && Contains("exit codes:") &&
                        Contains("osclab grade LAB.lua SUBMISSION") && Contains("osclab new-lab NAME"));
}

TEST_CASE("bad usage exits with 2 and names the option, what was expected and found", "[app][errors]") {
  Result none = runOsclab("");
  CHECK(none.code == 2);
  CHECK_THAT(none.err, Contains("expected a lab script or a command"));

  Result unknown = runOsclab(fixture("mini_lab.lua") + " --solutoin x.lua");
  CHECK(unknown.code == 2);
  CHECK_THAT(unknown.err, Contains("unknown option '--solutoin'") && Contains("expected --solution FILE"));

  Result noValue = runOsclab(fixture("mini_lab.lua") + " --solution");
  CHECK(noValue.code == 2);
  CHECK_THAT(noValue.err, Contains("--solution: expected a file after it, found nothing"));

  Result missing = runOsclab("no_such_lab.lua");
  CHECK(missing.code == 2);
  CHECK_THAT(missing.err, Contains("expected a lab script (LAB.lua), found no file 'no_such_lab.lua'"));

  Result typo = runOsclab("grdae");
  CHECK(typo.code == 2);
  CHECK_THAT(typo.err, Contains("did you mean 'osclab grade'?"));

  Result solutionMissing = runOsclab(fixture("mini_lab.lua") + " --solution /nonexistent/x.lua");
  CHECK(solutionMissing.code == 2);
  CHECK_THAT(solutionMissing.err, Contains("--solution: expected a solution file (.lua), found nothing at '/nonexistent/x.lua'"));

  Result jobs = runOsclab("grade " + fixture("mini_lab.lua") + " " + fixture("subs") + " --gradebook g.csv --jobs 0");
  CHECK(jobs.code == 2);
  CHECK_THAT(jobs.err, Contains("--jobs") && Contains("0"));

  Result gradeArgs = runOsclab("grade " + fixture("mini_lab.lua"));
  CHECK(gradeArgs.code == 2);
  CHECK_THAT(gradeArgs.err, Contains("SUBMISSION") && Contains("osclab grade --help"));
}

TEST_CASE("a lab script error exits with 2 and prints file:line with the lab's traceback", "[app][errors]") {
  TempDir dir;
  writeText(dir / "broken.lua", "local function f()\n  return undefined_name + 1\nend\nf()\n");
  Result r = runOsclab("broken.lua", dir.path.string());
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("broken.lua:2: undefined global 'undefined_name'") && Contains("stack traceback:") &&
                        Contains("broken.lua:4"));
  CHECK_THAT(r.err, !Contains("[C]"));
  writeText(dir / "syntax.lua", "return osclab.lab{\n  id = 'x'\n  title = 'y' }\n");
  Result s = runOsclab("syntax.lua", dir.path.string());
  CHECK(s.code == 2);
  CHECK_THAT(s.err, Contains("syntax.lua:3:"));
}

TEST_CASE("a practice run with the reference: title, handout, solution, table, visible checks, files", "[app][practice]") {
  TempDir out;
  Result r = runOsclab(fixture("mini_lab.lua") + " --out " + out.path.string());
  INFO(r.out << r.err);
  CHECK(r.code == 0);
  CHECK_THAT(r.out, StartsWith("Mini lab: the grader's test fixture\n"));
  CHECK_THAT(r.out, Contains("handout:  ") && Contains("mini_handout.md"));
  CHECK_THAT(r.out, Contains("mini_solution.lua  (the reference solution)"));
  // The table: a header and one row per experiment.
  CHECK_THAT(r.out, Contains("experiment") && Contains("final err") && Contains("settling [s]") && Contains("peak tau"));
  CHECK_THAT(r.out, Contains("control") && Contains("student pd") && Contains("completed"));
  // Visible checks only, and how many hidden ones the grader adds.
  CHECK_THAT(r.out, Contains("PASS  2/2    adds"));
  CHECK_THAT(r.out, !Contains("adds other numbers"));
  CHECK_THAT(r.out, Contains("2 hidden checks (2 points) are graded by `osclab grade`"));
  CHECK_THAT(r.out, Contains("visible score: 8/8"));
  CHECK_THAT(r.out, Contains("files written:") && Contains("control.csv"));
  CHECK(std::filesystem::exists(out / "control.csv"));
}

TEST_CASE("a practice run with a student's solution fails what it gets wrong, with exit code 1", "[app][practice]") {
  TempDir out;
  Result r = runOsclab(fixture("mini_lab.lua") + " --solution " + fixture("subs/runtime_error.lua") + " --out " +
                    out.path.string());
  INFO(r.out << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Contains("runtime_error.lua  (yours)"));
  CHECK_THAT(r.out, Contains("FAIL  0/2    settles"));
  CHECK_THAT(r.out, Contains("runtime_error.lua:5:"));
  CHECK_THAT(r.out, Contains("PASS  2/2    adds"));
}

TEST_CASE("a lab without a reference solution says what to pass", "[app][practice]") {
  TempDir dir;
  writeText(dir / "lab.lua", "return osclab.lab{ id = 'x', title = 'X', starter = 'start.lua', functions = {},\n"
                             "experiments = { { name = 'e', run = function() return {} end } } }\n");
  Result r = runOsclab("lab.lua", dir.path.string());
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("this lab has no reference solution here") && Contains("--solution") &&
                        Contains("cp start.lua"));
}

TEST_CASE("osclab grade: report, exit code, results.json and JUnit files", "[app][grade]") {
  TempDir dir;
  Result good = runOsclab("grade " + fixture("mini_lab.lua") + " " + fixture("mini_solution.lua") + " --json " +
                       (dir / "r/results.json") + " --junit " + (dir / "junit.xml") + " --out " + (dir / "out"));
  INFO(good.out << good.err);
  CHECK(good.code == 0);
  CHECK_THAT(good.out, Contains("adds other numbers") && Contains("[hidden]") && Contains("score: 10/10"));
  const auto j = nlohmann::json::parse(readText(dir / "r/results.json"));
  CHECK(j["score"] == 10);
  CHECK(j["tests"].size() == 7);
  CHECK_THAT(readText(dir / "junit.xml"), Contains("<testsuites"));
  CHECK(strictXmlProblem(readText(dir / "junit.xml")) == "");

  Result broken = runOsclab("grade " + fixture("mini_lab.lua") + " " + fixture("subs/missing_scale.lua"));
  CHECK(broken.code == 1);
  CHECK_THAT(broken.out, Contains("FAIL  0/2    scales like the reference") && Contains("score: 7/10"));

  Result absent = runOsclab("grade " + fixture("mini_lab.lua") + " /nonexistent/sub.lua --json " + (dir / "absent.json"));
  CHECK(absent.code == 2);
  CHECK(nlohmann::json::parse(readText(dir / "absent.json"))["score"] == 0);

  TempDir bad;
  writeText(bad / "lab.lua", "error('broken on purpose')\n");
  Result labError = runOsclab("grade " + (bad / "lab.lua") + " " + fixture("mini_solution.lua") + " --json " + (bad / "r.json"));
  CHECK(labError.code == 2);
  const auto failure = nlohmann::json::parse(readText(bad / "r.json"));
  CHECK(failure["score"] == 0);
  CHECK_THAT(failure["output"].get<std::string>(), Contains("Not graded: grader error"));
  CHECK_THAT(failure["extra_data"]["grader_error"].get<std::string>(), Contains("lab.lua:1: broken on purpose"));
}

TEST_CASE("osclab grade --jobs N grades one submission on N lanes with the same results", "[app][grade]") {
  TempDir dir;
  std::string json[3];
  for (int jobs : {1, 2, 0}) {  // 0: no --jobs, one lane per core
    const std::string out = dir / ("r" + std::to_string(jobs) + ".json");
    Result r = runOsclab("grade " + fixture("mini_lab.lua") + " " + fixture("subs/missing_scale.lua") + " --json " + out +
                         (jobs ? " --jobs " + std::to_string(jobs) : std::string()));
    INFO(r.out << r.err);
    CHECK(r.code == 1);
    CHECK_THAT(r.out, Contains("score: 7/10"));
    auto j = nlohmann::json::parse(readText(out));
    j.erase("execution_time");
    for (auto& t : j["tests"]) t.erase("execution_time");
    json[jobs] = j.dump();
  }
  CHECK(json[1] == json[2]);
  CHECK(json[1] == json[0]);
  Result bad = runOsclab("grade " + fixture("mini_lab.lua") + " " + fixture("mini_solution.lua") + " --jobs 0");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Contains("--jobs"));
}

TEST_CASE("osclab grade --gradebook grades a folder and prints plain progress lines when not a TTY", "[app][grade]") {
  TempDir dir;
  writeText(dir / "class/ann/a.lua", readText(fixture("mini_solution.lua")));
  writeText(dir / "class/ben/b.lua", readText(fixture("subs/missing_scale.lua")));
  Result r = runOsclab("grade " + fixture("mini_lab.lua") + " " + (dir / "class") + " --jobs 2 --gradebook " +
                    (dir / "grades.csv"));
  INFO(r.out << r.err);
  CHECK(r.code == 0);
  CHECK_THAT(r.err, Contains("graded 1/2") && Contains("graded 2/2"));
  CHECK_THAT(r.out, Contains("graded 2 of 2 submissions") && Contains("gradebook:"));
  const std::string csv = readText(dir / "grades.csv");
  CHECK_THAT(csv, Contains("ann,") && Contains("ben,"));
}

TEST_CASE("a script that returns no lab is a scratch script: it runs, writes into out/<name>/, exits 0", "[app][scratch]") {
  TempDir dir;
  writeText(dir / "explore.lua",
            "local res = osclab.simulate{ plant = osclab.two_link_arm(), controller = osclab.computed_torque{ kp = 100, kv = 20 },\n"
            "  trajectory = osclab.set_point{ q = vec{ 0.4, 0.2 } }, duration = 0.5 }\n"
            "print('samples', #res.t)\n"
            "print(res:csv('run.csv'))\n");
  Result r = runOsclab("explore.lua", dir.path.string());
  INFO(r.out << r.err);
  CHECK(r.code == 0);
  CHECK(r.err.empty());
  // 0.5 s at the default 1 kHz control rate: 501 samples, t = 0 included.
  CHECK_THAT(r.out, Contains("samples\t501") && Contains("out/explore/run.csv"));
  CHECK(std::filesystem::is_regular_file(dir / "out/explore/run.csv"));
  // --out chooses the folder, as for a lab.
  Result o = runOsclab("explore.lua --out elsewhere", dir.path.string());
  CHECK(o.code == 0);
  CHECK(std::filesystem::is_regular_file(dir / "elsewhere/run.csv"));
  // Grading needs a lab: there it is still an error that says what is missing.
  Result g = runOsclab("grade explore.lua explore.lua", dir.path.string());
  CHECK(g.code == 2);
  CHECK_THAT(g.err, Contains("explore.lua: the script must end with `return osclab.lab{ ... }`, it returned nothing"));
}

TEST_CASE("every example of docs/lua_api.md runs as it is with osclab example.lua", "[app][scratch][docs]") {
  for (const char* doc : {"docs/lua_api.md"}) {  // (docs/plots.md shows fragments of a script)
    std::istringstream in(readText(std::string(OSCLAB_SOURCE_TREE) + "/" + doc));
    std::string line, code;
    int number = 0, start = 0;
    bool inside = false;
    while (std::getline(in, line)) {
      ++number;
      if (!inside && line == "```lua") {
        inside = true, start = number + 1, code.clear();
      } else if (inside && line == "```") {
        inside = false;
        TempDir dir;
        writeText(dir / "example.lua", code);
        Result r = runOsclab("example.lua", dir.path.string(), "OSCLAB_GNUPLOT=/nonexistent");
        INFO(doc << ":" << start << "\n" << code << "\n" << r.out << r.err);
        CHECK(r.code == 0);
      } else if (inside) {
        code += line + "\n";
      }
    }
  }
}
