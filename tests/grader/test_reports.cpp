// The formats users' tools read: Gradescope's results.json and JUnit XML, checked by parsing them.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "grader/grading/grading.hpp"
#include "support.hpp"

using namespace osclab::grader;
using osclab::test::fixture;
using osclab::test::TempDir;
using osclab::test::writeText;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

GradeReport gradeFile(const Lab& lab, const std::string& file) {
  Solution s{file, std::filesystem::path(file).filename().string(), false};
  TempDir out;
  return gradeSubmission(lab, s, computeReferences(lab, out.path.string()), out.path.string());
}

void checkTopLevel(const nlohmann::json& j) {
  for (const char* key : {"score", "execution_time", "output", "output_format", "test_output_format", "visibility",
                          "stdout_visibility", "extra_data", "tests", "leaderboard"})
    CHECK(j.contains(key));
  CHECK(j["score"].is_number());
  CHECK(j["execution_time"].is_number());
  CHECK(j["output"].is_string());
  CHECK(j["tests"].is_array());
  CHECK(j["leaderboard"].is_array());
  CHECK(j["extra_data"].is_object());
  const std::set<std::string> formats = {"text", "html", "simple_format", "md", "ansi"};
  CHECK(formats.count(j["output_format"].get<std::string>()));
  CHECK(formats.count(j["test_output_format"].get<std::string>()));
}

}  // namespace

TEST_CASE("results.json has Gradescope's keys at the top and in every test", "[reports][json]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  GradeReport r = gradeFile(*lab, fixture("subs/missing_scale.lua"));
  const nlohmann::json j = nlohmann::json::parse(resultsJson(r));
  checkTopLevel(j);
  CHECK(j["score"] == 7);
  REQUIRE(j["tests"].size() == lab->checks.size());
  const std::set<std::string> visibilities = {"hidden", "after_due_date", "after_published", "visible"};
  double sum = 0;
  std::set<std::string> numbers;
  for (const auto& t : j["tests"]) {
    for (const char* key : {"score", "max_score", "status", "name", "number", "output", "output_format", "tags",
                            "visibility", "extra_data"})
      CHECK(t.contains(key));
    CHECK((t["status"] == "passed" || t["status"] == "failed"));
    CHECK(visibilities.count(t["visibility"].get<std::string>()));
    CHECK(t["score"].get<double>() <= t["max_score"].get<double>());
    CHECK(t["tags"].is_array());
    numbers.insert(t["number"].get<std::string>());
    sum += t["score"].get<double>();
  }
  CHECK(numbers.size() == lab->checks.size());  // numbers are unique
  CHECK(sum == j["score"].get<double>());
  CHECK(j["tests"][3]["status"] == "failed");
  CHECK(j["tests"][3]["max_score"] == 2);
  CHECK(j["tests"][2]["visibility"] == "hidden");
  CHECK(j["tests"][4]["visibility"] == "after_due_date");
  CHECK_THAT(j["tests"][3]["output"].get<std::string>(), Contains("Test Failed:"));
}

TEST_CASE("results.json for a grader failure still has every key, score 0, and the reason where students do not read",
          "[reports][json]") {
  const nlohmann::json j = nlohmann::json::parse(failureResultsJson("the lab script failed to load: x.lua:3: boom"));
  checkTopLevel(j);
  CHECK(j["score"] == 0);
  // The visible output says only that it was not graded (a reason may be about a hidden check).
  CHECK_THAT(j["output"].get<std::string>(), Contains("Not graded: grader error"));
  CHECK(j["output"].get<std::string>().find("boom") == std::string::npos);
  CHECK_THAT(j["extra_data"]["grader_error"].get<std::string>(), Contains("x.lua:3: boom"));
}

TEST_CASE("a submission that cannot be graded says why once, at the top, not in one failed test per check",
          "[reports][json]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  GradeReport r = ungradedReport(*lab, "empty/", "the submission holds no .lua file");
  const nlohmann::json j = nlohmann::json::parse(resultsJson(r));
  checkTopLevel(j);
  CHECK(j["score"] == 0);
  CHECK(j["tests"].empty());  // no check was judged
  CHECK(j["extra_data"]["graded"] == false);
  CHECK(j["extra_data"]["status"] == "not_graded");
  const std::string output = j["output"].get<std::string>();
  CHECK_THAT(output, Contains("Not graded: the submission holds no .lua file"));
  CHECK(output.find("holds no .lua file") == output.rfind("holds no .lua file"));  // said once
}

TEST_CASE("results.json: a partially credited test has no failed status, full and zero have theirs, a 0-point "
          "test always has one", "[reports][json]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  GradeReport r = ungradedReport(*lab, "s.lua", "x");
  r.graded = true;
  r.status = "graded";
  REQUIRE(r.checks.size() >= 4);
  auto set = [&](std::size_t i, double score, double max, bool passed) {
    r.checks[i].score = score, r.checks[i].maxScore = max, r.checks[i].passed = passed;
  };
  set(0, 1, 2, false);  // half right
  set(1, 2, 2, true);
  set(2, 0, 2, false);
  set(3, 0, 0, false);  // informational, failed: Gradescope would count it passed without a status
  const nlohmann::json j = nlohmann::json::parse(resultsJson(r));
  INFO(j.dump(2));
  CHECK_FALSE(j["tests"][0].contains("status"));  // Gradescope shows 1/2, not a red failure
  CHECK(j["tests"][0]["score"] == 1);
  CHECK(j["tests"][1]["status"] == "passed");
  CHECK(j["tests"][2]["status"] == "failed");
  CHECK(j["tests"][3]["status"] == "failed");
}

