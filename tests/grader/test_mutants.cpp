// Mutation analysis (grader/mutator/, grader/mutation/): each rule makes exactly the mutants it claims on a
// small fixture (the expected texts written out by hand), the tokenizer leaves strings and
// comments alone, and grading the mutants of fixture labs gives the scores worked out by hand:
// a weak lab its low score, a strong one 100 %, a hang or a memory bomb killed by the sandbox.
#include <catch2/catch.hpp>

#include <algorithm>

#include "grader/lab/lab.hpp"
#include "grader/mutation/mutation_analysis.hpp"
#include "support.hpp"

using namespace osclab::grader;
using osclab::test::fixture;

namespace {

/// The one-line `after` texts of the mutants `rule` makes of a chunk holding one function
/// `function M.f(...) BODY end` on one line.
std::vector<std::string> afters(const std::string& function, const std::string& rule) {
  const std::string src = "local M = {}\n" + function + "\nreturn M\n";
  std::vector<std::string> out;
  for (const Mutant& m : generateMutants(src, {rule}).mutants) {
    CHECK(m.rule == rule);
    CHECK(m.line == 2);
    CHECK(m.before == function);
    out.push_back(m.after);
  }
  return out;
}

using Texts = std::vector<std::string>;

}  // namespace

TEST_CASE("the tokenizer reads names, numbers, strings, long brackets and skips comments", "[mutants]") {
  const auto t = tokenizeLua("x = 0x1F + 1.5e-3 -- c [[\n s = 'a\\'b' .. [==[\nq]==] --[[ long\n ]] ...");
  std::vector<std::string> texts;
  for (const LuaToken& k : t) texts.push_back(k.text);
  CHECK(texts == Texts{"x", "=", "0x1F", "+", "1.5e-3", "s", "=", "'a\\'b'", "..", "[==[\nq]==]", "...", ""});
  CHECK(t[5].line == 2);
  CHECK(t[10].line == 4);
  CHECK(t.back().kind == LuaToken::End);
  CHECK_THROWS_WITH(tokenizeLua("x = 'open\n"), Catch::Contains("line 1: unfinished string"));
  CHECK_THROWS_WITH(tokenizeLua("--[[ never closed"), Catch::Contains("line 1: unfinished long string or comment"));
}

TEST_CASE("sign: a binary + <-> -, or a unary minus removed", "[mutants]") {
  CHECK(afters("function M.f(k, x, b, v) return -k * x - b * v end", "sign") ==
        Texts{"function M.f(k, x, b, v) return k * x - b * v end",
              "function M.f(k, x, b, v) return -k * x + b * v end"});
}

TEST_CASE("swap: the operands of a binary - swapped, x_d - x -> x - x_d", "[mutants]") {
  CHECK(afters("function M.f(ctx) local e = ctx.x_d - ctx.x return e end", "swap") ==
        Texts{"function M.f(ctx) local e = ctx.x - ctx.x_d return e end"});
  // c - a - b -> c - b - a would be the same sum: not made.
  CHECK(afters("function M.f(a, b, c) return c - a * 2 - b end", "swap") ==
        Texts{"function M.f(a, b, c) return a * 2 - c - b end"});
}

TEST_CASE("drop_term: one term of a sum removed, the first one too", "[mutants]") {
  CHECK(afters("function M.f(ctx, f) return ctx.M * f + ctx.Cqd + ctx.g end", "drop_term") ==
        Texts{"function M.f(ctx, f) return ctx.Cqd + ctx.g end", "function M.f(ctx, f) return ctx.M * f + ctx.g end",
              "function M.f(ctx, f) return ctx.M * f + ctx.Cqd end"});
  CHECK(afters("function M.f(a, b) return a - b end", "drop_term") ==
        Texts{"function M.f(a, b) return - b end", "function M.f(a, b) return a end"});
}

TEST_CASE("transpose: removed, or added to a matrix of the file", "[mutants]") {
  // J is a matrix (it is solved with); F is not; ctx.J always is.
  CHECK(afters("function M.f(ctx, J, F) return J:transpose() * F + J:solve(F) + ctx.J * F end", "transpose") ==
        Texts{"function M.f(ctx, J, F) return J * F + J:solve(F) + ctx.J * F end",
              "function M.f(ctx, J, F) return J:transpose() * F + J:transpose():solve(F) + ctx.J * F end",
              "function M.f(ctx, J, F) return J:transpose() * F + J:solve(F) + ctx.J:transpose() * F end"});
}

