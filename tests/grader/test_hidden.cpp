// Nothing hidden reaches a student: for every lab in labs/ and the fixture labs with hidden
// checks, a hidden check's inputs and expected values appear in no student-visible output
// (results.json's visible output and visible tests' outputs, JUnit, the grade report.html, a
// practice run's stdout), on every path: graded, failed by the solution's errors, and not graded
// because of a grader error.
//
// What is hidden is found independently of the reports under test: the hidden-only checks (a
// hidden check whose run no visible check judges: Lab::runOf) are graded with two submissions
// made from the lab's starter, one that prints the inputs each function receives ("LEAK<...>")
// and then answers as the starter, one that raises them as its error. The instructor's copy of
// those checks' outputs (CheckReport::output) then holds their inputs and expected values; each
// such text that no visible check's output holds is a secret.
#include <catch2/catch.hpp>

#include <regex>
#include <set>
#include <sstream>

#include "grader/grading/grading.hpp"
#include "grader/practice/practice.hpp"
#include "report/page.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using namespace osclab::grader;
using osclab::test::fixture;
using osclab::test::readText;
using osclab::test::TempDir;
using osclab::test::writeText;

namespace {

std::vector<std::string> labsWithHiddenChecks() {
  std::vector<std::string> labs;
  for (const auto& f : fs::directory_iterator(std::string(OSCLAB_SOURCE_TREE) + "/labs"))
    if (f.path().extension() == ".lua") labs.push_back(f.path().string());
  std::sort(labs.begin(), labs.end());
  labs.push_back(fixture("mini_lab.lua"));
  labs.push_back(fixture("hostile/arm_lab.lua"));
  return labs;
}

// Shows every input a student function gets: numbers as %.17g and %g, objects by tostring and,
// for a context, its desired values and state.
const char* kShow = R"lua(
local fields = { "t", "q", "qd", "q_d", "qd_d", "qdd_d", "x_d", "xd_d", "xdd_d", "x" }
local function show(x, deep)
  local t = type(x)
  if t == "number" then return string.format("%.17g|%g", x, x) end
  if t ~= "table" and t ~= "userdata" then return tostring(x) end
  local ok, s = pcall(tostring, x)
  local out = ok and s or t
  if deep then
    for _, k in ipairs(fields) do
      local got, v = pcall(function() return x[k] end)
      if got and v ~= nil then out = out .. " " .. k .. "=" .. show(v, false) end
    end
    if t == "table" then for k, v in pairs(x) do out = out .. " " .. tostring(k) .. "=" .. show(v, false) end end
  end
  return out
end
local function said(...)
  local parts = {}
  for i = 1, select("#", ...) do parts[#parts + 1] = show(select(i, ...), true) end
  return "LEAK<" .. table.concat(parts, ";") .. ">"
end
)lua";

// The starter's functions, each printing what it got on its first call: the runs complete.
std::string printingStarter(const Lab& lab) {
  return std::string(kShow) + "local starter = (function()\n" + readText(lab.starter) +
         "\nend)()\nlocal M, told = {}, {}\nfor name, f in pairs(starter) do\n"
         "  M[name] = function(...) if not told[name] then told[name] = true print(said(...)) end return f(...) end\n"
         "end\nreturn M\n";
}

// Every function raising what it got (and printing it): the runs stop at their first call.
std::string raisingLeak(const Lab& lab) {
  std::string s = std::string(kShow) + "local M = {}\n";
  for (const StudentFunction& f : lab.functions)
    s += "M['" + f.name + "'] = function(...) local s = said(...) print(s) error(s, 0) end\n";
  return s + "return M\n";
}

struct Secrets {
  std::set<std::string> texts;
  std::set<std::string> visibleTexts;  // of visible checks: not secret even where a hidden check says them too
};

// The hidden-only checks of `lab` (their runs are judged by no visible check).
std::vector<bool> hiddenOnly(const Lab& lab) {
  std::set<std::string> visibleRuns;
  for (const Check& c : lab.checks)
    if (c.visibility == Visibility::Visible) visibleRuns.insert(lab.runOf(c).key());
  std::vector<bool> out;
  for (const Check& c : lab.checks) out.push_back(c.visibility != Visibility::Visible && !visibleRuns.count(lab.runOf(c).key()));
  return out;
}

// The LEAK<...> tokens and the lines naming expected values in the hidden-only checks' outputs.
void collect(const Lab& lab, const GradeReport& r, Secrets& s) {
  static const std::regex leak("LEAK<[^>]*>");
  const std::vector<bool> hidden = hiddenOnly(lab);
  for (std::size_t i = 0; i < r.checks.size(); ++i) {
    const bool visible = lab.checks[i].visibility == Visibility::Visible;
    if (!hidden[i] && !visible) continue;  // a hidden check on a visible check's run: nothing of its own
    const std::string& out = r.checks[i].output;
    std::set<std::string>& into = hidden[i] ? s.texts : s.visibleTexts;
    for (auto m = std::sregex_iterator(out.begin(), out.end(), leak); m != std::sregex_iterator(); ++m) into.insert((*m)[0]);
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
      const auto first = line.find_first_not_of(' ');
      if (first == std::string::npos) continue;
      line = line.substr(first);
      if (line.size() >= 12 && (line.find("expected") != std::string::npos || line.find("within") != std::string::npos))
        into.insert(line);
    }
  }
}

