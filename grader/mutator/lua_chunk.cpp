// A Lua chunk's tokens with the structure the mutation rules read (see lua_chunk.hpp).
#include "grader/mutator/lua_chunk.hpp"

#include <algorithm>

namespace osclab::grader::mutator {

LuaChunk::LuaChunk(const std::string& source) : src_(source), t_(tokenizeLua(source)) {
  findFunctions();
  markDeclarations();
  findMatrixNames();
}

// ---- brackets and expressions ----------------------------------------------------------------

std::size_t LuaChunk::matchForward(std::size_t i) const {
  const std::string open = at(i).text, close = open == "(" ? ")" : open == "[" ? "]" : "}";
  int depth = 0;
  for (std::size_t j = i; j < t_.size(); ++j) {
    if (at(j).kind != LuaToken::Symbol) continue;
    if (at(j).text == open) ++depth;
    if (at(j).text == close && --depth == 0) return j;
  }
  return npos;
}

std::size_t LuaChunk::matchBackward(std::size_t i) const {
  const std::string close = at(i).text, open = close == ")" ? "(" : close == "]" ? "[" : "{";
  int depth = 0;
  for (std::size_t j = i + 1; j-- > 0;) {
    if (at(j).kind != LuaToken::Symbol) continue;
    if (at(j).text == close) ++depth;
    if (at(j).text == open && --depth == 0) return j;
  }
  return npos;
}

bool LuaChunk::endsExpression(std::size_t i) const {
  const LuaToken& t = at(i);
  if (t.kind == LuaToken::Name || t.kind == LuaToken::Number || t.kind == LuaToken::String) return true;
  if (t.kind == LuaToken::Keyword) return t.text == "nil" || t.text == "true" || t.text == "false" || t.text == "end";
  return t.text == ")" || t.text == "]" || t.text == "}" || t.text == "...";
}

std::size_t LuaChunk::chainEnd(std::size_t i) const {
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

std::size_t LuaChunk::primaryEnd(std::size_t i) const {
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

std::size_t LuaChunk::factorEnd(std::size_t i) const {
  while (is(i, "-") || is(i, "not") || is(i, "#") || is(i, "~")) ++i;
  std::size_t j = primaryEnd(i);
  if (j == npos) return npos;
  if (is(j, "^")) return factorEnd(j + 1);
  return j;
}

std::size_t LuaChunk::termEnd(std::size_t i) const {
  std::size_t j = factorEnd(i);
  while (j != npos && (is(j, "*") || is(j, "/") || is(j, "//") || is(j, "%"))) j = factorEnd(j + 1);
  return j;
}

std::size_t LuaChunk::termStart(std::size_t k, bool& chainStart) const {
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

bool LuaChunk::chainHead(std::size_t i) const {
  return isName(i) && !(i > 0 && (is(i - 1, ".") || is(i - 1, ":") || is(i - 1, "goto") || is(i - 1, "::"))) &&
         !declaration_[i];
}

std::size_t LuaChunk::dottedEnd(std::size_t i) const {
  std::size_t j = i + 1;
  while (is(j, ".") && isName(j + 1)) j += 2;
  return j;
}

// ---- text --------------------------------------------------------------------------------------

std::string LuaChunk::textOf(std::size_t first, std::size_t end) const {
  return src_.substr(at(first).offset, endOffset(end - 1) - at(first).offset);
}

std::string LuaChunk::joined(std::size_t first, std::size_t end) const {
  std::string s;
  for (std::size_t k = first; k < end; ++k) s += at(k).text;
  return s;
}

bool LuaChunk::sameFunction(std::size_t first, std::size_t end) const {
  if (first == npos || end == npos || end <= first) return false;
  for (std::size_t k = first; k < end; ++k)
    if (owner(k) != owner(first)) return false;
  return owner(first) >= 0;
}

bool LuaChunk::gainAlias(std::size_t i) const {
  if (!isName(i)) return false;
  const std::string& n = at(i).text;
  for (std::size_t k = 0; k + 5 < t_.size(); ++k)
    if (is(k, "local") && isName(k + 1) && at(k + 1).text == n && is(k + 2, "=") && at(k + 3).text == "ctx" &&
        is(k + 4, ".") && at(k + 5).text == "gains" && !is(k + 6, ".") && owner(k) == owner(i))
      return true;
  return false;
}

// ---- the chunk's functions, declarations and matrices ------------------------------------------

// function a.b.c(...) -> "c", function a:b(...) -> "b", local function a(...) -> "a (local)",
// [local] name = function(...) -> "name [(local)]", otherwise "(anonymous)".
std::string LuaChunk::functionName(std::size_t i, std::size_t& j) const {
  std::string name;
  j = i + 1;
  if (isName(j)) {
    name = at(j).text;
    ++j;
    while ((is(j, ".") || is(j, ":")) && isName(j + 1)) {
      name = at(j + 1).text;
      j += 2;
    }
    if (i > 0 && is(i - 1, "local")) name += " (local)";
  } else if (i >= 2 && is(i - 1, "=") && isName(i - 2)) {
    name = at(i - 2).text;
    if (i >= 3 && is(i - 3, "local")) name += " (local)";
  } else {
    name = "(anonymous)";
  }
  return name;
}

// Walks the blocks (function ... end, if/do/repeat ... end/until) with a stack; each outermost
// function's body tokens get its index in owner_.
void LuaChunk::findFunctions() {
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
      std::size_t j = 0;
      f.name = functionName(i, j);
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

// Names being declared (local lists, parameters, for variables) or assigned to (`x =`): rules
// that replace an expression leave them alone.
void LuaChunk::markDeclarations() {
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

void LuaChunk::findMatrixNames() {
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
}

}  // namespace osclab::grader::mutator