TEST_CASE("results.json's top-level visibility is the lab's, one of Gradescope's values", "[reports][json][lab]") {
  TempDir dir;
  auto labWith = [&](const std::string& visibility) {
    writeText(dir / "lab.lua", "return osclab.lab{ id = 't', title = 'T', " + visibility +
                                   " functions = { { name = 'f' } },\n"
                                   "experiments = { { name = 'e', run = function(s, p) return { x = 1 } end } },\n"
                                   "checks = { { name = 'c', experiment = 'e', points = 1, check = function(o) return true end } } }\n");
    return Lab::load(dir / "lab.lua");
  };
  for (const char* v : {"visible", "hidden", "after_due_date", "after_published"}) {
    auto lab = labWith(std::string("visibility = '") + v + "',");
    const nlohmann::json j = nlohmann::json::parse(resultsJson(ungradedReport(*lab, "s.lua", "x")));
    CHECK(j["visibility"] == v);
    CHECK(GradeReport::fromJson(ungradedReport(*lab, "s.lua", "x").toJson()).visibility == v);  // batch transport
  }
  CHECK(nlohmann::json::parse(resultsJson(ungradedReport(*labWith(""), "s.lua", "x")))["visibility"] == "visible");
  CHECK_THROWS_WITH(labWith("visibility = 'after_deadline',"),
                    Contains("lab.lua: osclab.lab.visibility: expected \"visible\", \"hidden\"") &&
                        Contains("got \"after_deadline\""));
}

TEST_CASE("JUnit XML is well formed with points in properties", "[reports][junit]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  GradeReport r = gradeFile(*lab, fixture("subs/missing_scale.lua"));
  std::string error;
  const auto elements = osclab::test::parseXml(junitXml(r), error);
  REQUIRE(error.empty());
  int suites = 0, cases = 0, failures = 0, points = 0;
  for (const auto& e : elements) {
    if (e.path == "testsuites") {
      CHECK(e.attribute("tests") == "7");
      CHECK(e.attribute("failures") == "2");
    }
    if (e.path == "testsuites/testsuite") {
      ++suites;
      CHECK(e.attribute("name") == "mini_lab");
      CHECK(e.attribute("tests") == "7");
      CHECK(e.attribute("failures") == "2");
      CHECK(e.attribute("errors") == "0");
      CHECK(e.attribute("time") != "<none>");
    }
    if (e.path == "testsuites/testsuite/testcase") {
      ++cases;
      CHECK(e.attribute("classname").rfind("mini_lab.", 0) == 0);
      CHECK(e.attribute("time") != "<none>");
    }
    if (e.path == "testsuites/testsuite/testcase/failure") {
      ++failures;
      CHECK(e.attribute("type") == "check");
      // "Test Failed: <message>", or "Test Failed" alone for a check without a message (its name
      // is the testcase's name already).
      CHECK_THAT(e.attribute("message"), StartsWith("Test Failed"));
    }
    if (e.path == "testsuites/testsuite/testcase/properties/property" && e.attribute("name") == "max_points") ++points;
  }
  CHECK(suites == 1);
  CHECK(cases == 7);
  CHECK(failures == 2);
  CHECK(points == 7);
}

TEST_CASE("JUnit XML escapes what a student's code prints", "[reports][junit]") {
  GradeReport r;
  r.labId = "x";
  r.title = "T & <T>";
  CheckReport c;
  c.name = "a \"quoted\" <name>";
  c.output = "Test Failed: 1 < 2 & \x01 bell";
  c.printed = "</system-out><injected/>";
  c.maxScore = 1;
  r.checks.push_back(c);
  std::string error;
  const auto elements = osclab::test::parseXml(junitXml(r), error);
  REQUIRE(error.empty());
  for (const auto& e : elements) CHECK(e.name != "injected");
}

TEST_CASE("a grader error's reason spread over lines forges no verdict line in the terminal report", "[reports][text]") {
  // A lab's message may quote a solution's text (a check that errors on a value the solution
  // returned): its further lines stay below the reason, deeper than the verdicts' column.
  auto lab = Lab::load(fixture("mini_lab.lua"));
  const GradeReport r = graderErrorReport(*lab, "s.lua", "check 'adds' raised an error: bad sum 'x\n  PASS  2/2    adds\nscore: 10/10'");
  const std::string text = textReport(r, false);
  INFO(text);
  int verdicts = 0, scores = 0;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    verdicts += line.rfind("  PASS", 0) == 0 || line.rfind("  FAIL", 0) == 0 || line.rfind("  ----", 0) == 0;
    scores += line.rfind("score:", 0) == 0;
  }
  CHECK(verdicts == static_cast<int>(lab->checks.size()));  // the not-graded lines, one per check
  CHECK(scores == 1);
  CHECK_THAT(text, Contains("\n      PASS  2/2    adds\n"));
}