TEST_CASE("transpose: never added to the symmetric inertia matrices M and Lambda", "[mutants]") {
  // Mq is solved with, so a matrix of the file; but M^T = M: the mutant would be equivalent.
  CHECK(afters("function M.f(ctx, Mq, J, F) return Mq:solve(F) + ctx.M * F + ctx.Lambda * F + J:inverse() * F end",
               "transpose") == Texts{"function M.f(ctx, Mq, J, F) return Mq:solve(F) + ctx.M * F + ctx.Lambda * F + "
                                     "J:transpose():inverse() * F end"});
}

TEST_CASE("inverse: :inverse() <-> :transpose()", "[mutants]") {
  CHECK(afters("function M.f(J, x) return J:inverse() * x + J:transpose() * x end", "inverse") ==
        Texts{"function M.f(J, x) return J:transpose() * x + J:transpose() * x end",
              "function M.f(J, x) return J:inverse() * x + J:inverse() * x end"});
}

TEST_CASE("cmul: a:cmul(b) -> a * (b), and a * b -> a:cmul(b) on a vector or matrix", "[mutants]") {
  // kp * e: kp is not known to be a vector (a number has no :cmul); ctx.M is.
  CHECK(afters("function M.f(ctx, kp, e) return kp:cmul(e) + kp * e + ctx.M * e end", "cmul") ==
        Texts{"function M.f(ctx, kp, e) return kp * (e) + kp * e + ctx.M * e end",
              "function M.f(ctx, kp, e) return kp:cmul(e) + kp * e + ctx.M:cmul(e) end"});
}

TEST_CASE("inertia: M <-> Lambda in a function that uses both", "[mutants]") {
  CHECK(afters("function M.f(ctx, Lambda, F) return ctx.M * F + Lambda * F end", "inertia") ==
        Texts{"function M.f(ctx, Lambda, F) return Lambda * F + Lambda * F end",
              "function M.f(ctx, Lambda, F) return ctx.M * F + ctx.M * F end"});
  CHECK(afters("function M.f(ctx, F) return ctx.M * F end", "inertia").empty());
}

TEST_CASE("index: q[1] <-> q[2], q[3] -> q[2]", "[mutants]") {
  CHECK(afters("function M.f(q) return q[1] + q[2] * q[3] end", "index") ==
        Texts{"function M.f(q) return q[2] + q[2] * q[3] end", "function M.f(q) return q[1] + q[1] * q[3] end",
              "function M.f(q) return q[1] + q[2] * q[2] end"});
}

TEST_CASE("sin_cos: sin <-> cos", "[mutants]") {
  CHECK(afters("function M.f(a) return math.sin(a) * math.cos(a) end", "sin_cos") ==
        Texts{"function M.f(a) return math.cos(a) * math.cos(a) end",
              "function M.f(a) return math.sin(a) * math.sin(a) end"});
}

TEST_CASE("constant: a number times 1.1, not an index, not 0, not in a string", "[mutants]") {
  CHECK(afters("function M.f(q) return 2 * q[1] + 0 * 0.5 + #'3' end", "constant") ==
        Texts{"function M.f(q) return 2.2 * q[1] + 0 * 0.5 + #'3' end",
              "function M.f(q) return 2 * q[1] + 0 * 0.55 + #'3' end"});
}

TEST_CASE("gain_one: a gain replaced by 1, a vector gain's :cmul(e) by (e)", "[mutants]") {
  CHECK(afters("function M.f(ctx) local g = ctx.gains return g.kp:cmul(ctx.q) + ctx.gains.kv * ctx.qd end", "gain_one") ==
        Texts{"function M.f(ctx) local g = ctx.gains return (ctx.q) + ctx.gains.kv * ctx.qd end",
              "function M.f(ctx) local g = ctx.gains return g.kp:cmul(ctx.q) + 1 * ctx.qd end"});
}

TEST_CASE("compare: < <-> <=, > <-> >=", "[mutants]") {
  CHECK(afters("function M.f(a, b) if a < b or a >= 2 * b then return a end return b end", "compare") ==
        Texts{"function M.f(a, b) if a <= b or a >= 2 * b then return a end return b end",
              "function M.f(a, b) if a < b or a > 2 * b then return a end return b end"});
}

TEST_CASE("zero_return: an early return of a zero vector in a function of ctx", "[mutants]") {
  CHECK(afters("function M.f(ctx) return ctx.M * ctx.qdd_d end", "zero_return") ==
        Texts{"function M.f(ctx) do return ctx.q * 0 end return ctx.M * ctx.qdd_d end"});
  CHECK(afters("function M.f(q) return q end", "zero_return").empty());
}

