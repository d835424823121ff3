// Untrusted names and links, from the command line as an instructor and Gradescope run it: a
// solution file named to forge the report, a FIFO as the lab or the submission, and a
// Gradescope submission linked to the bundled reference solution. Every command runs under
// `timeout`, so a regression that blocks shows as exit code 124 instead of a hung suite.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <nlohmann/json.hpp>

#include "run.hpp"
#include "support/xml.hpp"

namespace fs = std::filesystem;
using namespace osclab::test;
using Catch::Matchers::Contains;

namespace {

constexpr int kTimedOut = 124;  // timeout(1)'s exit code
const std::string kTimeout = "timeout 600 ";  // a hang guard only, far above a loaded machine's time

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// `osclab ARGS` in `cwd` under timeout(1).
Result runBounded(const std::string& args, const std::string& cwd) {
  return runProgram("timeout", "60 " + quoted(OSCLAB_EXE) + " " + args, cwd);
}

std::string copySumLab(const TempDir& dir) {
  for (const char* f : {"sum_lab.lua", "reference.lua"}) writeText(dir / "lab/" + f, readText(fixture("sum/") + f));
  return dir / "lab/sum_lab.lua";
}

// The first raw control byte (other than newline) or bidirectional override in `text`, or "".
std::string firstRawControl(const std::string& text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if ((c < 0x20 && c != '\n') || c == 0x7f) return "byte " + std::to_string(c) + " at " + std::to_string(i);
  }
  for (const char* bidi : {"\xe2\x80\xae", "\xe2\x80\xad", "\xe2\x81\xa6", "\xe2\x81\xa7", "\xe2\x81\xa8", "\xe2\x81\xa9"})
    if (text.find(bidi) != std::string::npos) return "a bidirectional control";
  return "";
}

// Lines of `text` that start as the report's verdict lines do.
int verdictLines(const std::string& text) {
  std::istringstream in(text);
  int n = 0;
  for (std::string line; std::getline(in, line);)
    n += line.rfind("  PASS", 0) == 0 || line.rfind("  FAIL", 0) == 0 || line.rfind("score:", 0) == 0;
  return n;
}

}  // namespace

TEST_CASE("a solution named to forge PASS lines reaches no report raw", "[app][untrusted]") {
  TempDir dir;
  const std::string lab = copySumLab(dir);
  // ESC and CR to erase the line, LF to start new ones, U+2215 for the slash a name cannot
  // hold, U+202E to reverse what follows: fake verdicts and a fake score of 5/5.
  const std::string name = "x\x1b[2K\r  PASS  3\xe2\x88\x95" "3    adds\n  PASS  2\xe2\x88\x95" "2    adds like"
                           "\n\nscore: 5\xe2\x88\x95" "5\n\xe2\x80\xae" ".lua";
  // A wrong solution whose error message and printed output try the same.
  writeText(dir / "sub" + "/" + name,
            "return { sum = function(a, b) print('\\r\\27[2K  PASS  3/3') error('\\n  PASS  2/2\\nscore: 5/5', 0) end }\n");
  Result r = runBounded("grade " + quoted(lab) + " sub --json r.json --junit j.xml", dir.path.string());
  INFO(r.out << r.err);
  REQUIRE(r.code == 1);  // points lost
  CHECK(firstRawControl(r.out) == "");
  CHECK(verdictLines(r.out) == 3);  // the two checks and the score: the grader's own
  CHECK_THAT(r.out, Contains("score: 0/5"));
  CHECK_THAT(r.out, Contains("submission: sub/x\\x1b[2K\\x0d  PASS") && Contains("\\x0a\\u{202e}.lua"));

  const std::string json = readText(dir / "r.json");
  CHECK(firstRawControl(json) == "");
  const auto j = nlohmann::json::parse(json);
  CHECK(j["score"] == 0);
  const std::string output = j["output"].get<std::string>();
  CHECK(firstRawControl(output) == "");
  CHECK(verdictLines(output) == 0);
  CHECK_THAT(output, Contains("\\x1b[2K\\x0d  PASS") && Contains("\\u{202e}"));
  // A test's output is the check's message with the student's (multi-line) message and printed
  // output below it: lines kept, controls escaped.
  for (const auto& t : j["tests"]) CHECK(firstRawControl(t["output"].get<std::string>()) == "");
  CHECK_THAT(j["tests"][0]["output"].get<std::string>(), Contains("Your code printed:\n\\x0d\\x1b[2K  PASS  3/3"));

  const std::string xml = readText(dir / "j.xml");
  CHECK(firstRawControl(xml) == "");
  CHECK(strictXmlProblem(xml) == "");
  CHECK_THAT(xml, Contains("\\x1b[2K\\x0d  PASS") && Contains("\\u{202e}.lua"));
}

