// Mutant generation (see mutants.hpp): a Lua tokenizer and the rules over its tokens.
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

namespace osclab::grader {

namespace {

const std::set<std::string> kKeywords = {"and",   "break", "do",  "else", "elseif", "end",    "false", "for",
                                         "function", "goto", "if", "in",   "local",  "nil",    "not",   "or",
                                         "repeat", "return", "then", "true", "until", "while"};

[[noreturn]] void lexError(int line, const std::string& what) {
  throw std::runtime_error("line " + std::to_string(line) + ": " + what);
}

/// The level of a long bracket opening at s[i] ('[' '='* '['), or -1.
int longBracketLevel(const std::string& s, std::size_t i) {
  if (i >= s.size() || s[i] != '[') return -1;
  std::size_t j = i + 1;
  while (j < s.size() && s[j] == '=') ++j;
  return j < s.size() && s[j] == '[' ? static_cast<int>(j - i - 1) : -1;
}

/// The end (one past) of a long bracket of `level` opened at s[i]; counts lines.
std::size_t skipLongBracket(const std::string& s, std::size_t i, int level, int& line) {
  const std::string close = "]" + std::string(static_cast<std::size_t>(level), '=') + "]";
  const int start = line;
  for (std::size_t j = i + static_cast<std::size_t>(level) + 2; j < s.size(); ++j) {
    if (s.compare(j, close.size(), close) == 0) return j + close.size();
    if (s[j] == '\n') ++line;
  }
  lexError(start, "unfinished long string or comment");
}

}  // namespace

std::vector<LuaToken> tokenizeLua(const std::string& s) {
  std::vector<LuaToken> out;
  int line = 1;
  std::size_t i = 0;
  // Longest first, so that "..." is not read as ".." then ".".
  static const std::vector<std::string> symbols = {"...", "..", "==", "~=", "<=", ">=", "<<", ">>", "//", "::"};
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') { ++line; ++i; continue; }
    if (std::isspace(static_cast<unsigned char>(c))) { ++i; continue; }
    if (s.compare(i, 2, "--") == 0) {
      const int level = longBracketLevel(s, i + 2);
      if (level >= 0) {
        i = skipLongBracket(s, i + 2, level, line);
      } else {
        while (i < s.size() && s[i] != '\n') ++i;
      }
      continue;
    }
    LuaToken t;
    t.offset = i;
    t.line = line;
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) ++j;
      t.text = s.substr(i, j - i);
      t.kind = kKeywords.count(t.text) ? LuaToken::Keyword : LuaToken::Name;
      i = j;
    } else if (std::isdigit(static_cast<unsigned char>(c)) ||
               (c == '.' && i + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[i + 1])))) {
      std::size_t j = i;
      const bool hex = s.compare(i, 2, "0x") == 0 || s.compare(i, 2, "0X") == 0;
      while (j < s.size()) {
        const char d = s[j];
        const bool exponent = hex ? (d == 'p' || d == 'P') : (d == 'e' || d == 'E');
        if (exponent && j + 1 < s.size() && (s[j + 1] == '+' || s[j + 1] == '-')) { j += 2; continue; }
        if (std::isalnum(static_cast<unsigned char>(d)) || d == '.') { ++j; continue; }
        break;
      }
      t.kind = LuaToken::Number;
      t.text = s.substr(i, j - i);
      i = j;
    } else if (c == '"' || c == '\'') {
      std::size_t j = i + 1;
      while (j < s.size() && s[j] != c) {
        if (s[j] == '\n') lexError(line, "unfinished string");
        if (s[j] == '\\' && j + 1 < s.size()) {
          if (s[j + 1] == '\n') ++line;
          ++j;
        }
        ++j;
      }
      if (j >= s.size()) lexError(line, "unfinished string");
      t.kind = LuaToken::String;
      t.text = s.substr(i, j + 1 - i);
      i = j + 1;
    } else if (longBracketLevel(s, i) >= 0) {
      const std::size_t j = skipLongBracket(s, i, longBracketLevel(s, i), line);
      t.kind = LuaToken::String;
      t.text = s.substr(i, j - i);
      i = j;
    } else {
      t.kind = LuaToken::Symbol;
      t.text = std::string(1, c);
      for (const std::string& sym : symbols)
        if (s.compare(i, sym.size(), sym) == 0) { t.text = sym; break; }
      i += t.text.size();
    }
    t.length = i - t.offset;
    out.push_back(std::move(t));
  }
  LuaToken end;
  end.kind = LuaToken::End;
  end.offset = s.size();
  end.line = line;
  out.push_back(end);
  return out;
}

