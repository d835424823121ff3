// The mutation rules and mutant generation (see mutants.hpp): each rule a small function over a
// LuaChunk's tokens (lua_chunk.hpp), listed in kRules in report order; a rule proposes edits of
// the source, and generateMutants keeps the distinct texts that compile.
#include "grader/mutator/mutants.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <stdexcept>

extern "C" {
#include <lauxlib.h>
#include <lua.h>
#include <lualib.h>
}

#include "grader/mutator/lua_chunk.hpp"

namespace osclab::grader {

namespace {

using mutator::FunctionRegion;
using mutator::LuaChunk;
using mutator::npos;

/// Replace `length` characters at `offset` of the source by `text`.
struct Edit {
  std::size_t offset, length;
  std::string text;
};

Edit replaceTokens(const LuaChunk& c, std::size_t first, std::size_t end, const std::string& text) {
  return Edit{c.at(first).offset, c.endOffset(end - 1) - c.at(first).offset, text};
}
Edit replaceToken(const LuaChunk& c, std::size_t i, const std::string& text) {
  return Edit{c.at(i).offset, c.at(i).length, text};
}

/// The lines first..last of `text`, white space collapsed to single spaces, trimmed.
std::string lineText(int first, int last, const std::string& text) {
  std::string out;
  int line = 1;
  bool space = false;
  for (char c : text) {
    if (c == '\n') {
      ++line;
      if (line > last) break;
      if (line >= first) space = true;
      continue;
    }
    if (line < first) continue;
    if (std::isspace(static_cast<unsigned char>(c))) {
      space = true;
      continue;
    }
    if (space && !out.empty()) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

int newlines(const std::string& s, std::size_t from, std::size_t to) {
  return static_cast<int>(std::count(s.begin() + static_cast<long>(from), s.begin() + static_cast<long>(to), '\n'));
}

/// The mutants the rules make of one chunk, each with where its first edit starts.
class Mutants {
 public:
  explicit Mutants(const LuaChunk& chunk) : c_(chunk) {}

  /// A mutant of `rule` at `token` (its line; its function unless `function` says which).
  void make(const char* rule, std::size_t token, std::vector<Edit> edits, int function = -1);

  /// Source order, then rule order (each token's rules were tried in rule order already; the
  /// function-level zero returns go where their function starts); distinct texts only, and the
  /// ones that do not compile counted as stillborn.
  MutantSet finish();

 private:
  int lineAt(std::size_t offset) const {
    const std::string& src = c_.source();
    return 1 + newlines(src, 0, std::min(offset, src.size()));
  }

  struct Made {
    std::size_t offset;
    Mutant mutant;
  };
  const LuaChunk& c_;
  std::vector<Made> made_;
};

void Mutants::make(const char* rule, std::size_t token, std::vector<Edit> edits, int function) {
  if (edits.empty()) return;
  const std::string& src = c_.source();
  std::sort(edits.begin(), edits.end(), [](const Edit& a, const Edit& b) { return a.offset > b.offset; });
  Mutant m;
  m.rule = rule;
  m.source = src;
  std::size_t lo = npos, hi = 0;
  long grow = 0;
  for (const Edit& e : edits) {
    m.source.replace(e.offset, e.length, e.text);
    lo = std::min(lo, e.offset);
    hi = std::max(hi, e.offset + e.length);
    grow += static_cast<long>(e.text.size()) - static_cast<long>(e.length);
  }
  if (m.source == src) return;
  m.line = c_.at(token).line;
  // The one-line diff: the changed lines before, and the same lines (as many more or fewer as
  // the edits added or removed) after.
  const int first = lineAt(lo), last = lineAt(hi == lo ? lo : hi - 1);
  const std::size_t hiAfter = static_cast<std::size_t>(static_cast<long>(hi) + grow);
  const int lastAfter = last + newlines(m.source, lo, hiAfter) - newlines(src, lo, hi);
  m.before = lineText(first, last, src);
  m.after = lineText(first, lastAfter, m.source);
  const int f = function >= 0 ? function : c_.owner(token);
  m.function = f >= 0 ? c_.functions()[static_cast<std::size_t>(f)].name : "";
  made_.push_back({lo, std::move(m)});
}

MutantSet Mutants::finish() {
  std::stable_sort(made_.begin(), made_.end(), [](const Made& a, const Made& b) { return a.offset < b.offset; });
  MutantSet out;
  std::set<std::string> seen = {c_.source()};
  for (Made& m : made_) {
    if (!seen.insert(m.mutant.source).second) continue;
    if (!compilesAsLua(m.mutant.source)) {
      ++out.stillborn;
      continue;
    }
    out.mutants.push_back(std::move(m.mutant));
  }
  return out;
}

// ---- the rules (mutants.hpp lists what each does) ----------------------------------------------

void sign(const LuaChunk& c, std::size_t i, Mutants& out) {
  if (c.binaryAdditive(i)) out.make("sign", i, {replaceToken(c, i, c.is(i, "+") ? "-" : "+")});
  else if (c.unaryMinus(i)) out.make("sign", i, {Edit{c.at(i).offset, c.at(i + 1).offset - c.at(i).offset, ""}});
}

void swap(const LuaChunk& c, std::size_t i, Mutants& out) {
  if (!(c.binaryAdditive(i) && c.is(i, "-"))) return;
  bool chainStart = false;
  const std::size_t a = c.termStart(i, chainStart), b = c.termEnd(i + 1);
  if (a == npos || b == npos || a >= i || !c.sameFunction(a, b)) return;
  if (a > 0 && c.binaryAdditive(a - 1) && c.is(a - 1, "-")) return;  // c - a - b -> c - b - a: the same sum
  const std::string left = c.textOf(a, i), right = c.textOf(i + 1, b);
  out.make("swap", i, {replaceTokens(c, a, b, right + " - " + left)});
}

void dropTerm(const LuaChunk& c, std::size_t i, Mutants& out) {
  if (!c.binaryAdditive(i)) return;
  const std::size_t b = c.termEnd(i + 1);
  if (b != npos && c.sameFunction(i, b))  // `+ term` removed, with the space before it
    out.make("drop_term", i, {Edit{c.endOffset(i - 1), c.endOffset(b - 1) - c.endOffset(i - 1), ""}});
  bool chainStart = false;
  const std::size_t a = c.termStart(i, chainStart);
  if (a == npos || a >= i || !chainStart || !c.sameFunction(a, i)) return;
  // The first term removed: `a + b` -> `b`, `a - b` -> `-b`.
  if (c.is(i, "+")) out.make("drop_term", a, {Edit{c.at(a).offset, c.at(i + 1).offset - c.at(a).offset, ""}});
  else out.make("drop_term", a, {Edit{c.at(a).offset, c.at(i).offset - c.at(a).offset, ""}});
}

/// The inertia matrices, symmetric by physics (M, Lambda): a transpose added to one computes
/// the same thing, an equivalent mutant every lab would have to declare, so none is made.
bool symmetric(const std::string& name) {
  return name == "ctx.M" || name == "ctx.Lambda" || name == "Mq" || name == "Mhat" || name == "Lambda";
}

void transpose(const LuaChunk& c, std::size_t i, Mutants& out) {
  // Removed: X:transpose() -> X
  if (c.is(i, ":") && c.at(i + 1).text == "transpose" && c.is(i + 2, "(") && c.is(i + 3, ")")) {
    out.make("transpose", i, {Edit{c.at(i).offset, c.endOffset(i + 3) - c.at(i).offset, ""}});
    return;
  }
  if (!c.chainHead(i)) return;
  const std::set<std::string>& names = c.matrixNames();
  // Added to the longest dotted prefix that names a matrix, not extended by a call or index.
  for (std::size_t end = c.dottedEnd(i); end > i; end -= 2) {
    if (!names.count(c.joined(i, end))) continue;
    if (c.is(end, "(") || c.is(end, "[") || c.is(end, "{") || c.at(end).kind == LuaToken::String || c.is(end, "="))
      return;
    if (c.is(end, ":") && c.at(end + 1).text == "transpose") return;
    if (c.is(end, ".")) return;  // a field of it
    if (symmetric(c.joined(i, end))) return;
    out.make("transpose", i, {Edit{c.endOffset(end - 1), 0, ":transpose()"}});
    return;
  }
}

void inverse(const LuaChunk& c, std::size_t i, Mutants& out) {
  if (!c.is(i, ":") || !c.is(i + 2, "(") || !c.is(i + 3, ")")) return;
  const std::string m = c.at(i + 1).text;
  if (m == "inverse") out.make("inverse", i, {replaceToken(c, i + 1, "transpose")});
  if (m == "transpose") out.make("inverse", i, {replaceToken(c, i + 1, "inverse")});
}

/// The postfix chain that ends just before the '*' at i, in i's function, or npos.
std::size_t chainBefore(const LuaChunk& c, std::size_t i) {
  for (std::size_t s = i; s-- > 0;) {
    if (c.owner(s) != c.owner(i)) break;
    if ((c.isName(s) || c.is(s, "(")) && c.chainEnd(s) == i && !(s > 0 && (c.is(s - 1, ".") || c.is(s - 1, ":"))))
      return s;
    if (c.is(s, "=") || c.is(s, ",") || c.is(s, "return") || c.is(s, "+") || c.is(s, "-") || c.is(s, "*") ||
        c.is(s, "/"))
      break;
  }
  return npos;
}

void cmul(const LuaChunk& c, std::size_t i, Mutants& out) {
  // a:cmul(b) -> a * (b)
  if (c.is(i, ":") && c.at(i + 1).text == "cmul" && c.is(i + 2, "(")) {
    out.make("cmul", i, {Edit{c.at(i).offset, c.at(i + 2).offset + 1 - c.at(i).offset, " * ("}});
    return;
  }
  // a * b -> a:cmul(b), for a postfix chain a and a factor b
  if (!c.is(i, "*") || i == 0) return;
  const std::size_t a = chainBefore(c, i);
  const std::size_t b = c.factorEnd(i + 1);
  if (a == npos || b == npos || !c.sameFunction(a, b)) return;
  if (a > 0 && (c.is(a - 1, "*") || c.is(a - 1, "/") || c.is(a - 1, "^") || c.is(a - 1, "#") || c.unaryMinus(a - 1)))
    return;
  // Only on a vector or matrix: a number has no :cmul (the mutant would only raise an error).
  const std::string left = c.joined(a, i);
  if (left.rfind("ctx.", 0) != 0 && !c.matrixNames().count(left)) return;
  out.make("cmul", i,
           {Edit{c.endOffset(i - 1), c.at(i + 1).offset - c.endOffset(i - 1), ":cmul("}, Edit{c.endOffset(b - 1), 0, ")"}});
}

/// M-like (0) or Lambda-like (1) expression at i, with its token span; -1 if neither.
int inertiaKind(const LuaChunk& c, std::size_t i, std::size_t& end) {
  if (!c.chainHead(i)) return -1;
  if (c.at(i).text == "ctx" && c.is(i + 1, ".") && c.isName(i + 2) && !c.is(i + 3, ".") && !c.is(i + 3, "(")) {
    end = i + 3;
    if (c.at(i + 2).text == "M") return 0;
    if (c.at(i + 2).text == "Lambda") return 1;
    return -1;
  }
  end = i + 1;
  if (c.is(i + 1, ".") || c.is(i + 1, "(")) return -1;
  const std::string& n = c.at(i).text;
  if (n == "Mq" || n == "Mhat") return 0;
  if (n == "Lambda") return 1;
  return -1;
}

void inertia(const LuaChunk& c, std::size_t i, Mutants& out) {
  std::size_t end = 0;
  const int kind = inertiaKind(c, i, end);
  if (kind < 0) return;
  // Replaced by the first expression of the other kind in the same function.
  const FunctionRegion& f = c.functions()[static_cast<std::size_t>(c.owner(i))];
  for (std::size_t k = f.bodyFirst; k < f.bodyEnd; ++k) {
    std::size_t e = 0;
    if (inertiaKind(c, k, e) == 1 - kind) {
      out.make("inertia", i, {replaceTokens(c, i, end, c.textOf(k, e))});
      return;
    }
  }
}

void index(const LuaChunk& c, std::size_t i, Mutants& out) {
  if (!c.is(i, "[") || c.at(i + 1).kind != LuaToken::Number || !c.is(i + 2, "]") || i == 0 || !c.endsExpression(i - 1))
    return;
  char* endp = nullptr;
  const long k = std::strtol(c.at(i + 1).text.c_str(), &endp, 10);
  if (*endp != '\0' || k < 1) return;
  const long to = k == 1 ? 2 : k - 1;
  out.make("index", i + 1, {replaceToken(c, i + 1, std::to_string(to))});
}

void sinCos(const LuaChunk& c, std::size_t i, Mutants& out) {
  if (!c.isName(i) || !(i > 0 && c.is(i - 1, "."))) return;
  if (c.at(i).text == "sin") out.make("sin_cos", i, {replaceToken(c, i, "cos")});
  if (c.at(i).text == "cos") out.make("sin_cos", i, {replaceToken(c, i, "sin")});
}

void constant(const LuaChunk& c, std::size_t i, Mutants& out) {
  if (c.at(i).kind != LuaToken::Number) return;
  if (i > 0 && c.is(i - 1, "[") && c.is(i + 1, "]")) return;  // an index: the index rule's
  const double v = std::strtod(c.at(i).text.c_str(), nullptr);
  if (v == 0 || !std::isfinite(v)) return;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.15g", v * 1.1);
  std::string text = buf;
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";  // stays a float, as 1.1 x would
  out.make("constant", i, {replaceToken(c, i, text)});
}

void gainOne(const LuaChunk& c, std::size_t i, Mutants& out) {
  if (!c.chainHead(i)) return;
  std::size_t g;  // the gain's name token
  if (c.at(i).text == "ctx" && c.is(i + 1, ".") && c.at(i + 2).text == "gains" && c.is(i + 3, ".") && c.isName(i + 4))
    g = i + 4;
  else if (c.gainAlias(i) && c.is(i + 1, ".") && c.isName(i + 2))
    g = i + 2;
  else
    return;
  if (c.is(g + 1, ".") || c.is(g + 1, "[") || c.is(g + 1, "(") || c.is(g + 1, "=")) return;
  if (c.is(g + 1, ":") && c.at(g + 2).text == "cmul" && c.is(g + 3, "(")) {  // kp:cmul(e) -> (e)
    const std::size_t close = c.matchForward(g + 3);
    if (close == npos) return;
    out.make("gain_one", i, {replaceTokens(c, i, close + 1, "(" + c.textOf(g + 4, close) + ")")});
    return;
  }
  if (c.is(g + 1, ":")) return;
  out.make("gain_one", i, {replaceTokens(c, i, g + 1, "1")});
}

void compare(const LuaChunk& c, std::size_t i, Mutants& out) {
  static const std::map<std::string, std::string> swapTo = {{"<", "<="}, {"<=", "<"}, {">", ">="}, {">=", ">"}};
  if (c.at(i).kind != LuaToken::Symbol) return;
  const auto it = swapTo.find(c.at(i).text);
  if (it != swapTo.end()) out.make("compare", i, {replaceToken(c, i, it->second)});
}

/// Once per chunk, not per token: every function whose first parameter is ctx.
void zeroReturn(const LuaChunk& c, Mutants& out) {
  for (std::size_t k = 0; k < c.functions().size(); ++k) {
    const FunctionRegion& f = c.functions()[k];
    if (f.parameters.empty() || f.parameters[0] != "ctx" || f.bodyFirst >= f.bodyEnd) continue;
    out.make("zero_return", f.bodyFirst - 1, {Edit{f.bodyOffset, 0, " do return ctx.q * 0 end"}}, static_cast<int>(k));
  }
}

/// A rule: its name, and what it does at each token inside a function or once for the chunk.
struct Rule {
  const char* name;
  void (*atToken)(const LuaChunk&, std::size_t, Mutants&);
  void (*onChunk)(const LuaChunk&, Mutants&);
};

// In report order (mutationRules()).
const Rule kRules[] = {
    {"sign", sign, nullptr},         {"swap", swap, nullptr},           {"drop_term", dropTerm, nullptr},
    {"transpose", transpose, nullptr}, {"inverse", inverse, nullptr},   {"cmul", cmul, nullptr},
    {"inertia", inertia, nullptr},   {"index", index, nullptr},         {"sin_cos", sinCos, nullptr},
    {"constant", constant, nullptr}, {"gain_one", gainOne, nullptr},    {"compare", compare, nullptr},
    {"zero_return", nullptr, zeroReturn},
};

/// The rules named in `names` (all when empty), in kRules's order.
std::vector<const Rule*> chosenRules(const std::vector<std::string>& names) {
  std::vector<const Rule*> out;
  for (const Rule& r : kRules)
    if (names.empty() || std::find(names.begin(), names.end(), r.name) != names.end()) out.push_back(&r);
  return out;
}

}  // namespace

const std::vector<std::string>& mutationRules() {
  static const std::vector<std::string> rules = [] {
    std::vector<std::string> names;
    for (const Rule& r : kRules) names.push_back(r.name);
    return names;
  }();
  return rules;
}

bool compilesAsLua(const std::string& source, std::string* error) {
  lua_State* L = luaL_newstate();
  if (!L) throw std::runtime_error("cannot create a Lua state");
  const bool ok = luaL_loadbufferx(L, source.data(), source.size(), "=mutant", "t") == LUA_OK;
  if (!ok && error) *error = lua_tostring(L, -1);
  lua_close(L);
  return ok;
}

MutantSet generateMutants(const std::string& source, const std::vector<std::string>& rules) {
  for (const std::string& r : rules)
    if (std::find(mutationRules().begin(), mutationRules().end(), r) == mutationRules().end())
      throw std::runtime_error("unknown mutation rule '" + r + "'");
  std::string error;
  if (!compilesAsLua(source, &error)) throw std::runtime_error("the solution does not compile: " + error);
  const LuaChunk chunk(source);
  Mutants made(chunk);
  const std::vector<const Rule*> chosen = chosenRules(rules);
  // Every token of a function body through the token rules, in rule order; then the chunk's.
  for (std::size_t i = 0; i + 1 < chunk.size(); ++i) {
    if (chunk.owner(i) < 0) continue;
    for (const Rule* r : chosen)
      if (r->atToken) r->atToken(chunk, i, made);
  }
  for (const Rule* r : chosen)
    if (r->onChunk) r->onChunk(chunk, made);
  return made.finish();
}

}  // namespace osclab::grader
