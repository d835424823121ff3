#include "lua_bindings/runtime.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "engine/files.hpp"

#include "lua_bindings/matrix.hpp"
#include "lua_bindings/osclab_lua.hpp"

namespace osclab::lua {

namespace {
WorkMeter gWorkMeter = nullptr;
}

void setWorkMeter(WorkMeter meter) { gWorkMeter = meter; }

void chargeWork(lua_State* L, double units) {
  if (gWorkMeter) gWorkMeter(L, units);
}

std::string typeName(lua_State* L, int idx) {
  // As luaL_typeerror does, but without calling metamethods other than reading __name raw.
  if (lua_getmetatable(L, idx)) {
    lua_pushliteral(L, "__name");
    lua_rawget(L, -2);
    if (lua_type(L, -1) == LUA_TSTRING) {
      std::string name = lua_tostring(L, -1);
      lua_pop(L, 2);
      return name;
    }
    lua_pop(L, 2);
  }
  if (lua_type(L, idx) == LUA_TLIGHTUSERDATA) return "light userdata";
  if (lua_type(L, idx) == LUA_TNONE) return "no value";
  return luaL_typename(L, idx);
}

void typeError(lua_State* L, int idx, const std::string& expected) {
  throw ArgError(idx, expected + " expected, got " + typeName(L, idx));
}

double checkNumber(lua_State* L, int idx) {
  int isnum = 0;
  double x = lua_tonumberx(L, idx, &isnum);
  if (!isnum || lua_type(L, idx) != LUA_TNUMBER) typeError(L, idx, "number");
  return x;
}

double checkFinite(lua_State* L, int idx, const char* what) {
  double x = checkNumber(L, idx);
  if (!std::isfinite(x)) throw ArgError(idx, cat(what, " must be finite, got ", formatNumber(x)));
  return x;
}

lua_Integer checkInteger(lua_State* L, int idx) {
  int isnum = 0;
  lua_Integer i = lua_tointegerx(L, idx, &isnum);
  if (!isnum || lua_type(L, idx) != LUA_TNUMBER) {
    if (lua_type(L, idx) == LUA_TNUMBER)
      throw ArgError(idx, cat("number has no integer representation (got ",
                              formatNumber(lua_tonumber(L, idx)), ")"));
    typeError(L, idx, "integer");
  }
  return i;
}

std::string checkString(lua_State* L, int idx) {
  if (lua_type(L, idx) != LUA_TSTRING) typeError(L, idx, "string");
  size_t len = 0;
  const char* s = lua_tolstring(L, idx, &len);
  return std::string(s, len);
}

bool checkBoolean(lua_State* L, int idx) {
  if (lua_type(L, idx) != LUA_TBOOLEAN) typeError(L, idx, "boolean");
  return lua_toboolean(L, idx);
}

void checkTable(lua_State* L, int idx) {
  if (lua_type(L, idx) != LUA_TTABLE) typeError(L, idx, "table");
}

// ---- Userdata types ---------------------------------------------------------------------------

void newMetatable(lua_State* L, const TypeInfo& type) {
  luaL_newmetatable(L, type.key);  // sets __name = key; we want the short name in messages
  lua_pushstring(L, type.name);
  lua_setfield(L, -2, "__name");
  // Also under the TypeInfo's address: every vector, matrix and context access checks its
  // argument's metatable, and a light-userdata key skips hashing the name each time.
  lua_pushvalue(L, -1);
  lua_rawsetp(L, LUA_REGISTRYINDEX, &type);
}

void pushMetatable(lua_State* L, const TypeInfo& type) {
  if (lua_rawgetp(L, LUA_REGISTRYINDEX, &type) != LUA_TNIL) return;
  lua_pop(L, 1);  // not made by newMetatable (nil unless someone used luaL_newmetatable)
  lua_pushstring(L, type.key);
  lua_rawget(L, LUA_REGISTRYINDEX);
}

void* testUserdata(lua_State* L, int idx, const TypeInfo& type) {
  void* p = lua_touserdata(L, idx);
  if (!p || lua_type(L, idx) != LUA_TUSERDATA || !lua_getmetatable(L, idx)) return nullptr;
  pushMetatable(L, type);
  bool same = lua_rawequal(L, -1, -2);
  lua_pop(L, 2);
  return same ? p : nullptr;
}

void* checkUserdata(lua_State* L, int idx, const TypeInfo& type) {
  void* p = testUserdata(L, idx, type);
  if (!p) typeError(L, idx, type.name);
  return p;
}

void setFunctions(lua_State* L, const luaL_Reg* fns) {
  for (; fns->name; ++fns) {
    lua_pushcfunction(L, fns->func);
    lua_setfield(L, -2, fns->name);
  }
}

// ---- Refused values ----------------------------------------------------------------------------

namespace {
constexpr const char* kRefusal = "osclab.refusal";  // registry: { [1] = value, [2] = producer }
}

void noteRefusal(lua_State* L, int valueIdx, int producerIdx, int otherIdx) {
  const int indices[3] = {valueIdx ? lua_absindex(L, valueIdx) : 0, otherIdx ? lua_absindex(L, otherIdx) : 0,
                          producerIdx ? lua_absindex(L, producerIdx) : 0};
  lua_createtable(L, 3, 0);
  for (int k = 0; k < 3; ++k) {
    if (indices[k]) lua_pushvalue(L, indices[k]);
    else lua_pushnil(L);
    lua_rawseti(L, -2, k + 1);
  }
  lua_setfield(L, LUA_REGISTRYINDEX, kRefusal);
}

void pushRefusal(lua_State* L) {
  if (lua_getfield(L, LUA_REGISTRYINDEX, kRefusal) != LUA_TTABLE) {
    lua_pop(L, 1);
    for (int k = 0; k < 3; ++k) lua_pushnil(L);
    return;
  }
  for (int k = 1; k <= 3; ++k) lua_rawgeti(L, -k, k);  // the note stays at -k below the k-1 pushed
  lua_remove(L, -4);
}

void clearRefusal(lua_State* L) {
  lua_pushnil(L);
  lua_setfield(L, LUA_REGISTRYINDEX, kRefusal);
}

// ---- Option tables ---------------------------------------------------------------------------

std::string joinNames(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s;
}

static size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string closestMatch(const std::string& word, const std::vector<std::string>& candidates) {
  // All candidates at the smallest distance (<= 2): "kd" suggests both "kp" and "kv".
  std::vector<std::string> best;
  size_t bestDistance = 3;
  for (const auto& c : candidates) {
    size_t d = editDistance(word, c);
    if (d < bestDistance) bestDistance = d, best.clear();
    if (d == bestDistance && std::find(best.begin(), best.end(), c) == best.end()) best.push_back(c);
  }
  std::string s;
  for (size_t i = 0; i < best.size(); ++i) s += (i ? "' or '" : "") + best[i];
  return s;
}

// ---- Placing an option's error at its field's line --------------------------------------------

int argErrorAtLine(lua_State* L, int arg, const char* message, int line) {
  lua_Debug ar;
  const char* name = "?";
  if (lua_getstack(L, 0, &ar) && lua_getinfo(L, "n", &ar)) {
    if (ar.namewhat && std::strcmp(ar.namewhat, "method") == 0) --arg;  // as luaL_argerror
    if (ar.name) name = ar.name;
  }
  std::string where;
  if (lua_getstack(L, 1, &ar) && lua_getinfo(L, "S", &ar)) where = cat(ar.short_src, ":", line, ": ");
  lua_pushfstring(L, "%sbad argument #%d to '%s' (%s)", where.c_str(), arg, name, message);
  return lua_error(L);
}

namespace {

/// True if `text` at `at` holds `key` as a whole name followed by `=` (not `==`).
bool assignsKey(const std::string& text, std::size_t at, const std::string& key) {
  auto nameChar = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  std::size_t end = at + key.size();
  if (text.compare(at, key.size(), key) != 0) return false;
  if ((at > 0 && nameChar(text[at - 1])) || (end < text.size() && nameChar(text[end]))) return false;
  while (end < text.size() && (text[end] == ' ' || text[end] == '\t')) ++end;
  return end < text.size() && text[end] == '=' && (end + 1 >= text.size() || text[end + 1] != '=');
}

/// The offset of the start of line `line` (1-based) of `text`, or npos.
std::size_t lineStart(const std::string& text, int line) {
  std::size_t pos = 0;
  for (int l = 1; l < line && pos != std::string::npos; ++l) {
    pos = text.find('\n', pos);
    if (pos != std::string::npos) ++pos;
  }
  return pos;
}

/// Scans the table constructor that opens on the line `first` (1-based) of `source` for the
/// field `key = ...`: its line, or 0. Strings and comments are skipped roughly (enough for
/// option tables); the scan ends where the constructor's braces close.
int findFieldLine(const std::string& source, int first, const std::string& key) {
  std::size_t i = lineStart(source, first);
  int line = first, depth = 0;
  bool opened = false;
  for (; i < source.size(); ++i) {
    char c = source[i];
    if (c == '\n') {
      if (!opened) return 0;  // the call's line opened no table: the table was built elsewhere
      ++line;
    } else if (c == '-' && source.compare(i, 2, "--") == 0) {
      i = source.find('\n', i);  // a comment, to the end of its line
      if (i == std::string::npos) return 0;
      --i;
    } else if (c == '"' || c == '\'') {
      for (++i; i < source.size() && source[i] != c && source[i] != '\n'; ++i) i += source[i] == '\\';
    } else if (c == '{') {
      ++depth, opened = true;
    } else if (c == '}') {
      if (--depth == 0) return 0;
    } else if (opened && assignsKey(source, i, key)) {
      return line;
    }
  }
  return 0;
}

}  // namespace

int fieldLine(lua_State* L, const std::string& key) {
  lua_Debug ar;
  if (key.empty() || !lua_getstack(L, 1, &ar) || !lua_getinfo(L, "Sl", &ar)) return 0;
  if (ar.source[0] != '@' || ar.currentline <= 0) return 0;  // only a script read from a file
  try {
    std::string text = readRegularFile(ar.source + 1, ar.source + 1, {"script", "a Lua script", 16u << 20});
    return findFieldLine(text, ar.currentline, key);
  } catch (const std::exception&) {
    return 0;  // unreadable now: the error keeps the call's line
  }
}

Options::Options(lua_State* L, int idx, int arg, std::vector<const char*> valid, std::string where)
    : L_(L), idx_(lua_absindex(L, idx)), arg_(arg), where_(std::move(where)) {
  if (lua_type(L, idx_) != LUA_TTABLE) {
    if (where_.empty()) typeError(L, arg_, "table of options");
    throw ArgError(arg_, where_ + ": table expected, got " + typeName(L, idx_));
  }
  std::vector<std::string> names(valid.begin(), valid.end());
  lua_pushnil(L);
  while (lua_next(L, idx_)) {
    lua_pop(L, 1);  // the value
    std::string key;
    if (lua_type(L, -1) == LUA_TSTRING) {
      key = lua_tostring(L, -1);
      if (std::find(names.begin(), names.end(), key) != names.end()) continue;
    }
    std::string shown = lua_type(L, -1) == LUA_TSTRING ? "'" + key + "'"
                                                        : cat(typeName(L, -1), " key");
    if (lua_type(L, -1) == LUA_TNUMBER) shown = cat("positional value #", formatNumber(lua_tonumber(L, -1)));
    lua_pop(L, 1);
    std::string hint = key.empty() ? "" : closestMatch(key, names);
    std::string noun = where_.empty() ? "option" : "field";
    throw ArgError(arg_, cat(where_.empty() ? "" : where_ + ": ", "unknown ", noun, " ", shown,
                             hint.empty() ? "" : "; did you mean '" + hint + "'?",
                             "; valid ", noun, "s: ", joinNames(names)),
                   fieldLine(L, key));
  }
}

std::string Options::describe(const char* key) const {
  return where_.empty() ? cat("option '", key, "'") : cat(where_, ": field '", key, "'");
}

void Options::fail(const char* key, const std::string& message) const {
  throw ArgError(arg_, describe(key) + ": " + message, fieldLine(L_, key));
}

void Options::missing(const char* key, const std::string& expected) const {
  throw ArgError(arg_, cat(where_.empty() ? "" : where_ + ": ", "missing ",
                           where_.empty() ? "option" : "field", " '", key, "' (", expected, ")"));
}

bool Options::has(const char* key) const {
  lua_pushstring(L_, key);
  bool present = lua_rawget(L_, idx_) != LUA_TNIL;
  lua_pop(L_, 1);
  return present;
}

int Options::push(const char* key) const {
  lua_pushstring(L_, key);
  return lua_rawget(L_, idx_);
}

double Options::number(const char* key) const {
  if (push(key) == LUA_TNIL) {
    lua_pop(L_, 1);
    missing(key, "a number");
  }
  if (lua_type(L_, -1) != LUA_TNUMBER) {
    std::string got = typeName(L_, -1);
    lua_pop(L_, 1);
    fail(key, "number expected, got " + got);
  }
  double x = lua_tonumber(L_, -1);
  lua_pop(L_, 1);
  return x;
}

double Options::number(const char* key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

double Options::positive(const char* key, double fallback) const {
  double x = number(key, fallback);
  if (!(x > 0) || !std::isfinite(x)) fail(key, "must be finite and > 0, got " + formatNumber(x));
  return x;
}

double Options::nonNegative(const char* key, double fallback) const {
  double x = number(key, fallback);
  if (!(x >= 0) || !std::isfinite(x)) fail(key, "must be finite and >= 0, got " + formatNumber(x));
  return x;
}

int Options::integer(const char* key, int fallback) const {
  if (!has(key)) return fallback;
  double x = number(key);
  if (x != std::floor(x) || std::abs(x) > 1e9) fail(key, "integer expected, got " + formatNumber(x));
  return static_cast<int>(x);
}

bool Options::boolean(const char* key, bool fallback) const {
  int t = push(key);
  if (t == LUA_TNIL) {
    lua_pop(L_, 1);
    return fallback;
  }
  if (t != LUA_TBOOLEAN) {
    std::string got = typeName(L_, -1);
    lua_pop(L_, 1);
    fail(key, "boolean expected, got " + got);
  }
  bool b = lua_toboolean(L_, -1);
  lua_pop(L_, 1);
  return b;
}

std::string Options::string(const char* key, const std::string& fallback) const {
  int t = push(key);
  if (t == LUA_TNIL) {
    lua_pop(L_, 1);
    return fallback;
  }
  if (t != LUA_TSTRING) {
    std::string got = typeName(L_, -1);
    lua_pop(L_, 1);
    fail(key, "string expected, got " + got);
  }
  std::string s = lua_tostring(L_, -1);
  lua_pop(L_, 1);
  return s;
}

std::string Options::choice(const char* key, const std::vector<const char*>& choices,
                            const std::string& fallback) const {
  std::string s = string(key, fallback);
  std::vector<std::string> names(choices.begin(), choices.end());
  if (std::find(names.begin(), names.end(), s) != names.end()) return s;
  std::string hint = closestMatch(s, names);
  fail(key, cat("unknown value '", s, "'", hint.empty() ? "" : "; did you mean '" + hint + "'?",
                "; expected one of: ", joinNames(names)));
}

Vec Options::vector(const char* key) const {
  if (push(key) == LUA_TNIL) {
    lua_pop(L_, 1);
    missing(key, "a vector or a table of numbers");
  }
  std::string error;
  Vec v;
  if (!toVector(L_, -1, v, error)) {
    lua_pop(L_, 1);
    fail(key, error);
  }
  lua_pop(L_, 1);
  return v;
}

Vec Options::vector(const char* key, const Vec& fallback) const {
  return has(key) ? vector(key) : fallback;
}

Vec Options::gain(const char* key, const Vec& fallback) const {
  int t = push(key);
  lua_pop(L_, 1);
  if (t == LUA_TNIL) return fallback;
  if (t == LUA_TNUMBER) return Vec::Constant(1, number(key));
  return vector(key);
}

Vec3 Options::vec3(const char* key, const Vec3& fallback) const {
  if (!has(key)) return fallback;
  Vec v = vector(key);
  if (v.size() == 2) return Vec3(v(0), v(1), 0);
  if (v.size() != 3) fail(key, cat("expected 2 or 3 values (x, y[, z]), got ", v.size()));
  return Vec3(v(0), v(1), v(2));
}

// ---- Numbers ---------------------------------------------------------------------------------

std::string formatNumber(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  if (x == 0) return "0";  // also -0
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

std::string formatVector(const Vec& v) {
  std::string s = "(";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + formatNumber(v(i));
  return s + ")";
}

}  // namespace osclab::lua
