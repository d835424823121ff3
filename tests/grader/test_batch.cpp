// A class at once: a folder of submissions, some broken, hanging or crashing, none stopping
// the batch; one gradebook row per student.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <sstream>

#include "grader/grading/grading.hpp"
#include "support.hpp"

using namespace osclab::grader;
using osclab::test::fixture;
using osclab::test::readText;
using osclab::test::TempDir;
using osclab::test::writeText;
using Catch::Matchers::Contains;

namespace {

std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false, any = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') { field += '"'; ++i; }
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field); field.clear();
    } else if (c == '\n') {
      rows.back().push_back(field); field.clear(); rows.emplace_back();
    } else {
      field += c;
    }
    any = true;
  }
  if (rows.back().empty()) rows.pop_back();
  (void)any;
  return rows;
}

}  // namespace

TEST_CASE("a folder of submissions: every student gets a row, broken ones say why", "[batch]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  TempDir dir;
  const std::string subs = dir / "class";
  writeText(subs + "/alice/mini_lab.lua", readText(fixture("mini_solution.lua")));
  writeText(subs + "/bob/solution.lua", readText(fixture("subs/syntax_error.lua")));
  writeText(subs + "/carol/mine.lua", readText(fixture("subs/hangs.lua")));
  writeText(subs + "/dave.lua", readText(fixture("subs/crashes.lua")));
  std::filesystem::create_directories(subs + "/erin");  // submitted nothing
  BatchOptions o;
  o.jobs = 2;
  o.gradebook = dir / "grades.csv";
  o.outputDirectory = dir / "out";
  o.progress = false;
  const auto rows = gradeBatch(*lab, subs, o);
  REQUIRE(rows.size() == 5);
  CHECK(rows[0].student == "alice");
  CHECK(rows[0].report.score == 10);
  CHECK(rows[0].status == "graded");
  CHECK(rows[1].student == "bob");
  CHECK(rows[1].report.score == 0);
  CHECK(rows[1].status == "syntax_error");
  CHECK_THAT(rows[1].reason, Contains("solution.lua:4:"));
  CHECK(rows[2].student == "carol");
  CHECK(rows[2].report.score == 6);
  CHECK(rows[2].status == "timeout");
  // dave's worker dies in the lab's code (the fixture's stand-in for a crash): a grader fault.
  CHECK(rows[3].student == "dave");
  CHECK(rows[3].report.score == 0);
  CHECK(rows[3].status == "grader_error");
  CHECK_THAT(rows[3].reason, Contains("died outside the solution's code"));
  CHECK(rows[4].student == "erin");
  CHECK(rows[4].status == "not_graded");
  CHECK_THAT(rows[4].reason, Contains("holds no .lua file"));

  const auto csv = parseCsv(readText(dir / "grades.csv"));
  REQUIRE(csv.size() == 6);
  CHECK(csv[0][0] == "student");
  CHECK(csv[0][2] == "score");
  CHECK(csv[0].size() == 6 + lab->checks.size());
  for (const auto& row : csv) CHECK(row.size() == csv[0].size());
  CHECK(csv[1][0] == "alice");
  CHECK(csv[1][2] == "10");
  CHECK(csv[1][3] == "10");
  CHECK(csv[3][0] == "carol");
  CHECK(csv[3][2] == "6");
  CHECK(csv[2][4] == "syntax_error");
  CHECK(csv[4][4] == "grader_error");
  CHECK(csv[5][4] == "not_graded");
  // Rows without a verdict: the score and every check's cell empty (an import records no zero);
  // the maximum stays. A graded row that lost points has its zeros.
  for (int row : {4, 5}) {
    INFO("row " << row);
    CHECK(csv[row][2].empty());
    CHECK(csv[row][3] == "10");
    for (std::size_t k = 6; k < csv[row].size(); ++k) CHECK(csv[row][k].empty());
  }
  CHECK(csv[2][2] == "0");
  for (std::size_t k = 6; k < csv[2].size(); ++k) CHECK(csv[2][k] == "0");
}

TEST_CASE("a submission that outlives the batch's time limit is stopped: a grader error, not its score", "[batch]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  TempDir dir;
  writeText(dir / "class/slow/s.lua", readText(fixture("subs/hangs.lua")));
  BatchOptions o;
  o.jobs = 1;
  o.gradebook = dir / "grades.csv";
  o.progress = false;
  // Far less than the solution needs to reach its per-call instruction budget (1e8 instructions,
  // at least ~0.2 s of CPU at the fastest hooked loop): the batch's timer fires first, whatever the load.
  o.submissionSeconds = 0.05;
  const auto rows = gradeBatch(*lab, dir / "class", o);
  REQUIRE(rows.size() == 1);
  CHECK(rows[0].student == "slow");
  // Every run has its own limit; the batch's timer is the grader's hang guard.
  CHECK(rows[0].status == "grader_error");
  CHECK(rows[0].report.graderError);
  CHECK(rows[0].report.score == 0);
  CHECK_THAT(rows[0].reason, Contains("was stopped"));
}

