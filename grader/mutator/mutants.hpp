// The source mutator of mutation analysis (`osclab mutants`, docs/authoring.md "How strong are
// the checks?"): small, realistic mistakes made in a solution's Lua text. Grading them is
// grader/mutation/mutation_analysis.hpp's; this room only makes them (and names the rules, which
// a lab's `equivalent_mutants` entries cite, so grader/lab checks them against mutationRules()).
//
// Mutants are made at the token level: a Lua 5.4 tokenizer, then rules that find their pattern
// in the token stream with just enough expression structure (terms of a sum, factors, postfix
// chains, function bodies) to make the mistake a student makes. Only code inside functions is
// mutated. A mutant that does not compile is not a student's solution a grader would see run,
// so it is dropped (counted as `stillborn`); two rules that give the same text give one mutant.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace osclab::grader {

struct LuaToken {
  enum Kind { Name, Keyword, Number, String, Symbol, End };
  Kind kind = End;
  std::string text;
  std::size_t offset = 0, length = 0;  // in the source
  int line = 1;
};

/// The tokens of a Lua 5.4 chunk (comments and white space left out), ending with an End token.
/// Throws std::runtime_error "line N: ..." on an unfinished string or comment.
std::vector<LuaToken> tokenizeLua(const std::string& source);

/// The rules, in report order. Each name is what `equivalent_mutants` entries of a lab use.
///   sign          a binary + <-> -, or a unary minus removed: the sign of one term flipped
///   swap          the operands of a binary - swapped: x_d - x -> x - x_d
///   drop_term     one term of a sum removed: a + b + c -> a + c (also the first, a + b -> b)
///   transpose     :transpose() removed, or added to a matrix (a name that is ever transposed,
///                 inverted or solved with in the file, or ctx.J), but not to the symmetric
///                 inertia matrices (ctx.M, ctx.Lambda, Mq, Mhat, Lambda): that computes the same
///   inverse       :inverse() <-> :transpose()
///   cmul          a:cmul(b) -> a * (b), and a * b -> a:cmul(b)
///   inertia       M <-> Lambda (ctx.M, Mq, Mhat <-> ctx.Lambda, Lambda) in a function using both
///   index         q[1] <-> q[2] (q[k] -> q[k-1] for k >= 3)
///   sin_cos       sin <-> cos
///   constant      a numeric constant (not an index, not 0) times 1.1
///   gain_one      a gain (ctx.gains.X, or a local alias of ctx.gains) replaced by 1:
///                 kp * e -> 1 * e, and for a vector gain kp:cmul(e) -> (e)
///   compare       < <-> <=, > <-> >=
///   zero_return   an early return of a zero vector in a controller: do return ctx.q * 0 end
///                 first in a function whose first parameter is ctx
const std::vector<std::string>& mutationRules();

struct Mutant {
  std::string rule;
  int line = 0;            // of the first changed token, in the original
  std::string function;    // the outermost function it is in: "jacobian", or "jacobian (local)"
  std::string before, after;  // the changed lines, white space collapsed (the one-line diff)
  std::string source;      // the whole mutated chunk
  std::string diff() const { return before + "  ->  " + after; }
};

struct MutantSet {
  std::vector<Mutant> mutants;  // in source order, then rule order; distinct texts
  int stillborn = 0;            // made, but did not compile (not graded, not counted)
};

/// Every mutant of `source` by every rule (`rules`: only those; empty: all). Deterministic.
/// Throws std::runtime_error when `source` itself does not tokenize or compile.
MutantSet generateMutants(const std::string& source, const std::vector<std::string>& rules = {});

/// Whether `source` compiles as a Lua 5.4 text chunk (nothing is run); `error` gets Lua's message.
bool compilesAsLua(const std::string& source, std::string* error = nullptr);

}  // namespace osclab::grader
