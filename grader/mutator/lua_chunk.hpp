// A Lua chunk's tokens with the structure the mutation rules read (private to grader/mutator):
// which outermost function each token is in, which names are being declared, where a postfix
// chain, a factor or a term of a sum ends, and which names are matrices. Just enough expression
// structure to make the mistakes a student makes (mutants.hpp); not a Lua parser.
#pragma once

#include <cstddef>
#include <set>
#include <string>
#include <vector>

#include "grader/mutator/mutants.hpp"

namespace osclab::grader::mutator {

constexpr std::size_t npos = static_cast<std::size_t>(-1);

/// A function's body in tokens: [bodyFirst, bodyEnd), the `end` excluded.
struct FunctionRegion {
  std::string name;                        // "jacobian", "jacobian (local)", "(anonymous)"
  std::size_t bodyFirst = 0, bodyEnd = 0;  // tokens [bodyFirst, bodyEnd)
  std::size_t bodyOffset = 0;              // just after the parameter list's ')'
  std::vector<std::string> parameters;
  bool outermost = false;
};

class LuaChunk {
 public:
  /// Tokenizes `source` (tokenizeLua; throws on an unfinished string or comment).
  explicit LuaChunk(const std::string& source);

  const std::string& source() const { return src_; }
  std::size_t size() const { return t_.size(); }  // the End token included
  const std::vector<FunctionRegion>& functions() const { return functions_; }

  // ---- tokens (an index past the end reads the End token) ----
  const LuaToken& at(std::size_t i) const { return t_[i < t_.size() ? i : t_.size() - 1]; }
  bool is(std::size_t i, const char* text) const {
    return i < t_.size() && (at(i).kind == LuaToken::Symbol || at(i).kind == LuaToken::Keyword) && at(i).text == text;
  }
  bool isName(std::size_t i) const { return i < t_.size() && at(i).kind == LuaToken::Name; }
  /// The index of the outermost function whose body holds token i, or -1 (not mutated).
  int owner(std::size_t i) const { return i < owner_.size() ? owner_[i] : -1; }
  /// One past the last character of token `last` in the source.
  std::size_t endOffset(std::size_t last) const { return at(last).offset + at(last).length; }

  // ---- expression structure (one past the end, or npos when the tokens are no such thing) ----
  std::size_t matchForward(std::size_t open) const;   // the bracket closing the one at `open`
  std::size_t matchBackward(std::size_t close) const;  // the bracket opening the one at `close`
  bool endsExpression(std::size_t i) const;            // so a '-' after it is binary
  bool binaryAdditive(std::size_t i) const { return (is(i, "+") || is(i, "-")) && i > 0 && endsExpression(i - 1); }
  bool unaryMinus(std::size_t i) const { return is(i, "-") && (i == 0 || !endsExpression(i - 1)); }
  /// A postfix chain: Name or ( ... ), then .Name, [ ... ], :Name(args), (args).
  std::size_t chainEnd(std::size_t i) const;
  /// A literal, a table constructor or a chain.
  std::size_t primaryEnd(std::size_t i) const;
  /// Unary operators, a primary, and a power (right-associative).
  std::size_t factorEnd(std::size_t i) const;
  /// A term of a sum: factors joined by * / // %.
  std::size_t termEnd(std::size_t i) const;
  /// The first token of the term left of the binary operator at k; `chainStart` says whether the
  /// token before it ends the sum (is not a binary + or -).
  std::size_t termStart(std::size_t k, bool& chainStart) const;
  /// Whether the chain starting at i is an expression a rule may replace (not declared, not a
  /// field of something else).
  bool chainHead(std::size_t i) const;
  /// A name.field chain at i (no calls or indexing).
  std::size_t dottedEnd(std::size_t i) const;

  // ---- text ----
  std::string textOf(std::size_t first, std::size_t end) const;  // the source of tokens [first, end)
  std::string joined(std::size_t first, std::size_t end) const;  // their texts with nothing between
  /// Whether tokens [first, end) lie in one function body.
  bool sameFunction(std::size_t first, std::size_t end) const;
  /// The matrices of the file: receivers of :transpose(), :inverse(), :solve(...), and ctx.J,
  /// ctx.M, ctx.Lambda (as token texts joined).
  const std::set<std::string>& matrixNames() const { return matrices_; }
  /// Whether the name at i is ctx.gains's local alias (`local g = ctx.gains`) in its function.
  bool gainAlias(std::size_t i) const;

 private:
  std::string functionName(std::size_t functionToken, std::size_t& afterName) const;
  void findFunctions();
  void markDeclarations();
  void findMatrixNames();

  std::string src_;
  std::vector<LuaToken> t_;
  std::vector<FunctionRegion> functions_;  // outermost functions, in source order
  std::vector<int> owner_;                 // per token: index of its outermost function, or -1
  std::vector<bool> declaration_;          // per token: a name being declared or assigned to
  std::set<std::string> matrices_;
};

}  // namespace osclab::grader::mutator