TEST_CASE("mutants: only inside functions, never in strings or comments, distinct, and compiling", "[mutants]") {
  const std::string src =
      "local M = {}\n"
      "local top = 1 + 2\n"
      "-- 3 - 4 in a comment\n"
      "function M.f(a, b) local s = 'x - y' return a + b end\n"
      "local function helper(v) return v - 1 end\n"
      "return M\n";
  const MutantSet set = generateMutants(src);
  std::vector<int> lines;
  for (const Mutant& m : set.mutants) {
    lines.push_back(m.line);
    CHECK(compilesAsLua(m.source));
    CHECK(m.source != src);
    CHECK(m.source.find("local top = 1 + 2") != std::string::npos);
    CHECK(m.source.find("'x - y'") != std::string::npos);
    CHECK(m.source.find("-- 3 - 4 in a comment") != std::string::npos);
  }
  CHECK(std::all_of(lines.begin(), lines.end(), [](int l) { return l == 4 || l == 5; }));
  // Line 4: sign, drop_term twice (a + b -> b, a); swap needs a '-'. Line 5: sign, swap, drop_term twice, constant.
  CHECK(std::count(lines.begin(), lines.end(), 4) == 3);
  CHECK(std::count(lines.begin(), lines.end(), 5) == 5);
  CHECK(set.mutants[3].function == "helper (local)");
  CHECK(set.mutants[0].function == "f");
  // Distinct texts: two rules making the same text give one mutant.
  std::vector<std::string> texts;
  for (const Mutant& m : set.mutants) texts.push_back(m.source);
  std::sort(texts.begin(), texts.end());
  CHECK(std::adjacent_find(texts.begin(), texts.end()) == texts.end());
  CHECK_THROWS_WITH(generateMutants("function M.f( end"), Catch::Contains("does not compile"));
  CHECK_THROWS_WITH(generateMutants(src, {"sgn"}), Catch::Contains("unknown mutation rule 'sgn'"));
}

TEST_CASE("a mutant that does not compile is counted as stillborn, not graded", "[mutants]") {
  // compare swaps the '<' and '>' of an attribute: `<=const>` and `<const>=` are not Lua.
  const std::string src = "local M = {}\nfunction M.f(a) local k <const> = 2 return a < k end\nreturn M\n";
  const MutantSet set = generateMutants(src, {"compare"});
  CHECK(set.stillborn == 2);
  REQUIRE(set.mutants.size() == 1);
  CHECK(set.mutants[0].after == "function M.f(a) local k <const> = 2 return a <= k end");
}

// ---- Grading the mutants of fixture labs (tests/grader/fixtures/mutants/) ---------------------------

namespace {

MutationReport analyse(const std::string& variant, int jobs = 2) {
  auto lab = Lab::load(fixture("mutants/weak_lab.lua"), {variant});
  MutationOptions o;
  o.jobs = jobs;
  return analyseMutants(*lab, o);
}

std::vector<std::string> statuses(const MutationReport& r) {
  std::vector<std::string> out;
  for (const MutantResult& m : r.results) out.push_back(m.mutant.rule + " " + m.mutant.after.substr(30) + ": " + m.status);
  return out;
}

}  // namespace

TEST_CASE("a weak lab gets the low mutation score it deserves, a strong one 100 %", "[mutants]") {
  // The mutants and their fates are worked out by hand in weak_lab.lua's header.
  const MutationReport weak = analyse("weak");
  CHECK(statuses(weak) == Texts{"sign return k * x - b * v end: killed", "swap return b * v - -k * x end: killed",
                                "drop_term return - b * v end: killed", "drop_term return -k * x end: survived",
                                "sign return -k * x + b * v end: survived"});
  CHECK(weak.total.killed == 3);
  CHECK(weak.total.survived == 2);
  CHECK(weak.total.percent() == Approx(60.0));
  REQUIRE(weak.functions.size() == 1);
  CHECK(weak.functions[0].function == "damped");
  CHECK(weak.results[0].killedBy == Texts{"force at rest"});
  const std::string text = mutationTextReport(weak);
  CHECK_THAT(text, Catch::Contains("SURVIVED  #4  drop_term  "));
  CHECK_THAT(text, Catch::Contains("damped.lua:3  damped\n      function M.damped(k, b, x, v) return -k * x - b * v end  ->  "
                                   "function M.damped(k, b, x, v) return -k * x end"));
  CHECK_THAT(text, Catch::Contains("mutation score: 3/5 = 60.0 % (2 survived)"));

  const MutationReport strong = analyse("strong");
  CHECK(strong.total.killed == 5);
  CHECK(strong.total.percent() == Approx(100.0));
  // The survivors of the weak lab are killed by the check in motion only.
  CHECK(strong.results[3].killedBy == Texts{"force in motion"});
  CHECK(strong.results[0].killedBy == Texts{"force at rest", "force in motion"});
  // damped(2, 3, 0.5, 1) = -4 is missed by every mutant (-2, 4, -3, -1, 2): the check in motion
  // kills all five, two of them alone; the one at rest kills three, none alone.
  REQUIRE(strong.checks.size() == 2);
  CHECK(strong.checks[0].kills == 3);
  CHECK(strong.checks[0].onlyKiller == 0);
  CHECK(strong.checks[1].kills == 5);
  CHECK(strong.checks[1].onlyKiller == 2);
  CHECK_FALSE(strong.results[3].hiddenOnly);
}