const std::vector<std::string>& mutationRules() {
  static const std::vector<std::string> rules = {"sign",  "swap",    "drop_term", "transpose", "inverse",
                                                 "cmul",  "inertia", "index",     "sin_cos",   "constant",
                                                 "gain_one", "compare", "zero_return"};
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

namespace {

constexpr std::size_t npos = static_cast<std::size_t>(-1);

struct Edit {
  std::size_t offset, length;
  std::string text;
};

/// A function's body in tokens: (first, last) token indices, the `end` excluded.
struct FunctionRegion {
  std::string name;
  std::size_t bodyFirst = 0, bodyEnd = 0;   // tokens [bodyFirst, bodyEnd)
  std::size_t bodyOffset = 0;              // just after the parameter list's ')'
  std::vector<std::string> parameters;
  bool outermost = false;
};

class Mutator {
 public:
  explicit Mutator(const std::string& source) : src_(source), t_(tokenizeLua(source)) {
    findFunctions();
    markDeclarations();
  }

  MutantSet run(const std::vector<std::string>& rules) {
    auto wanted = [&](const char* r) { return rules.empty() || std::find(rules.begin(), rules.end(), r) != rules.end(); };
    for (std::size_t i = 0; i + 1 < t_.size(); ++i) {
      if (owner(i) < 0) continue;
      if (wanted("sign")) sign(i);
      if (wanted("swap")) swap(i);
      if (wanted("drop_term")) dropTerm(i);
      if (wanted("transpose")) transpose(i);
      if (wanted("inverse")) inverse(i);
      if (wanted("cmul")) cmul(i);
      if (wanted("inertia")) inertia(i);
      if (wanted("index")) index(i);
      if (wanted("sin_cos")) sinCos(i);
      if (wanted("constant")) constant(i);
      if (wanted("gain_one")) gainOne(i);
      if (wanted("compare")) compare(i);
    }
    if (wanted("zero_return")) zeroReturn();
    // Source order, then rule order (each token's rules were tried in rule order already; the
    // function-level zero returns go where their function starts).
    std::stable_sort(made_.begin(), made_.end(), [](const Made& a, const Made& b) { return a.offset < b.offset; });
    MutantSet out;
    std::set<std::string> seen = {src_};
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

 private:
  struct Made {
    std::size_t offset;
    Mutant mutant;
  };

  const std::string& src_;
  std::vector<LuaToken> t_;
  std::vector<FunctionRegion> functions_;
  std::vector<int> owner_;          // per token: index of its outermost function, or -1
  std::vector<bool> declaration_;   // per token: a name being declared or assigned to
  std::vector<Made> made_;

  const LuaToken& at(std::size_t i) const { return t_[std::min(i, t_.size() - 1)]; }
  bool is(std::size_t i, const char* text) const {
    return i < t_.size() && (at(i).kind == LuaToken::Symbol || at(i).kind == LuaToken::Keyword) && at(i).text == text;
  }
  bool isName(std::size_t i) const { return i < t_.size() && at(i).kind == LuaToken::Name; }
  int owner(std::size_t i) const { return i < owner_.size() ? owner_[i] : -1; }
  std::size_t endOffset(std::size_t last) const { return at(last).offset + at(last).length; }

  // ---- structure -------------------------------------------------------------------------------

  /// The matching bracket of an opening one at i, or npos.
  std::size_t matchForward(std::size_t i) const {
    const std::string open = at(i).text, close = open == "(" ? ")" : open == "[" ? "]" : "}";
    int depth = 0;
    for (std::size_t j = i; j < t_.size(); ++j) {
      if (at(j).kind != LuaToken::Symbol) continue;
      if (at(j).text == open) ++depth;
      if (at(j).text == close && --depth == 0) return j;
    }
    return npos;
  }
  std::size_t matchBackward(std::size_t i) const {
    const std::string close = at(i).text, open = close == ")" ? "(" : close == "]" ? "[" : "{";
    int depth = 0;
    for (std::size_t j = i + 1; j-- > 0;) {
      if (at(j).kind != LuaToken::Symbol) continue;
      if (at(j).text == close) ++depth;
      if (at(j).text == open && --depth == 0) return j;
    }
    return npos;
  }

  /// Whether token i can end an expression (so a '-' after it is binary).
  bool endsExpression(std::size_t i) const {
    const LuaToken& t = at(i);
    if (t.kind == LuaToken::Name || t.kind == LuaToken::Number || t.kind == LuaToken::String) return true;
    if (t.kind == LuaToken::Keyword) return t.text == "nil" || t.text == "true" || t.text == "false" || t.text == "end";
    return t.text == ")" || t.text == "]" || t.text == "}" || t.text == "...";
  }
  bool binaryAdditive(std::size_t i) const { return (is(i, "+") || is(i, "-")) && i > 0 && endsExpression(i - 1); }
  bool unaryMinus(std::size_t i) const { return is(i, "-") && (i == 0 || !endsExpression(i - 1)); }

  /// A postfix chain from i: Name or ( ... ), then .Name, [ ... ], :Name(args), (args). One past its end.
  std::size_t chainEnd(std::size_t i) const {
    std::size_t j;
    if (isName(i)) {
      j = i + 1;
    } else if (is(i, "(")) {
      const std::size_t m = matchForward(i);
      if (m == npos) return npos;
      j = m + 1;
    } else {
      return npos;
    }
    for (;;) {
      if (is(j, ".") && isName(j + 1)) {
        j += 2;
      } else if (is(j, "[") || is(j, "(") || is(j, "{")) {
        const std::size_t m = matchForward(j);
        if (m == npos) return npos;
        j = m + 1;
      } else if (is(j, ":") && isName(j + 1)) {
        j += 2;
        if (at(j).kind == LuaToken::String) { ++j; continue; }
        if (!is(j, "(") && !is(j, "{")) return npos;
      } else if (at(j).kind == LuaToken::String && j > i) {
        ++j;
      } else {
        return j;
      }
    }
  }

  /// A simple expression (literal, table, chain) from i: one past its end, or npos.
  std::size_t primaryEnd(std::size_t i) const {
    const LuaToken& t = at(i);
    if (t.kind == LuaToken::Number || t.kind == LuaToken::String) return i + 1;
    if (t.kind == LuaToken::Keyword && (t.text == "nil" || t.text == "true" || t.text == "false")) return i + 1;
    if (is(i, "...")) return i + 1;
    if (is(i, "{")) {
      const std::size_t m = matchForward(i);
      return m == npos ? npos : m + 1;
    }
    return chainEnd(i);
  }

  /// A factor: unary operators, a primary, and a power (right-associative). One past its end.
  std::size_t factorEnd(std::size_t i) const {
    while (is(i, "-") || is(i, "not") || is(i, "#") || is(i, "~")) ++i;
    std::size_t j = primaryEnd(i);
    if (j == npos) return npos;
    if (is(j, "^")) return factorEnd(j + 1);
    return j;
  }

  /// A term of a sum: factors joined by * / // %. One past its end.
  std::size_t termEnd(std::size_t i) const {
    std::size_t j = factorEnd(i);
    while (j != npos && (is(j, "*") || is(j, "/") || is(j, "//") || is(j, "%"))) j = factorEnd(j + 1);
    return j;
  }

  /// The first token of the term left of the binary operator at k; `chainStart` says whether the
  /// token before it ends the sum (not a binary + or -).
  std::size_t termStart(std::size_t k, bool& chainStart) const {
    std::size_t j = k;
    while (j > 0) {
      const std::size_t p = j - 1;
      const LuaToken& t = at(p);
      if (is(p, ")") || is(p, "]") || is(p, "}")) {
        const std::size_t m = matchBackward(p);
        if (m == npos) return npos;
        j = m;
        continue;
      }
      const bool inTerm = t.kind == LuaToken::Name || t.kind == LuaToken::Number || t.kind == LuaToken::String ||
                          is(p, ".") || is(p, ":") || is(p, "*") || is(p, "/") || is(p, "//") || is(p, "%") ||
                          is(p, "^") || is(p, "#") || unaryMinus(p) ||
                          (t.kind == LuaToken::Keyword && (t.text == "nil" || t.text == "true" || t.text == "false"));
      if (!inTerm) break;
      // Two operands side by side (`x = a  b = c`): a statement boundary.
      if (endsExpression(p) && j < k && !is(j, ".") && !is(j, ":") && !is(j, "(") && !is(j, "[") && !is(j, "{") &&
          at(j).kind != LuaToken::String && (isName(j) || at(j).kind == LuaToken::Number))
        break;
      j = p;
    }
    chainStart = !(j > 0 && binaryAdditive(j - 1));
    return j;
  }

  void findFunctions() {
    owner_.assign(t_.size(), -1);
    struct Open {
      bool function;
      FunctionRegion region;
    };
    std::vector<Open> stack;
    for (std::size_t i = 0; i < t_.size(); ++i) {
      const LuaToken& t = t_[i];
      if (t.kind != LuaToken::Keyword) continue;
      if (t.text == "function") {
        FunctionRegion f;
        std::size_t j = i + 1;
        if (isName(j)) {  // function a.b.c(...) / function a:b(...) / local function a(...)
          f.name = at(j).text;
          ++j;
          while ((is(j, ".") || is(j, ":")) && isName(j + 1)) {
            f.name = at(j + 1).text;
            j += 2;
          }
          if (i > 0 && is(i - 1, "local")) f.name += " (local)";
        } else if (i >= 2 && is(i - 1, "=") && isName(i - 2)) {  // name = function(...)
          f.name = at(i - 2).text;
          if (i >= 3 && is(i - 3, "local")) f.name += " (local)";
        } else {
          f.name = "(anonymous)";
        }
        if (!is(j, "(")) continue;  // not Lua: the compile check refuses the chunk anyway
        const std::size_t close = matchForward(j);
        if (close == npos) continue;
        for (std::size_t k = j + 1; k < close; ++k)
          if (isName(k)) f.parameters.push_back(at(k).text);
        f.bodyFirst = close + 1;
        f.bodyOffset = endOffset(close);
        f.outermost = std::none_of(stack.begin(), stack.end(), [](const Open& o) { return o.function; });
        stack.push_back({true, f});
        i = close;
      } else if (t.text == "if" || t.text == "do" || t.text == "repeat") {
        stack.push_back({false, {}});
      } else if ((t.text == "end" || t.text == "until") && !stack.empty()) {
        Open o = stack.back();
        stack.pop_back();
        if (o.function && o.region.outermost) {
          o.region.bodyEnd = i;
          functions_.push_back(o.region);
          for (std::size_t k = o.region.bodyFirst; k < i; ++k) owner_[k] = static_cast<int>(functions_.size() - 1);
        }
      }
    }
  }

  /// Names being declared (local lists, parameters, for variables) or assigned to (`x =`):
  /// rules that replace an expression leave them alone.
  void markDeclarations() {
    declaration_.assign(t_.size(), false);
    for (std::size_t i = 0; i < t_.size(); ++i) {
      if (is(i, "local") || is(i, "for")) {
        std::size_t j = i + 1;
        if (is(j, "function")) continue;
        while (isName(j)) {
          declaration_[j] = true;
          if (is(j + 1, "<")) j += 3;  // <const>, <close>
          if (!is(j + 1, ",")) break;
          j += 2;
        }
      }
      if (is(i, "=") && i > 0 && isName(i - 1)) {
        // `x =`, `a.b =`: the whole target chain's start is declared; enough to mark its last name.
        declaration_[i - 1] = true;
      }
    }
  }

  // ---- making a mutant -------------------------------------------------------------------------

  std::string lineText(int first, int last, const std::string& text) const {
    // The lines first..last of `text`, white space collapsed to single spaces, trimmed.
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

  int lineAt(std::size_t offset) const {
    return 1 + static_cast<int>(std::count(src_.begin(), src_.begin() + static_cast<long>(std::min(offset, src_.size())), '\n'));
  }

  void make(const char* rule, std::size_t token, std::vector<Edit> edits, int function = -1) {
    if (edits.empty()) return;
    std::sort(edits.begin(), edits.end(), [](const Edit& a, const Edit& b) { return a.offset > b.offset; });
    Mutant m;
    m.rule = rule;
    m.source = src_;
    std::size_t lo = npos, hi = 0;
    long grow = 0;
    for (const Edit& e : edits) {
      m.source.replace(e.offset, e.length, e.text);
      lo = std::min(lo, e.offset);
      hi = std::max(hi, e.offset + e.length);
      grow += static_cast<long>(e.text.size()) - static_cast<long>(e.length);
    }
    if (m.source == src_) return;
    m.line = at(token).line;
    const int first = lineAt(lo), last = lineAt(hi == lo ? lo : hi - 1);
    auto newlines = [](const std::string& s, std::size_t from, std::size_t to) {
      return static_cast<int>(std::count(s.begin() + static_cast<long>(from), s.begin() + static_cast<long>(to), '\n'));
    };
    const std::size_t hiAfter = static_cast<std::size_t>(static_cast<long>(hi) + grow);
    const int lastAfter = last + newlines(m.source, lo, hiAfter) - newlines(src_, lo, hi);
    m.before = lineText(first, last, src_);
    m.after = lineText(first, lastAfter, m.source);
    const int f = function >= 0 ? function : owner(token);
    m.function = f >= 0 ? functions_[static_cast<std::size_t>(f)].name : "";
    made_.push_back({lo, std::move(m)});
  }

  Edit replaceTokens(std::size_t first, std::size_t end, const std::string& text) const {
    return Edit{at(first).offset, endOffset(end - 1) - at(first).offset, text};
  }
  Edit replaceToken(std::size_t i, const std::string& text) const { return Edit{at(i).offset, at(i).length, text}; }
  std::string textOf(std::size_t first, std::size_t end) const {
    return src_.substr(at(first).offset, endOffset(end - 1) - at(first).offset);
  }
  /// Whether tokens [first, end) lie in one function body.
  bool sameFunction(std::size_t first, std::size_t end) const {
    if (first == npos || end == npos || end <= first) return false;
    for (std::size_t k = first; k < end; ++k)
      if (owner(k) != owner(first)) return false;
    return owner(first) >= 0;
  }

  // ---- the rules -------------------------------------------------------------------------------

  void sign(std::size_t i) {
    if (binaryAdditive(i)) make("sign", i, {replaceToken(i, is(i, "+") ? "-" : "+")});
    else if (unaryMinus(i)) make("sign", i, {Edit{at(i).offset, at(i + 1).offset - at(i).offset, ""}});
  }

  void swap(std::size_t i) {
    if (!(binaryAdditive(i) && is(i, "-"))) return;
    bool chainStart = false;
    const std::size_t a = termStart(i, chainStart), b = termEnd(i + 1);
    if (a == npos || b == npos || a >= i || !sameFunction(a, b)) return;
    if (a > 0 && binaryAdditive(a - 1) && is(a - 1, "-")) return;  // c - a - b -> c - b - a: the same sum
    const std::string left = textOf(a, i), right = textOf(i + 1, b);
    make("swap", i, {replaceTokens(a, b, right + " - " + left)});
  }

  void dropTerm(std::size_t i) {
    if (!binaryAdditive(i)) return;
    const std::size_t b = termEnd(i + 1);
    if (b != npos && sameFunction(i, b))  // `+ term` removed, with the space before it
      make("drop_term", i, {Edit{endOffset(i - 1), endOffset(b - 1) - endOffset(i - 1), ""}});
    bool chainStart = false;
    const std::size_t a = termStart(i, chainStart);
    if (a == npos || a >= i || !chainStart || !sameFunction(a, i)) return;
    // The first term removed: `a + b` -> `b`, `a - b` -> `-b`.
    if (is(i, "+")) make("drop_term", a, {Edit{at(a).offset, at(i + 1).offset - at(a).offset, ""}});
    else make("drop_term", a, {Edit{at(a).offset, at(i).offset - at(a).offset, ""}});
  }

  /// Whether the chain starting at i is an expression a rule may replace (not declared, not a
  /// field of something else).
  bool chainHead(std::size_t i) const {
    return isName(i) && !(i > 0 && (is(i - 1, ".") || is(i - 1, ":") || is(i - 1, "goto") || is(i - 1, "::"))) &&
           !declaration_[i];
  }

  /// The matrices of the file: receivers of :transpose(), :inverse(), :solve(...), and ctx.J,
  /// ctx.M, ctx.Lambda (as token texts joined).
  std::set<std::string> matrixNames() {
    if (!matrices_.empty()) return matrices_;
    matrices_ = {"ctx.J", "ctx.M", "ctx.Lambda"};
    for (std::size_t i = 0; i + 2 < t_.size(); ++i) {
      if (!is(i, ":") || !isName(i + 1)) continue;
      const std::string m = at(i + 1).text;
      if (m != "transpose" && m != "inverse" && m != "solve") continue;
      // The receiver: a plain name or a name.field chain right before the ':'.
      std::size_t s = i;
      while (s >= 1 && isName(s - 1)) {
        s -= 1;
        if (s >= 1 && is(s - 1, ".")) { s -= 1; continue; }
        break;
      }
      if (s < i && isName(s)) matrices_.insert(joined(s, i));
    }
    return matrices_;
  }
  std::set<std::string> matrices_;
  std::string joined(std::size_t first, std::size_t end) const {
    std::string s;
    for (std::size_t k = first; k < end; ++k) s += at(k).text;
    return s;
  }

  /// A name.field chain at i (no calls or indexing): one past its end.
  std::size_t dottedEnd(std::size_t i) const {
    std::size_t j = i + 1;
    while (is(j, ".") && isName(j + 1)) j += 2;
    return j;
  }

  /// The inertia matrices, symmetric by physics (M, Lambda): a transpose added to one computes
  /// the same thing, an equivalent mutant every lab would have to declare, so none is made.
  static bool symmetric(const std::string& name) {
    return name == "ctx.M" || name == "ctx.Lambda" || name == "Mq" || name == "Mhat" || name == "Lambda";
  }

  void transpose(std::size_t i) {
    // Removed: X:transpose() -> X
    if (is(i, ":") && at(i + 1).text == "transpose" && is(i + 2, "(") && is(i + 3, ")")) {
      make("transpose", i, {Edit{at(i).offset, endOffset(i + 3) - at(i).offset, ""}});
      return;
    }
    if (!chainHead(i)) return;
    const std::set<std::string> names = matrixNames();
    // The longest dotted prefix that names a matrix, not extended by a call or index.
    for (std::size_t end = dottedEnd(i); end > i; end -= 2) {
      if (!names.count(joined(i, end))) continue;
      if (is(end, "(") || is(end, "[") || is(end, "{") || at(end).kind == LuaToken::String || is(end, "=")) return;
      if (is(end, ":") && at(end + 1).text == "transpose") return;
      if (is(end, ".")) return;  // a field of it
      if (symmetric(joined(i, end))) return;
      make("transpose", i, {Edit{endOffset(end - 1), 0, ":transpose()"}});
      return;
    }
  }

  void inverse(std::size_t i) {
    if (!is(i, ":") || !is(i + 2, "(") || !is(i + 3, ")")) return;
    const std::string m = at(i + 1).text;
    if (m == "inverse") make("inverse", i, {replaceToken(i + 1, "transpose")});
    if (m == "transpose") make("inverse", i, {replaceToken(i + 1, "inverse")});
  }

  void cmul(std::size_t i) {
    // a:cmul(b) -> a * (b)
    if (is(i, ":") && at(i + 1).text == "cmul" && is(i + 2, "(")) {
      make("cmul", i, {Edit{at(i).offset, at(i + 2).offset + 1 - at(i).offset, " * ("}});
      return;
    }
    // a * b -> a:cmul(b), for a postfix chain a and a factor b
    if (!is(i, "*") || i == 0) return;
    std::size_t a = npos;
    for (std::size_t s = i; s-- > 0;) {  // the chain that ends just before '*'
      if (owner(s) != owner(i)) break;
      if ((isName(s) || is(s, "(")) && chainEnd(s) == i && !(s > 0 && (is(s - 1, ".") || is(s - 1, ":")))) {
        a = s;
        break;
      }
      if (is(s, "=") || is(s, ",") || is(s, "return") || is(s, "+") || is(s, "-") || is(s, "*") || is(s, "/")) break;
    }
    const std::size_t b = factorEnd(i + 1);
    if (a == npos || b == npos || !sameFunction(a, b)) return;
    if (a > 0 && (is(a - 1, "*") || is(a - 1, "/") || is(a - 1, "^") || is(a - 1, "#") || unaryMinus(a - 1))) return;
    // Only on a vector or matrix: a number has no :cmul (the mutant would only raise an error).
    const std::string left = joined(a, i);
    if (left.rfind("ctx.", 0) != 0 && !matrixNames().count(left)) return;
    make("cmul", i, {Edit{endOffset(i - 1), at(i + 1).offset - endOffset(i - 1), ":cmul("}, Edit{endOffset(b - 1), 0, ")"}});
  }

  /// M-like (0) or Lambda-like (1) expression at i, with its token span; -1 if neither.
  int inertiaKind(std::size_t i, std::size_t& end) const {
    if (!chainHead(i)) return -1;
    if (at(i).text == "ctx" && is(i + 1, ".") && isName(i + 2) && !is(i + 3, ".") && !is(i + 3, "(")) {
      end = i + 3;
      if (at(i + 2).text == "M") return 0;
      if (at(i + 2).text == "Lambda") return 1;
      return -1;
    }
    end = i + 1;
    if (is(i + 1, ".") || is(i + 1, "(")) return -1;
    const std::string& n = at(i).text;
    if (n == "Mq" || n == "Mhat") return 0;
    if (n == "Lambda") return 1;
    return -1;
  }

  void inertia(std::size_t i) {
    std::size_t end = 0;
    const int kind = inertiaKind(i, end);
    if (kind < 0) return;
    // The first expression of the other kind in the same function.
    const FunctionRegion& f = functions_[static_cast<std::size_t>(owner(i))];
    for (std::size_t k = f.bodyFirst; k < f.bodyEnd; ++k) {
      std::size_t e = 0;
      if (inertiaKind(k, e) == 1 - kind) {
        make("inertia", i, {replaceTokens(i, end, textOf(k, e))});
        return;
      }
    }
  }

  void index(std::size_t i) {
    if (!is(i, "[") || at(i + 1).kind != LuaToken::Number || !is(i + 2, "]") || i == 0 || !endsExpression(i - 1)) return;
    char* endp = nullptr;
    const long k = std::strtol(at(i + 1).text.c_str(), &endp, 10);
    if (*endp != '\0' || k < 1) return;
    const long to = k == 1 ? 2 : k - 1;
    make("index", i + 1, {replaceToken(i + 1, std::to_string(to))});
  }

  void sinCos(std::size_t i) {
    if (!isName(i) || !(i > 0 && is(i - 1, "."))) return;
    if (at(i).text == "sin") make("sin_cos", i, {replaceToken(i, "cos")});
    if (at(i).text == "cos") make("sin_cos", i, {replaceToken(i, "sin")});
  }

  void constant(std::size_t i) {
    if (at(i).kind != LuaToken::Number) return;
    if (i > 0 && is(i - 1, "[") && is(i + 1, "]")) return;  // an index: the index rule's
    const double v = std::strtod(at(i).text.c_str(), nullptr);
    if (v == 0 || !std::isfinite(v)) return;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.15g", v * 1.1);
    std::string text = buf;
    if (text.find_first_of(".eEn") == std::string::npos) text += ".0";  // stays a float, as 1.1 x would
    make("constant", i, {replaceToken(i, text)});
  }

  /// The gains' names: ctx.gains, and locals assigned `local g = ctx.gains`.
  bool gainAlias(std::size_t i) const {
    if (!isName(i)) return false;
    const std::string& n = at(i).text;
    for (std::size_t k = 0; k + 5 < t_.size(); ++k)
      if (is(k, "local") && isName(k + 1) && at(k + 1).text == n && is(k + 2, "=") && at(k + 3).text == "ctx" &&
          is(k + 4, ".") && at(k + 5).text == "gains" && !is(k + 6, ".") && owner(k) == owner(i))
        return true;
    return false;
  }

  void gainOne(std::size_t i) {
    if (!chainHead(i)) return;
    std::size_t g;  // the gain's name token
    if (at(i).text == "ctx" && is(i + 1, ".") && at(i + 2).text == "gains" && is(i + 3, ".") && isName(i + 4)) g = i + 4;
    else if (gainAlias(i) && is(i + 1, ".") && isName(i + 2)) g = i + 2;
    else return;
    if (is(g + 1, ".") || is(g + 1, "[") || is(g + 1, "(") || is(g + 1, "=")) return;
    if (is(g + 1, ":") && at(g + 2).text == "cmul" && is(g + 3, "(")) {  // kp:cmul(e) -> (e)
      const std::size_t close = matchForward(g + 3);
      if (close == npos) return;
      make("gain_one", i, {replaceTokens(i, close + 1, "(" + textOf(g + 4, close) + ")")});
      return;
    }
    if (is(g + 1, ":")) return;
    make("gain_one", i, {replaceTokens(i, g + 1, "1")});
  }

  void compare(std::size_t i) {
    static const std::map<std::string, std::string> swapTo = {{"<", "<="}, {"<=", "<"}, {">", ">="}, {">=", ">"}};
    if (at(i).kind != LuaToken::Symbol) return;
    const auto it = swapTo.find(at(i).text);
    if (it != swapTo.end()) make("compare", i, {replaceToken(i, it->second)});
  }

  void zeroReturn() {
    for (std::size_t k = 0; k < functions_.size(); ++k) {
      const FunctionRegion& f = functions_[k];
      if (f.parameters.empty() || f.parameters[0] != "ctx" || f.bodyFirst >= f.bodyEnd) continue;
      make("zero_return", f.bodyFirst - 1, {Edit{f.bodyOffset, 0, " do return ctx.q * 0 end"}}, static_cast<int>(k));
    }
  }
};

}  // namespace

MutantSet generateMutants(const std::string& source, const std::vector<std::string>& rules) {
  for (const std::string& r : rules)
    if (std::find(mutationRules().begin(), mutationRules().end(), r) == mutationRules().end())
      throw std::runtime_error("unknown mutation rule '" + r + "'");
  std::string error;
  if (!compilesAsLua(source, &error)) throw std::runtime_error("the solution does not compile: " + error);
  Mutator m(source);
  return m.run(rules);
}

}  // namespace osclab::grader
