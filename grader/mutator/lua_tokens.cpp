// A Lua 5.4 tokenizer for the source mutator (mutants.hpp tokenizeLua): names, keywords,
// numbers, strings (long brackets included) and symbols with their offsets and lines; comments
// and white space left out.
#include <cctype>
#include <set>
#include <stdexcept>

#include "grader/mutator/mutants.hpp"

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

// A comment from s[i] (at "--"): a long bracket or to the end of the line. One past its end.
std::size_t skipComment(const std::string& s, std::size_t i, int& line) {
  const int level = longBracketLevel(s, i + 2);
  if (level >= 0) return skipLongBracket(s, i + 2, level, line);
  while (i < s.size() && s[i] != '\n') ++i;
  return i;
}

bool startsNumber(const std::string& s, std::size_t i) {
  return std::isdigit(static_cast<unsigned char>(s[i])) ||
         (s[i] == '.' && i + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[i + 1])));
}

// Each reader fills t.kind and t.text from s[i] and returns one past the token.

std::size_t readName(const std::string& s, std::size_t i, LuaToken& t) {
  std::size_t j = i;
  while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) ++j;
  t.text = s.substr(i, j - i);
  t.kind = kKeywords.count(t.text) ? LuaToken::Keyword : LuaToken::Name;
  return j;
}

// Decimal or hexadecimal, with a signed exponent (e or p); what follows is Lua's to refuse.
std::size_t readNumber(const std::string& s, std::size_t i, LuaToken& t) {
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
  return j;
}

// "..." or '...', escapes skipped (an escaped newline counts a line).
std::size_t readQuoted(const std::string& s, std::size_t i, int& line, LuaToken& t) {
  const char quote = s[i];
  std::size_t j = i + 1;
  while (j < s.size() && s[j] != quote) {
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
  return j + 1;
}

std::size_t readLongString(const std::string& s, std::size_t i, int& line, LuaToken& t) {
  const std::size_t j = skipLongBracket(s, i, longBracketLevel(s, i), line);
  t.kind = LuaToken::String;
  t.text = s.substr(i, j - i);
  return j;
}

// The longest symbol at s[i], so that "..." is not read as ".." then ".".
std::size_t readSymbol(const std::string& s, std::size_t i, LuaToken& t) {
  static const std::vector<std::string> symbols = {"...", "..", "==", "~=", "<=", ">=", "<<", ">>", "//", "::"};
  t.kind = LuaToken::Symbol;
  t.text = std::string(1, s[i]);
  for (const std::string& sym : symbols)
    if (s.compare(i, sym.size(), sym) == 0) {
      t.text = sym;
      break;
    }
  return i + t.text.size();
}

}  // namespace

std::vector<LuaToken> tokenizeLua(const std::string& s) {
  std::vector<LuaToken> out;
  int line = 1;
  std::size_t i = 0;
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') { ++line; ++i; continue; }
    if (std::isspace(static_cast<unsigned char>(c))) { ++i; continue; }
    if (s.compare(i, 2, "--") == 0) {
      i = skipComment(s, i, line);
      continue;
    }
    LuaToken t;
    t.offset = i;
    t.line = line;
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') i = readName(s, i, t);
    else if (startsNumber(s, i)) i = readNumber(s, i, t);
    else if (c == '"' || c == '\'') i = readQuoted(s, i, line, t);
    else if (longBracketLevel(s, i) >= 0) i = readLongString(s, i, line, t);
    else i = readSymbol(s, i, t);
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

}  // namespace osclab::grader