std::string xmlForm(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : c == '"' ? "&quot;" : c == '\'' ? "&apos;" : std::string(1, c);
  return out;
}

// The secrets that `text` (a student-visible output) shows, raw or escaped as HTML or XML.
std::vector<std::string> shown(const Secrets& s, const std::string& text) {
  std::vector<std::string> found;
  for (const std::string& secret : s.texts) {
    if (s.visibleTexts.count(secret)) continue;
    for (const std::string& form : {secret, osclab::report::escapeHtml(secret), xmlForm(secret)})
      if (text.find(form) != std::string::npos) {
        found.push_back(secret);
        break;
      }
  }
  return found;
}

// What a student may read of a report: results.json's visible parts, JUnit, report.html.
std::vector<std::pair<std::string, std::string>> studentViews(const Lab& lab, const GradeReport& r, const std::string& dir) {
  const Json j = Json::parse(resultsJson(r));
  std::string visible = j.value("output", "");
  for (const Json& t : j["tests"])
    if (t.value("visibility", "") == "visible") visible += "\n" + t.value("output", "");
  return {{"results.json", visible},
          {"JUnit", junitXml(r)},
          {"report.html", osclab::report::renderHtml(gradePage(lab, r, dir))}};
}

void checkNothingShown(const Lab& lab, const GradeReport& r, const Secrets& s, const std::string& dir, const std::string& path) {
  for (const auto& [where, text] : studentViews(lab, r, dir)) {
    INFO(path << ": " << where);
    CHECK(shown(s, text).empty());
  }
}

}  // namespace