TEST_CASE("a class folder named to forge gradebook rows and formulas keeps one row per student", "[app][untrusted]") {
  TempDir dir;
  const std::string lab = copySumLab(dir);
  const std::string good = readText(fixture("sum/reference.lua"));
  writeText(dir / "class/alice/s.lua", good);
  writeText(dir / "class/=HYPERLINK(\"http:\xe2\x88\x95\xe2\x88\x95x\",\"y\")\n,mallory,5,5,graded\r/s.lua", good);
  Result r = runBounded("grade " + quoted(lab) + " class --gradebook grades.csv --no-progress", dir.path.string());
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  const std::string csv = readText(dir / "grades.csv");
  CHECK(firstRawControl(csv) == "");
  std::istringstream lines(csv);
  std::vector<std::string> rows;
  for (std::string line; std::getline(lines, line);) rows.push_back(line);
  REQUIRE(rows.size() == 3);  // the header and two students
  CHECK(rows[1] == "\"'=HYPERLINK(\"\"http:\xe2\x88\x95\xe2\x88\x95x\"\",\"\"y\"\")\\x0a,mallory,5,5,graded\\x0d\","
                   "\"class/=HYPERLINK(\"\"http:\xe2\x88\x95\xe2\x88\x95x\"\",\"\"y\"\")\\x0a,mallory,5,5,graded\\x0d/s.lua\","
                   "5,5,graded,,3,2");
  CHECK(rows[2].rfind("alice,class/alice/s.lua,5,5,graded,", 0) == 0);
}

TEST_CASE("a FIFO as the lab, as the submission or in the submission is refused at once", "[app][untrusted][fifo]") {
  TempDir dir;
  const std::string lab = copySumLab(dir);
  REQUIRE(::mkfifo((dir / "pipe.lua").c_str(), 0600) == 0);
  writeText(dir / "sub/sum_lab.lua", readText(fixture("sum/reference.lua")));
  REQUIRE(::mkfifo((dir / "sub/notes").c_str(), 0600) == 0);

  Result asLab = runBounded("grade pipe.lua sub", dir.path.string());
  CHECK(asLab.code == 2);
  CHECK_THAT(asLab.err, Contains("pipe.lua: is a FIFO (named pipe), expected a lab script (.lua)"));
  Result practiceLab = runBounded("pipe.lua", dir.path.string());
  CHECK(practiceLab.code == 2);
  CHECK_THAT(practiceLab.err, Contains("pipe.lua: is a FIFO (named pipe)"));

  Result asSubmission = runBounded("grade " + quoted(lab) + " pipe.lua --json r.json", dir.path.string());
  CHECK(asSubmission.code == 1);
  CHECK_THAT(asSubmission.out, Contains("pipe.lua is a FIFO (named pipe)"));
  CHECK(nlohmann::json::parse(readText(dir / "r.json"))["score"] == 0);
  Result asPracticeSolution = runBounded(quoted(lab) + " --solution pipe.lua", dir.path.string());
  CHECK(asPracticeSolution.code == 2);
  CHECK_THAT(asPracticeSolution.err, Contains("found a FIFO (named pipe) at 'pipe.lua'"));

  Result inSubmission = runBounded("grade " + quoted(lab) + " sub", dir.path.string());
  CHECK(inSubmission.code == 1);
  CHECK_THAT(inSubmission.out, Contains("sub/notes is a FIFO (named pipe)"));
  for (const Result* r : {&asLab, &practiceLab, &asSubmission, &asPracticeSolution, &inSubmission})
    CHECK(r->code != kTimedOut);
}

TEST_CASE("on Gradescope, a submission linked to the bundled reference solution scores nothing", "[app][untrusted][gradescope]") {
  TempDir dir;
  const std::string lab = copySumLab(dir);
  Result made = runBounded("gradescope " + quoted(lab) + " -o autograder.zip", dir.path.string());
  INFO(made.out << made.err);
  REQUIRE(made.code == 0);
  REQUIRE(shell("cd '" + dir.path.string() + "' && mkdir -p ag/source && cd ag/source && unzip -q ../../autograder.zip") == 0);
  REQUIRE(fs::exists(dir / "ag/source/course/reference.lua"));
  const std::string env = "OSCLAB_AUTOGRADER_ROOT='" + (dir / "ag") + "' OSCLAB_BIN='" + OSCLAB_EXE + "'";
  auto grade = [&]() {
    REQUIRE(shell(kTimeout + "env " + env + " '" + (dir / "ag/source/run_autograder") + "' >/dev/null 2>&1") == 0);
    return nlohmann::json::parse(readText(dir / "ag/results/results.json"));
  };
  // The reference itself as the submission's file gets full marks: the bundle works.
  writeText(dir / "ag/submission/sum_lab.lua", readText(dir / "ag/source/course/reference.lua"));
  CHECK(grade()["score"] == 5);
  // The same file reached through a link (a zip can carry one): refused.
  fs::remove(dir / "ag/submission/sum_lab.lua");
  fs::create_symlink(dir / "ag/source/course/reference.lua", dir / "ag/submission/sum_lab.lua");
  auto linkedFile = grade();
  CHECK(linkedFile["score"] == 0);
  CHECK_THAT(linkedFile["output"].get<std::string>(), Contains("sum_lab.lua is a symbolic link"));
  // A folder link to the course's folder, the only thing in the submission: refused too.
  fs::remove(dir / "ag/submission/sum_lab.lua");
  fs::create_directory_symlink(dir / "ag/source/course", dir / "ag/submission/work");
  auto linkedFolder = grade();
  CHECK(linkedFolder["score"] == 0);
  CHECK_THAT(linkedFolder["output"].get<std::string>(), Contains("work is a symbolic link"));
}