TEST_CASE("declared equivalent mutants are reported apart and left out of the score", "[mutants]") {
  const MutationReport r = analyse("equivalent");
  CHECK(r.results[4].status == "equivalent");
  CHECK(r.results[4].reason == "the fixture says so (v is always 0 here)");
  CHECK(r.results[3].status == "survived");
  CHECK(r.total.equivalent == 1);
  CHECK(r.total.percent() == Approx(75.0));  // 3 of the 4 counted
  const std::string text = mutationTextReport(r);
  CHECK_THAT(text, Catch::Contains("equivalent (declared in the lab; not counted):\n  equivalent  #5  sign"));
  CHECK_THAT(text, Catch::Contains("3/4 = 75.0 % (1 survived, 1 equivalent not counted)"));
}

TEST_CASE("a declared equivalent mutant that matches no mutant is the lab author's error", "[mutants]") {
  CHECK_THROWS_MATCHES(analyse("stale"), MutationSetupError,
                       Catch::Matchers::Predicate<MutationSetupError>([](const MutationSetupError& e) {
                         const std::string w = e.what();
                         return w.find("weak_lab.lua: equivalent_mutants[1] (rule 'constant', line 3) matches no mutant of") !=
                                    std::string::npos &&
                                w.find("the mutants made on line 3:\n    sign: ") != std::string::npos;
                       }, "names the declaration and lists the mutants of its line"));
  // A misspelt rule is refused when the lab loads.
  osclab::test::TempDir dir;
  osclab::test::writeText(dir / "bad.lua",
                          "return osclab.lab{ id = 'b', title = 't', functions = {}, experiments = { { name = 'e', run = "
                          "function() return {} end } }, equivalent_mutants = { { rule = 'sgn', line = 1, reason = 'r' } } }");
  CHECK_THROWS_WITH(Lab::load(dir / "bad.lua"), Catch::Contains("equivalent_mutants[1].rule: expected one of sign, swap"));
  osclab::test::writeText(dir / "noreason.lua",
                          "return osclab.lab{ id = 'b', title = 't', functions = {}, experiments = { { name = 'e', run = "
                          "function() return {} end } }, equivalent_mutants = { { rule = 'sign', line = 1 } } }");
  CHECK_THROWS_WITH(Lab::load(dir / "noreason.lua"), Catch::Contains("equivalent_mutants[1].reason: expected a string"));
}

TEST_CASE("the same mutation run twice gives the same report, whatever the jobs", "[mutants]") {
  const std::string once = mutationJson(analyse("weak", 1)), twice = mutationJson(analyse("weak", 2));
  CHECK(once == twice);
  CHECK_THAT(once, Catch::Contains("\"score_percent\": 60.0"));
}

TEST_CASE("mutants that hang or exhaust memory are killed by the sandbox's limits", "[mutants]") {
  auto lab = Lab::load(fixture("mutants/loop_lab.lua"));
  MutationOptions o;
  o.jobs = 2;
  const MutationReport r = analyseMutants(*lab, o);
  std::vector<std::string> seen;
  for (const MutantResult& m : r.results) seen.push_back(m.mutant.rule + " " + m.status + " " + m.gradeStatus);
  // loop.lua's header: i = 1 and i = i loop without end, i = i - 1 fills a table without end.
  CHECK(seen == Texts{"constant killed graded", "compare killed graded", "drop_term killed timeout",
                      "drop_term killed timeout", "sign killed memory", "constant killed graded"});
  CHECK(r.total.percent() == Approx(100.0));
}