TEST_CASE("no hidden check's inputs or expected values reach what a student reads, for every lab", "[grading][hidden]") {
  for (const std::string& path : labsWithHiddenChecks()) {
    INFO(path);
    auto lab = Lab::load(path);
    const std::vector<bool> hidden = hiddenOnly(*lab);
    REQUIRE(std::count(hidden.begin(), hidden.end(), true) > 0);
    REQUIRE_FALSE(lab->starter.empty());
    TempDir dir;
    writeText(dir / "printing.lua", printingStarter(*lab));
    writeText(dir / "raising.lua", raisingLeak(*lab));
    const std::string out = dir / "out";
    const GradeReport printing = gradeOneSubmission(*lab, dir / "printing.lua", computeReferences(*lab, out), out, 2, true);
    const GradeReport raising = gradeOneSubmission(*lab, dir / "raising.lua", computeReferences(*lab, out), out, 2, true);
    REQUIRE(printing.graded);
    REQUIRE(raising.graded);
    Secrets s;
    collect(*lab, printing, s);
    collect(*lab, raising, s);
    // The instructor's copy holds them, so their absence below means something: the hidden inputs
    // (printed and raised) and what a hidden check expected.
    CHECK(std::count_if(s.texts.begin(), s.texts.end(), [](const std::string& t) { return t.rfind("LEAK<", 0) == 0; }) > 0);
    CHECK(std::count_if(s.texts.begin(), s.texts.end(), [](const std::string& t) { return t.rfind("LEAK<", 0) != 0; }) > 0);
    CHECK_THAT(textReport(raising, false), Catch::Matchers::Contains("LEAK<"));

    checkNothingShown(*lab, printing, s, out, path + " (printing starter)");
    checkNothingShown(*lab, raising, s, out, path + " (raising inputs)");
    // Not graded: a grader error whose reason holds every secret (a lab's message may quote
    // anything), and an interruption.
    std::string everything;
    for (const std::string& t : s.texts) everything += t + "\n";
    checkNothingShown(*lab, graderErrorReport(*lab, "raising.lua", everything), s, out, path + " (grader error)");
    checkNothingShown(*lab, interruptedReport(*lab, "raising.lua", "grading was interrupted (SIGTERM)"), s, out, path + " (interrupted)");

    // The practice run, which runs the visible checks only.
    PracticeOptions o;
    o.solution = dir / "raising.lua";
    o.outputDirectory = dir / "practice";
    o.jobs = 2;
    std::ostringstream practiceOut, practiceErr;
    practiceRun(*lab, o, practiceOut, practiceErr);
    INFO("practice run");
    CHECK(shown(s, practiceOut.str() + practiceErr.str() + readText(dir / "practice/report.html")).empty());
  }
}

TEST_CASE("a grader error on a hidden check's run says nothing of it where a student reads", "[grading][hidden][grader_error]") {
  // The reference's run of the hidden set point fails with a message quoting that set point
  // (a lab's error may say anything): the submission is not graded, and only the instructor's
  // text report names the reason.
  auto lab = Lab::load(fixture("hostile/arm_lab.lua"));
  const std::vector<bool> hidden = hiddenOnly(*lab);
  std::set<std::string> hiddenKeys;
  for (std::size_t i = 0; i < lab->checks.size(); ++i)
    if (hidden[i]) hiddenKeys.insert(lab->runOf(lab->checks[i]).key());
  const std::string secret = "the set point (-0.6180339, 1.4142135) was not reached: expected [-0.6161, 1.41]";
  ReferenceProvider failing = [&](const std::vector<RunKey>& keys) {
    std::map<std::string, RunRecord> out;
    for (const RunKey& k : keys) {
      RunRecord r;
      r.kind = "lab error";
      r.error = hiddenKeys.count(k.key()) ? secret : "the reference is unavailable";
      out[k.key()] = r;
    }
    return out;
  };
  TempDir dir;
  const GradeReport r = gradeOneSubmission(*lab, fixture("hostile/reference.lua"), failing, dir / "out", 1, true);
  REQUIRE(r.graderError);
  CHECK_THAT(textReport(r, false), Catch::Matchers::Contains(secret));  // the instructor's
  CHECK_THAT(r.problem, Catch::Matchers::Contains(secret));
  Secrets s;
  s.texts = {secret, "-0.6180339", "1.4142135"};
  checkNothingShown(*lab, r, s, dir / "out", "grader error");
  const Json j = Json::parse(resultsJson(r));
  CHECK(j["extra_data"]["status"] == "grader_error");
  CHECK_THAT(j["extra_data"]["grader_error"].get<std::string>(),
             Catch::Matchers::Contains("hidden check 'reaches another set point' could not be judged"));
  CHECK(j["extra_data"].dump().find("-0.618") == std::string::npos);
}
