// The hostile submissions of tests/grader/fixtures/hostile/ (each file's header says what it
// attacks), graded and practised as a student and Gradescope would, against the small arm lab
// there: whatever numbers a solution returns, every report is written and the lab's plots are
// drawn; a practice run's verdict lines are the lab's own, whatever a solution writes; every
// JUnit file is well-formed to a strict parser; no hidden check's inputs or expected values reach
// a student-visible field, on Gradescope's grader-error path either.
#include <catch2/catch.hpp>

#include <regex>
#include <set>

#include <nlohmann/json.hpp>

#include "run.hpp"
#include "support/xml.hpp"

namespace fs = std::filesystem;
using namespace osclab::test;
using Catch::Matchers::Contains;

namespace {

constexpr int kTimedOut = 124;  // timeout(1)'s exit code

std::string hostile(const std::string& name) { return fixture("hostile/" + name); }
const std::string kLab = hostile("arm_lab.lua");

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

Result runBounded(const std::string& args, const std::string& cwd) {
  return runProgram("timeout", "120 " + quoted(OSCLAB_EXE) + " " + args, cwd);
}

// Lines of a practice run's stdout that read as a verdict or as the score: "  PASS  ", "  FAIL  ",
// "  PART  ", "  ----  " at the verdicts' column, or "visible score:" at the start.
int practiceVerdictLines(const std::string& out) {
  std::istringstream in(out);
  int n = 0;
  for (std::string line; std::getline(in, line);)
    for (const char* head : {"  PASS  ", "  FAIL  ", "  PART  ", "  ----  ", "visible score:"})
      n += line.rfind(head, 0) == 0;
  return n;
}

// The first raw control byte (but newline) or bidirectional override in `text`, or "".
std::string firstRawControl(const std::string& text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if ((c < 0x20 && c != '\n') || c == 0x7f) return "byte " + std::to_string(c) + " at " + std::to_string(i);
  }
  if (text.find("\xe2\x80\xae") != std::string::npos) return "U+202E";
  return "";
}

// Every SVG path of report.html: its d attribute holds only path commands and whole numbers (a
// non-finite coordinate would print as nan, inf or a huge number).
void checkPaths(const std::string& html) {
  static const std::regex path("<path class=\"curve[^\"]*\" stroke=\"[^\"]*\" d=\"([^\"]*)\"");
  static const std::regex clean("^[Ml0-9 -]*$");
  int paths = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), path); it != std::sregex_iterator(); ++it, ++paths) {
    const std::string d = (*it)[1];
    INFO(d.substr(0, 200));
    CHECK(std::regex_match(d, clean));
    // Each number within the 6000 x 1900 viewBox, give or take a margin.
    static const std::regex number("-?[0-9]+");
    int outside = 0;
    for (auto n = std::sregex_iterator(d.begin(), d.end(), number); n != std::sregex_iterator(); ++n)
      outside += (*n)[0].length() > 6 || std::abs(std::stoll((*n)[0])) > 20000;
    CHECK(outside == 0);
  }
  CHECK(paths > 0);
}

}  // namespace

TEST_CASE("whatever numbers a solution returns, grade --out writes results.json, JUnit and report.html",
          "[app][hostile][numbers]") {
  const std::string attack = GENERATE("huge_torque.lua", "subnormal_torque.lua", "extreme_mix.lua");
  TempDir dir;
  Result r = runBounded("grade " + quoted(kLab) + " " + quoted(hostile(attack)) + " --json r.json --junit j.xml --out out",
                        dir.path.string());
  INFO(attack << "\n" << r.out << r.err);
  CHECK(r.code == 1);  // points lost: a verdict on the solution, not a grader error (3)
  CHECK(r.err.find("grader error") == std::string::npos);
  const auto results = nlohmann::json::parse(readText(dir / "r.json"));
  CHECK(results["extra_data"]["status"] != "grader_error");
  CHECK(results["tests"].size() == 3);
  CHECK(results["score"].get<double>() >= 0);
  CHECK(results["score"].get<double>() < 5);
  CHECK(strictXmlProblem(readText(dir / "j.xml")) == "");
  REQUIRE(fs::exists(dir / "out/report.html"));
  checkPaths(readText(dir / "out/report.html"));
}

TEST_CASE("whatever numbers a solution returns, a practice run draws the lab's plots and judges its checks",
          "[app][hostile][numbers]") {
  const std::string attack = GENERATE("huge_torque.lua", "subnormal_torque.lua", "extreme_mix.lua");
  TempDir dir;
  Result r = runBounded(quoted(kLab) + " --solution " + quoted(hostile(attack)) + " --out out", dir.path.string());
  INFO(attack << "\n" << r.out << r.err);
  CHECK(r.code == 1);
  CHECK(r.err.find("grader error") == std::string::npos);
  CHECK(r.out.find("not graded") == std::string::npos);
  CHECK(r.out.find("plot") == std::string::npos);  // no plot error among the notes
  for (const char* plot : {"out/hold_tau.png", "out/hold_e.png", "out/report.html"}) CHECK(fs::exists(dir / plot));
  checkPaths(readText(dir / "out/report.html"));
}

