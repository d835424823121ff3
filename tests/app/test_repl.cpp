// `osclab repl` driven through a pipe (stdin not a terminal: no prompts, no readline), as a
// student's session would go: values printed, multi-line chunks, errors that do not end it,
// exit, and its outputs in out/repl/. Values are checked against the two-link arm's closed form.
#include <catch2/catch.hpp>
#include <cmath>
#include <regex>

#include "run.hpp"

using namespace osclab::test;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

namespace {

/// Runs `osclab ARGS` in `dir` with `input` on stdin.
Result repl(const TempDir& dir, const std::string& input, const std::string& args = "repl") {
  writeText(dir / "input.lua", input);
  const std::string cmd = "cd '" + dir.path.string() + "' && '" + OSCLAB_EXE + "' " + args +
                          " <input.lua >stdout.txt 2>stderr.txt";
  Result r;
  r.code = shell(cmd);
  r.out = readText(dir / "stdout.txt");
  r.err = readText(dir / "stderr.txt");
  return r;
}

/// The number on the line of `text` that follows `label` (printed by the session as `label value`).
double numberAfter(const std::string& text, const std::string& label) {
  std::smatch m;
  REQUIRE(std::regex_search(text, m, std::regex(label + "\\s+([-+0-9.eE]+)")));
  return std::stod(m[1].str());
}

}  // namespace

TEST_CASE("osclab repl prints expressions, runs multi-line chunks and survives errors", "[app][repl]") {
  TempDir dir;
  const Result r = repl(dir,
                        "arm = osclab.two_link_arm()\n"
                        "arm:model{0.3, 1.2}.M\n"
                        "'M12', arm:model{0.3, 1.2}.M[1][2]\n"
                        "= 'x1', arm:model{0.3, 1.2}.x[1]\n"
                        "for i = 1, 3 do\n"
                        "  print('square', i * i)\n"
                        "end\n"
                        "nosuch.field\n"
                        "local v = vec{1, 2\n"
                        "}; print('sum', (v + vec{3, 4}):norm())\n"
                        "error('mine')\n"
                        "print('still', 'here')\n"
                        "exit\n"
                        "print('not reached')\n");
  INFO("stdout:\n" << r.out << "stderr:\n" << r.err);
  CHECK(r.code == 0);
  // Uniform rods, l = m = 1: M12 = I2 + m2 (lc2^2 + l1 lc2 cos q2) = 1/12 + 1/4 + cos(1.2) / 2;
  // the tip x = cos q1 + cos(q1 + q2).
  CHECK_THAT(numberAfter(r.out, "M12"), WithinAbs(1.0 / 12 + 0.25 + 0.5 * std::cos(1.2), 1e-12));
  CHECK_THAT(numberAfter(r.out, "x1"), WithinAbs(std::cos(0.3) + std::cos(1.5), 1e-12));
  CHECK_THAT(r.out, Contains("mat{"));  // the matrix as tostring shows it
  CHECK_THAT(r.out, Contains("square\t1\nsquare\t4\nsquare\t9\n"));
  CHECK_THAT(numberAfter(r.out, "sum"), WithinAbs(std::hypot(4, 6), 1e-12));
  CHECK_THAT(r.err, Contains("undefined global 'nosuch'"));
  CHECK_THAT(r.err, Contains("stdin:1: mine"));
  CHECK_THAT(r.out, Contains("still\there"));
  CHECK_THAT(r.out, !Contains("not reached"));
  CHECK_THAT(r.out, !Contains("> "));  // no prompts without a terminal
}

TEST_CASE("osclab repl ends at the end of its input, says what an unfinished chunk lacks, and writes into out/repl",
          "[app][repl]") {
  TempDir dir;
  const Result r = repl(dir,
                        "res = osclab.simulate{ plant = osclab.two_link_arm(), controller = osclab.zero_torque(), duration = 0.01 }\n"
                        "print('wrote', res:csv('free.csv'))\n"
                        "for i = 1, 2 do\n");
  INFO("stdout:\n" << r.out << "stderr:\n" << r.err);
  CHECK(r.code == 0);
  CHECK_THAT(r.out, Contains("wrote\tout/repl/free.csv"));
  CHECK(std::filesystem::is_regular_file(dir / "out/repl/free.csv"));
  CHECK_THAT(r.err, Contains("'end' expected"));
  // --out: another folder.
  TempDir other;
  const Result o = repl(other, "print(osclab.simulate{ plant = osclab.two_link_arm(), controller = osclab.zero_torque(), "
                               "duration = 0.01 }:csv('r.csv'))\n", "repl --out mine");
  CHECK_THAT(o.out, Contains("mine/r.csv"));
  CHECK(std::filesystem::is_regular_file(other / "mine/r.csv"));
}

TEST_CASE("osclab with no arguments and no terminal on stdin still says what it expects", "[app][repl]") {
  TempDir dir;
  const Result r = repl(dir, "print('hello')\n", "");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("expected a lab script or a command"));
  CHECK_THAT(r.err, Contains("osclab repl"));
}