TEST_CASE("a class graded with --jobs 1, 2 or 3 gives the same gradebook", "[batch][jobs]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  TempDir dir;
  const std::string subs = dir / "class";
  writeText(subs + "/alice/mini_lab.lua", readText(fixture("mini_solution.lua")));
  writeText(subs + "/bob/b.lua", readText(fixture("subs/slow_pd.lua")));
  writeText(subs + "/carol/c.lua", readText(fixture("subs/missing_scale.lua")));
  writeText(subs + "/dave.lua", readText(fixture("subs/crashes.lua")));
  writeText(subs + "/erin/e.lua", readText(fixture("subs/runtime_error.lua")));
  std::string first;
  for (int jobs : {1, 2, 3}) {
    INFO("jobs " << jobs);
    BatchOptions o;
    o.jobs = jobs;
    o.gradebook = dir / ("grades" + std::to_string(jobs) + ".csv");
    o.progress = false;
    const auto rows = gradeBatch(*lab, subs, o);
    REQUIRE(rows.size() == 5);
    // Every student graded against the class's reference runs: the reference gets them all.
    CHECK(rows[0].report.score == 10);
    const std::string csv = readText(o.gradebook);
    if (jobs == 1) first = csv;
    CHECK(csv == first);
  }
  // The same verdicts as grading each alone (its own reference runs, one lane per core).
  const auto csv = parseCsv(first);
  REQUIRE(csv.size() == 6);
  for (std::size_t i = 1; i < csv.size(); ++i) {
    const std::string file = csv[i][0] == "dave" ? subs + "/dave.lua" : findSolutionFile(*lab, subs + "/" + csv[i][0]);
    Solution s{file, std::filesystem::path(file).filename().string(), false};
    const GradeReport alone = gradeSubmission(*lab, s, computeReferences(*lab, ""), "");
    INFO(csv[i][0]);
    CHECK(csv[i][4] == alone.status);
    if (alone.status == "grader_error") {  // no verdict: empty cells, alone and in the class
      CHECK(csv[i][2].empty());
      continue;
    }
    CHECK(std::stod(csv[i][2]) == alone.score);
    for (std::size_t k = 0; k < lab->checks.size(); ++k) CHECK(std::stod(csv[i][6 + k]) == alone.checks[k].score);
  }
}

TEST_CASE("alice/ and alice.lua in one class: one alice row, refused, every other student's files written",
          "[batch][collision]") {
  auto lab = Lab::load(fixture("mini_lab.lua"));
  TempDir dir;
  const std::string subs = dir / "class";
  writeText(subs + "/alice/mini_lab.lua", readText(fixture("mini_solution.lua")));
  writeText(subs + "/alice.lua", readText(fixture("mini_starter.lua")));
  writeText(subs + "/bob.lua", readText(fixture("mini_solution.lua")));
  BatchOptions o;
  o.jobs = 2;
  o.gradebook = dir / "grades.csv";
  o.jsonDirectory = dir / "json";
  o.junitDirectory = dir / "junit";
  o.progress = false;
  const auto rows = gradeBatch(*lab, subs, o);
  REQUIRE(rows.size() == 2);  // one row per student name
  CHECK(rows[0].student == "alice");
  CHECK(rows[0].status == "not_graded");
  CHECK_THAT(rows[0].reason, Contains("2 submissions under the one student name 'alice'") &&
                                 Contains("class/alice and ") && Contains("class/alice.lua") &&
                                 Contains("keep one of them"));
  CHECK(rows[1].student == "bob");
  CHECK(rows[1].status == "graded");
  CHECK(rows[1].report.fullMarks());
  // One file per student, each the student's own: bob's graded, alice's saying why not.
  const auto alice = nlohmann::json::parse(readText(dir / "json/alice.json"));
  CHECK(alice["extra_data"]["status"] == "not_graded");
  const auto bob = nlohmann::json::parse(readText(dir / "json/bob.json"));
  CHECK(bob["score"] == lab->totalPoints());
  CHECK(std::filesystem::exists(dir / "junit/alice.xml"));
  CHECK(std::filesystem::exists(dir / "junit/bob.xml"));
  const auto csv = parseCsv(readText(dir / "grades.csv"));
  REQUIRE(csv.size() == 3);
  CHECK(csv[1][0] == "alice");
  CHECK(csv[2][0] == "bob");
  // Nothing half-done is left beside them.
  for (const char* folder : {"json", "junit"})
    for (const auto& e : std::filesystem::directory_iterator(dir / folder))
      CHECK(e.path().string().find(".tmp.") == std::string::npos);
  CHECK(std::distance(std::filesystem::directory_iterator(dir / "json"), {}) == 2);
}

TEST_CASE("writing results: two for one path are refused before any is written; a failed rename says what was "
          "written", "[batch][collision]") {
  TempDir dir;
  const std::string a = dir / "a.json", c = dir / "c.json";
  CHECK_THROWS_WITH(writeFilesWhole({{a, "1"}, {c, "2"}, {a, "3"}}),
                    Contains("two results would be written to '" + a + "'") && Contains("nothing was written"));
  CHECK_FALSE(std::filesystem::exists(a));
  CHECK_FALSE(std::filesystem::exists(c));
  // A folder where the second file should go: staged, then its rename fails.
  const std::string blocked = dir / "blocked";
  writeText(blocked + "/inside", "x");
  CHECK_THROWS_WITH(writeFilesWhole({{a, "1"}, {blocked, "2"}, {c, "3"}}),
                    Contains("cannot write '" + blocked + "'") && Contains("written before it: '" + a + "'") &&
                        Contains("not written: '" + blocked + "', '" + c + "'"));
  CHECK(readText(a) == "1");
  CHECK_FALSE(std::filesystem::exists(c));
  std::size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path)) {
    ++entries;
    CHECK(e.path().string().find(".tmp.") == std::string::npos);
  }
  CHECK(entries == 2);  // a.json and the folder
  // Nothing could be staged: none written, and it says so.
  CHECK_THROWS_WITH(writeFilesWhole({{dir / "no/such/folder/x.json", "1"}, {c, "2"}}),
                    Contains("none of the 2 files was written"));
  CHECK_FALSE(std::filesystem::exists(c));
}