TEST_CASE("a practice run's verdict lines are the lab's checks, whatever a solution writes", "[app][hostile][forge]") {
  const std::string attack = GENERATE("forge_error_lines.lua", "forge_event_kinds.lua", "nonchar_text.lua");
  TempDir dir;
  Result r = runBounded(quoted(kLab) + " --solution " + quoted(hostile(attack)) + " --out out", dir.path.string());
  INFO(attack << "\n" << r.out << r.err);
  CHECK(r.code == 1);
  // Two visible checks and the score line; the hidden check is named by count only.
  CHECK(practiceVerdictLines(r.out) == 3);
  CHECK_THAT(r.out, Contains("visible score: 0/3"));
  CHECK(firstRawControl(r.out) == "");
  if (attack == std::string("forge_event_kinds.lua"))
    CHECK_THAT(r.out, Contains("kind 'singularity' is reserved for the engine's own events"));

  // The graded report too: its verdict lines are the three checks' and the score's.
  Result g = runBounded("grade " + quoted(kLab) + " " + quoted(hostile(attack)) + " --junit j.xml", dir.path.string());
  INFO(g.out << g.err);
  CHECK(g.code == 1);
  CHECK(firstRawControl(g.out) == "");
  int graded = 0;
  std::istringstream in(g.out);
  for (std::string line; std::getline(in, line);)
    for (const char* head : {"  PASS  ", "  FAIL  ", "  PART  ", "  ----  ", "score:"}) graded += line.rfind(head, 0) == 0;
  CHECK(graded == 4);
  CHECK(strictXmlProblem(readText(dir / "j.xml")) == "");
}

TEST_CASE("JUnit with U+FFFE, U+FFFF, a lone surrogate and NUL in a solution's text is well-formed XML",
          "[app][hostile][junit]") {
  TempDir dir;
  Result g = runBounded("grade " + quoted(kLab) + " " + quoted(hostile("nonchar_text.lua")) + " --junit j.xml", dir.path.string());
  INFO(g.out << g.err);
  REQUIRE(g.code == 1);
  const std::string xml = readText(dir / "j.xml");
  CHECK(strictXmlProblem(xml) == "");
  // Each shown escaped, in the visible checks' failures (the hidden one is named only).
  CHECK_THAT(xml, Contains("a\\u{fffe}b\\u{ffff}c\\xed\\xa0\\x80d\\x00e\\x0cf\\xc0\\x80g"));
}

TEST_CASE("on Gradescope, a hidden check's inputs and expected values never reach results.json's visible text",
          "[app][hostile][gradescope]") {
  TempDir dir;
  Result made = runBounded("gradescope " + quoted(kLab) + " -o autograder.zip", dir.path.string());
  INFO(made.out << made.err);
  REQUIRE(made.code == 0);
  const std::string root = dir / "ag";
  REQUIRE(shell("mkdir -p '" + root + "/source' && cd '" + root + "/source' && unzip -q ../../autograder.zip && "
                "cp run_autograder ../run_autograder") == 0);
  auto grade = [&](const std::string& file, const std::string& bin, std::string& printed) {
    REQUIRE(shell("rm -rf '" + root + "/submission' '" + root + "/results' && mkdir -p '" + root + "/submission'") == 0);
    writeText(root + "/submission/controller.lua", readText(file));
    Result r = runProgram("timeout", "120 '" + root + "/run_autograder'", dir.path.string(),
                          "OSCLAB_AUTOGRADER_ROOT='" + root + "' OSCLAB_BIN='" + bin + "'");
    CHECK(r.code == 0);
    printed = r.out + r.err;
    return nlohmann::json::parse(readText(root + "/results/results.json"));
  };
  // The visible text of a results.json: its output and the visible tests' outputs.
  auto visibleText = [](const nlohmann::json& j) {
    std::string text = j.value("output", "");
    for (const auto& t : j["tests"])
      if (t.value("visibility", "") == "visible") text += "\n" + t.value("output", "");
    return text;
  };
  const std::vector<std::string> secrets = {"-0.618", "1.414", "-0.6161, 1.41"};  // the hidden set point, its expected q

  SECTION("a solution that raises the hidden inputs it was given") {
    std::string printed;
    const auto j = grade(hostile("leak_hidden_inputs.lua"), OSCLAB_EXE, printed);
    INFO(j.dump(2));
    CHECK(j["score"] == 3);  // the visible checks pass; the hidden run fails by the solution's own error
    for (const std::string& s : secrets) CHECK(visibleText(j).find(s) == std::string::npos);
    CHECK_THAT(printed, Contains("LEAK -0.61803390000000002"));  // the instructor's log has it
  }
  SECTION("osclab fails after its log listed the hidden checks") {
    // An osclab that prints the graded report's hidden lines and dies without results.json.
    const std::string fake = dir / "fake_osclab.sh";
    writeText(fake, "#!/bin/sh\n[ \"$1\" = --version ] && { echo 'osclab 0'; exit 0; }\n"
                    "echo '  FAIL  0/2    reaches another set point  [hidden]'\n"
                    "echo '        final q: expected [-0.6161, 1.41] +- 0.05, seen [0, 0] (q_d = -0.6180339, 1.4142135)'\n"
                    "kill -SEGV $$\n");
    REQUIRE(shell("chmod +x '" + fake + "'") == 0);
    std::string printed;
    const auto j = grade(hostile("leak_hidden_inputs.lua"), fake, printed);
    INFO(j.dump(2));
    CHECK(j["extra_data"]["status"] == "grader_error");
    for (const std::string& s : secrets) CHECK(j.dump().find(s) == std::string::npos);
    CHECK_THAT(printed, Contains("expected [-0.6161, 1.41]"));
  }
}
