// Loading a lab script and checking its osclab.lab{} declarations (docs/authoring.md).
#include "grader/lab/lab.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "grader/mutator/mutants.hpp"
#include "grader/sandbox/student_state.hpp"
#include "grader/sandbox/untrusted.hpp"
#include "lua_bindings/osclab_lua.hpp"

extern "C" {
#include <lauxlib.h>
#include <lualib.h>
}

namespace fs = std::filesystem;

namespace osclab::grader {

namespace {

// osclab.expect: helpers that judge a value and write "expected ..., seen ..." for the report.
// Chunk name "=[osclab]" so the traceback filter can drop its frames.
const char* kExpectSource = R"lua(
local flatten = ...
local expect = {}

local function fmt(x)
  if type(x) ~= "number" then return tostring(x) end
  if x ~= x then return "nan" end
  if x == math.huge then return "inf" end
  if x == -math.huge then return "-inf" end
  if math.type(x) == "integer" then return tostring(x) end
  return string.format("%.4g", x)
end

local function values(x)
  local t = type(x)
  if t == "number" then return { x }, fmt(x) end
  if t == "table" then
    local parts = {}
    for i, v in ipairs(x) do
      if type(v) ~= "number" then return nil, "a table with a " .. type(v) .. " in it" end
      parts[i] = fmt(v)
    end
    return x, "[" .. table.concat(parts, ", ") .. "]"
  end
  local list = flatten(x)
  if not list then return nil, "a " .. t end
  local parts = {}
  for i, v in ipairs(list) do parts[i] = fmt(v) end
  return list, "[" .. table.concat(parts, ", ") .. "]"
end

local function label(what) return what and (what .. ": ") or "" end

function expect.near(seen, expected, tol, what)
  if type(tol) ~= "number" then error("expect.near: tolerance (argument #3) must be a number", 2) end
  local e, etext = values(expected)
  if not e then error("expect.near: expected (argument #2) must be a number, vector or matrix, got " .. etext, 2) end
  if seen == nil then return false, label(what) .. "expected " .. etext .. " ± " .. fmt(tol) .. ", seen nothing (nil)" end
  local s, stext = values(seen)
  if not s then return false, label(what) .. "expected " .. etext .. ", seen " .. stext end
  if #s ~= #e then
    return false, string.format("%sexpected %d values %s, seen %d values %s", label(what), #e, etext, #s, stext)
  end
  local sum = 0
  for i = 1, #e do local d = s[i] - e[i]; sum = sum + d * d end
  local off = math.sqrt(sum)
  if off <= tol then
    return true, label(what) .. stext .. " within " .. fmt(tol) .. " of " .. etext
  end
  return false, label(what) .. "expected " .. etext .. " ± " .. fmt(tol) .. ", seen " .. stext .. " (off by " .. fmt(off) .. ")"
end

local function compare(name, op, pass)
  return function(seen, limit, what)
    if type(limit) ~= "number" then error("expect." .. name .. ": limit (argument #2) must be a number", 2) end
    if type(seen) ~= "number" then
      return false, label(what) .. "expected " .. op .. " " .. fmt(limit) .. ", seen " .. (seen == nil and "nothing (nil)" or ("a " .. type(seen)))
    end
    if seen == seen and pass(seen, limit) then
      return true, label(what) .. fmt(seen) .. " " .. op .. " " .. fmt(limit)
    end
    return false, label(what) .. "expected " .. op .. " " .. fmt(limit) .. ", seen " .. fmt(seen)
  end
end
expect.at_most = compare("at_most", "<=", function(s, l) return s <= l end)
expect.at_least = compare("at_least", ">=", function(s, l) return s >= l end)

function expect.completed(summary)
  if type(summary) ~= "table" or summary.status == nil then
    return false, "expected a Result summary, seen " .. (summary == nil and "nothing (nil)" or ("a " .. type(summary)))
  end
  if summary.status == "completed" then return true, "the run completed" end
  return false, "the run " .. tostring(summary.status) .. " at t = " .. fmt(summary.end_time) .. " s: " .. tostring(summary.reason)
end

-- Every verdict is also logged, so that expect.all can name what failed even when a call was
-- cut to its first result (a call that is not the last argument keeps only its first value).
local log = {}
local function record(ok, detail)
  log[#log + 1] = { ok, detail }
  return ok, detail
end
for _, name in ipairs({ "near", "at_most", "at_least", "completed" }) do
  local f = expect[name]
  expect[name] = function(...) return record(f(...)) end
end
function expect._reset() log = {} end

-- expect.all(a, b, ...) passes when every verdict passes. Three spellings work:
--   expect.all(expect.near(...), expect.at_most(...))           -- calls (details from the log)
--   expect.all(ok1, d1, ok2, d2)                                -- pairs
--   expect.all({ expect.near(...) }, { expect.at_most(...) })   -- tables { ok, detail }
function expect.all(...)
  local n = select("#", ...)
  local ok, failed = true, {}
  local tables = n > 0 and type((...)) == "table"
  for i = 1, n do
    local r = select(i, ...)
    if tables then
      if type(r) ~= "table" then
        error("expect.all: argument #" .. i .. " should be a table { ok, detail } like the others, got a " .. type(r), 2)
      end
      if not r[1] then ok = false; failed[#failed + 1] = r[2] or "(no detail)" end
    elseif r == false or r == nil then
      ok = false
    end
  end
  if not tables then
    for _, entry in ipairs(log) do
      if not entry[1] then failed[#failed + 1] = entry[2] or "(no detail)" end
    end
    if not ok and #failed == 0 then failed[1] = "a verdict was false" end
  end
  log = {}
  if ok then return true, "all passed" end
  return false, table.concat(failed, "; ")
end

return expect
)lua";

// Vectors and matrices as a flat list of numbers (row-major), for osclab.expect; nil otherwise.
int flattenValue(lua_State* L) {
  Mat m;
  if (lua::isVector(L, 1)) {
    m = lua::checkVector(L, 1);
  } else if (lua::isMatrix(L, 1)) {
    m = lua::checkMatrix(L, 1);
  } else {
    lua_pushnil(L);
    return 1;
  }
  lua_createtable(L, static_cast<int>(m.size()), 0);
  lua_Integer k = 0;
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      lua_pushnumber(L, m(r, c));
      lua_rawseti(L, -2, ++k);
    }
  return 1;
}

// osclab.lab{...}: marks the table as a lab declaration (checked in C++ once the chunk returns).
int labDeclaration(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);
  if (lua_gettop(L) > 1) return luaL_error(L, "osclab.lab takes one table, got %d arguments", lua_gettop(L));
  lua_getfield(L, LUA_REGISTRYINDEX, "osclab.lab_declarations");
  lua_pushvalue(L, 1);
  lua_pushboolean(L, 1);
  lua_rawset(L, -3);
  lua_pop(L, 1);
  lua_settop(L, 1);
  return 1;
}

// pcall, xpcall and coroutine.resume of a lab state: the same, but an error they catch is
// counted (caughtErrors) and forgets the latest refused value (lua::clearRefusal), so that an
// error of the solution's that the lab caught and handled is never blamed for what follows.
const char* kCatchCounting = R"lua(
local caught, pcall_, xpcall_, resume_ = ...
local function pass(ok, ...)
  if not ok then caught() end
  return ok, ...
end
pcall = function(f, ...) return pass(pcall_(f, ...)) end
xpcall = function(f, handler, ...) return pass(xpcall_(f, handler, ...)) end
coroutine.resume = function(co, ...) return pass(resume_(co, ...)) end
)lua";

// dofile, loadfile and require's Lua-file searcher of a lab state: the same, but every file
// they open is listed (Lab::loadedFiles), so that a bundle ships a lab's shared helpers.
const char* kFileRecording = R"lua(
local record, dofile_, loadfile_, searchers, searchpath = ...
dofile = function(path, ...)
  if type(path) == "string" then record(path) end
  return dofile_(path, ...)
end
loadfile = function(path, ...)
  if type(path) == "string" then record(path) end
  return loadfile_(path, ...)
end
local searchLua = searchers[2]
searchers[2] = function(name, ...)
  local found = type(name) == "string" and searchpath(name, package.path)
  if found then record(found) end
  return searchLua(name, ...)
end
)lua";

constexpr const char* kLoadedFiles = "osclab.loaded_files";

int recordLoadedFile(lua_State* L) {
  if (lua_getfield(L, LUA_REGISTRYINDEX, kLoadedFiles) != LUA_TTABLE) {
    lua_pop(L, 1);
    lua_newtable(L);
    lua_pushvalue(L, -1);
    lua_setfield(L, LUA_REGISTRYINDEX, kLoadedFiles);
  }
  lua_pushvalue(L, 1);
  lua_rawseti(L, -2, static_cast<lua_Integer>(lua_rawlen(L, -2)) + 1);
  return 0;
}

void recordLoadedFiles(lua_State* L) {
  if (luaL_loadbufferx(L, kFileRecording, std::strlen(kFileRecording), "=[osclab]", "t") != LUA_OK)
    throw std::logic_error(std::string("file recording: ") + lua_tostring(L, -1));
  lua_pushcfunction(L, recordLoadedFile);
  lua_getglobal(L, "dofile");
  lua_getglobal(L, "loadfile");
  lua_getglobal(L, "package");
  lua_getfield(L, -1, "searchers");
  lua_getfield(L, -2, "searchpath");
  lua_remove(L, -3);
  lua_call(L, 5, 0);
}

// The files recorded by recordLoadedFiles, absolute, each once, in the order first opened.
std::vector<std::string> filesLoadedBy(lua_State* L) {
  std::vector<std::string> out;
  std::set<std::string> seen;
  if (lua_getfield(L, LUA_REGISTRYINDEX, kLoadedFiles) == LUA_TTABLE) {
    for (lua_Integer i = 1; i <= static_cast<lua_Integer>(lua_rawlen(L, -1)); ++i) {
      lua_rawgeti(L, -1, i);
      std::error_code ec;
      const std::string p = fs::absolute(lua_tostring(L, -1), ec).lexically_normal().string();
      lua_pop(L, 1);
      if (!ec && seen.insert(p).second) out.push_back(p);
    }
  }
  lua_pop(L, 1);
  return out;
}

constexpr const char* kCaughtErrors = "osclab.caught_errors";

int noteCaughtError(lua_State* L) {
  lua_getfield(L, LUA_REGISTRYINDEX, kCaughtErrors);
  const lua_Integer n = lua_tointeger(L, -1);
  lua_pop(L, 1);
  lua_pushinteger(L, n + 1);
  lua_setfield(L, LUA_REGISTRYINDEX, kCaughtErrors);
  lua::clearRefusal(L);
  return 0;
}

void countCaughtErrors(lua_State* L) {
  if (luaL_loadbufferx(L, kCatchCounting, std::strlen(kCatchCounting), "=[osclab]", "t") != LUA_OK)
    throw std::logic_error(std::string("catch counting: ") + lua_tostring(L, -1));
  lua_pushcfunction(L, noteCaughtError);
  lua_getglobal(L, "pcall");
  lua_getglobal(L, "xpcall");
  lua_getglobal(L, "coroutine");
  lua_getfield(L, -1, "resume");
  lua_remove(L, -2);
  lua_call(L, 4, 0);
}

const char* kStrictGlobals = R"lua(
local G = ...
setmetatable(G, {
  __index = function(_, name)
    error("undefined global '" .. tostring(name) .. "'", 2)
  end,
})
)lua";

// ---- Reading the declaration with messages that name the field --------------------------------

struct Reader {
  lua_State* L;
  std::string file;  // the lab's display path

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw LabError(file + ": " + where + ": " + what);
  }

  std::string typeOf(int idx) const { return luaL_typename(L, idx); }

  void allowKeys(int idx, const std::string& where, const std::set<std::string>& valid) const {
    idx = lua_absindex(L, idx);
    lua_pushnil(L);
    while (lua_next(L, idx)) {
      lua_pop(L, 1);
      std::string key = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1)
                        : lua_isinteger(L, -1)        ? "[" + std::to_string(lua_tointeger(L, -1)) + "]"
                                                      : "a " + typeOf(-1) + " key";
      if (!valid.count(key)) {
        std::string list;
        for (const auto& v : valid) list += (list.empty() ? "" : ", ") + v;
        lua_pop(L, 1);
        fail(where, "unknown field '" + key + "' (valid: " + list + ")");
      }
    }
  }

  // Pushes t[key]; the caller pops.
  // Raw access: a metatable on the lab's tables cannot run code (or raise) while C++ reads them.
  int field(int idx, const char* key) const {
    idx = lua_absindex(L, idx);
    lua_pushstring(L, key);
    return lua_rawget(L, idx);
  }

  std::string string(int idx, const char* key, const std::string& where, bool required,
                     const std::string& fallback = "") const {
    int t = field(idx, key);
    std::string out = fallback;
    if (t == LUA_TSTRING) {
      out = lua_tostring(L, -1);
    } else if (t != LUA_TNIL || required) {
      std::string got = t == LUA_TNIL ? "nothing (nil)" : "a " + typeOf(-1);
      lua_pop(L, 1);
      fail(where + "." + key, "expected a string, got " + got);
    }
    lua_pop(L, 1);
    return out;
  }

  double number(int idx, const char* key, const std::string& where, bool required, double fallback,
                bool* present = nullptr) const {
    int t = field(idx, key);
    double out = fallback;
    if (t == LUA_TNUMBER) {
      out = lua_tonumber(L, -1);
      if (!std::isfinite(out)) {
        lua_pop(L, 1);
        fail(where + "." + key, "expected a finite number, got " + std::to_string(out));
      }
      if (present) *present = true;
    } else if (t != LUA_TNIL || required) {
      std::string got = t == LUA_TNIL ? "nothing (nil)" : "a " + typeOf(-1);
      lua_pop(L, 1);
      fail(where + "." + key, "expected a number, got " + got);
    }
    lua_pop(L, 1);
    return out;
  }

  // Pushes a function field as a registry reference.
  // `parameters` (optional): the names of the function's declared parameters, in order;
  // `vararg`: whether it also takes `...`.
  int function(int idx, const char* key, const std::string& where, std::vector<std::string>* parameters = nullptr,
               bool* vararg = nullptr) const {
    int t = field(idx, key);
    if (t != LUA_TFUNCTION) {
      std::string got = t == LUA_TNIL ? "nothing (nil)" : "a " + typeOf(-1);
      lua_pop(L, 1);
      fail(where + "." + key, "expected a function, got " + got);
    }
    if (parameters) {
      lua_Debug ar;
      lua_pushvalue(L, -1);
      lua_getinfo(L, ">u", &ar);
      parameters->clear();
      for (int i = 1; i <= ar.nparams; ++i) {
        // With a NULL lua_Debug, lua_getlocal names the parameters of the function on top.
        const char* name = lua_getlocal(L, nullptr, i);
        parameters->push_back(name ? name : "");
      }
      if (vararg) *vararg = ar.isvararg;
    }
    return luaL_ref(L, LUA_REGISTRYINDEX);
  }

  // Iterates a list field: fn(index) with the element on top of the stack.
  template <typename F>
  void list(int idx, const char* key, const std::string& where, bool required, F&& fn) const {
    int t = field(idx, key);
    if (t == LUA_TNIL && !required) { lua_pop(L, 1); return; }
    if (t != LUA_TTABLE) {
      std::string got = t == LUA_TNIL ? "nothing (nil)" : "a " + typeOf(-1);
      lua_pop(L, 1);
      fail(where + key, "expected a list of tables, got " + got);
    }
    const int listIdx = lua_gettop(L);
    lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, listIdx));
    lua_Integer count = 0;
    lua_pushnil(L);
    while (lua_next(L, listIdx)) { ++count; lua_pop(L, 1); }
    if (count != n) fail(where + key, "expected a list {...}, {...} (keys 1..n), found other keys");
    for (lua_Integer i = 1; i <= n; ++i) {
      if (lua_rawgeti(L, listIdx, i) != LUA_TTABLE) {
        std::string got = typeOf(-1);
        fail(where + key + "[" + std::to_string(i) + "]", "expected a table, got a " + got);
      }
      fn(static_cast<int>(i));
      lua_pop(L, 1);
    }
    lua_pop(L, 1);
  }

  Json params(int idx, const std::string& where) const {
    int t = field(idx, "params");
    if (t == LUA_TNIL) { lua_pop(L, 1); return Json::object(); }
    if (t != LUA_TTABLE) {
      std::string got = typeOf(-1);
      lua_pop(L, 1);
      fail(where + ".params", "expected a table of plain values, got a " + got);
    }
    Json j;
    try {
      j = toJson(L, -1, where + ".params");
    } catch (const std::exception& e) {
      lua_pop(L, 1);
      fail(where, e.what());
    }
    lua_pop(L, 1);
    if (j.is_array() && j.empty()) j = Json::object();
    if (!j.is_object()) fail(where + ".params", "expected a table with named fields, got a list");
    return j;
  }
};

Visibility parseVisibility(const Reader& r, const std::string& s, const std::string& where) {
  if (s == "visible") return Visibility::Visible;
  if (s == "hidden") return Visibility::Hidden;
  if (s == "after_due_date") return Visibility::AfterDueDate;
  if (s == "after_published") return Visibility::AfterPublished;
  r.fail(where + ".visibility",
         "expected \"visible\", \"hidden\", \"after_due_date\" or \"after_published\", got \"" + s + "\"");
}

std::string joinList(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

const char* visibilityName(Visibility v) {
  switch (v) {
    case Visibility::Visible: return "visible";
    case Visibility::Hidden: return "hidden";
    case Visibility::AfterDueDate: return "after_due_date";
    case Visibility::AfterPublished: return "after_published";
  }
  return "visible";
}

bool checkUsesReference(const std::vector<std::string>& parameters, bool vararg) {
  if (vararg) return true;  // `...` may read anything
  if (parameters.size() < 2) return false;
  // Lua's (and LuaLS's) convention for a parameter that is not read: `_`, or a leading `_`.
  return parameters[1].empty() || parameters[1][0] != '_';
}

std::string displayPath(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::path(path).lexically_normal();
  if (p.is_relative()) return p.string();
  fs::path rel = p.lexically_relative(fs::current_path(ec));
  if (!ec && !rel.empty() && *rel.begin() != "..") return rel.string();
  return p.string();
}

int labMessageHandler(lua_State* L) {
  // Never call __tostring on the error object: a looping one would hang us.
  const char* msg = lua_type(L, 1) == LUA_TSTRING || lua_type(L, 1) == LUA_TNUMBER ? lua_tostring(L, 1) : nullptr;
  if (!msg) msg = lua_pushfstring(L, "(error object is a %s value)", luaL_typename(L, 1));
  luaL_traceback(L, L, msg, 1);
  // Keep the user's frames only: drop the bindings' C functions and osclab's own helpers.
  std::string full = lua_tostring(L, -1), out;
  std::istringstream in(full);
  std::string line;
  bool inTrace = false;
  int kept = 0;
  while (std::getline(in, line)) {
    if (line == "stack traceback:") { inTrace = true; continue; }
    if (!inTrace) { out += (out.empty() ? "" : "\n") + line; continue; }
    std::string frame = line.substr(line.find_first_not_of('\t') == std::string::npos ? 0 : line.find_first_not_of('\t'));
    if (frame.rfind("[C]", 0) == 0 || frame.rfind("[osclab]", 0) == 0 || frame.rfind("(...tail calls...)", 0) == 0)
      continue;
    if (kept == 0) out += "\nstack traceback:";
    out += "\n\t" + frame;
    ++kept;
  }
  lua_pushstring(L, out.c_str());
  return 1;
}

bool protectedCall(lua_State* L, int nargs, int nresults, std::string& error) {
  const int base = lua_gettop(L) - nargs;  // the function's index
  lua_pushcfunction(L, labMessageHandler);
  lua_insert(L, base);
  const int status = lua_pcall(L, nargs, nresults, base);
  lua_remove(L, base);
  if (status == LUA_OK) return true;
  error = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "(error without a message)";
  if (status == LUA_ERRMEM) error = "not enough memory";
  lua_pop(L, 1);
  return false;
}

void openLabHelpers(lua_State* L) {
  lua_newtable(L);
  lua_setfield(L, LUA_REGISTRYINDEX, "osclab.lab_declarations");

  if (lua_getglobal(L, "osclab") != LUA_TTABLE) {
    lua_pop(L, 1);
    lua_newtable(L);
    lua_pushvalue(L, -1);
    lua_setglobal(L, "osclab");
  }
  lua_pushcfunction(L, labDeclaration);
  lua_setfield(L, -2, "lab");

  if (luaL_loadbufferx(L, kExpectSource, std::strlen(kExpectSource), "=[osclab]", "t") != LUA_OK)
    throw std::logic_error(std::string("osclab.expect: ") + lua_tostring(L, -1));
  lua_pushcfunction(L, flattenValue);
  lua_call(L, 1, 1);
  lua_getfield(L, -1, "_reset");
  lua_setfield(L, LUA_REGISTRYINDEX, "osclab.expect_reset");
  lua_setfield(L, -2, "expect");

  lua::pushLabkit(L);  // osclab.labkit (lua_bindings/labkit.lua)
  lua_setfield(L, -2, "labkit");
  lua_pop(L, 1);

  countCaughtErrors(L);
  recordLoadedFiles(L);

  if (luaL_loadbufferx(L, kStrictGlobals, std::strlen(kStrictGlobals), "=[osclab]", "t") != LUA_OK)
    throw std::logic_error(std::string("strict globals: ") + lua_tostring(L, -1));
  lua_pushglobaltable(L);
  lua_call(L, 1, 0);
}

std::int64_t caughtErrors(lua_State* L) {
  lua_getfield(L, LUA_REGISTRYINDEX, kCaughtErrors);
  const lua_Integer n = lua_tointeger(L, -1);
  lua_pop(L, 1);
  return n;
}

std::string RunKey::key() const { return std::to_string(experiment) + ":" + canonical(params); }

Lab::~Lab() {
  if (L_) lua_close(L_);
}

int Lab::experimentIndex(const std::string& name) const {
  for (std::size_t i = 0; i < experiments.size(); ++i)
    if (experiments[i].name == name) return static_cast<int>(i);
  return -1;
}

RunKey Lab::defaultRun(int e) const {
  return RunKey{e, experiments[static_cast<std::size_t>(e)].params, experiments[static_cast<std::size_t>(e)].name};
}

RunKey Lab::runOf(const Check& c) const {
  const Experiment& e = experiments[static_cast<std::size_t>(c.experimentIndex)];
  Json merged = e.params;
  for (auto it = c.params.begin(); it != c.params.end(); ++it) merged[it.key()] = it.value();
  if (canonical(merged) == canonical(e.params)) return defaultRun(c.experimentIndex);
  // Name the variant after the order in which distinct param sets of this experiment appear.
  std::vector<std::string> seen;
  for (const Check& other : checks) {
    if (other.experimentIndex != c.experimentIndex) continue;
    Json m = e.params;
    for (auto it = other.params.begin(); it != other.params.end(); ++it) m[it.key()] = it.value();
    std::string k = canonical(m);
    if (k == canonical(e.params)) continue;
    if (std::find(seen.begin(), seen.end(), k) == seen.end()) seen.push_back(k);
  }
  const std::string mine = canonical(merged);
  const auto pos = std::find(seen.begin(), seen.end(), mine) - seen.begin();
  return RunKey{c.experimentIndex, merged, e.name + "_variant" + std::to_string(pos + 1)};
}

double Lab::totalPoints() const {
  double t = 0;
  for (const Check& c : checks) t += c.points;
  return t;
}

namespace {

// The lab script's text, read as every named file is (engine/files.hpp): a FIFO, a socket or a
// device given as the lab is refused before it is opened, and after, in case it was replaced;
// at most 64 MiB. A UTF-8 byte order mark and a first line starting with '#' are dropped as
// luaL_loadfile drops them (the line's newline kept, so line numbers stay right); CRLF line
// endings need nothing (Lua's lexer counts "\r\n" as one line).
std::string readLabScript(const std::string& path, const std::string& display) {
  std::string text;
  try {
    text = readRegularFile(path, display, FileKind{"lab script", "a lab script (.lua)", 64u << 20});
  } catch (const FileRefused& e) {
    throw LabError(e.what());
  }
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
  if (!text.empty() && text[0] == '#') text.erase(0, text.find('\n') == std::string::npos ? text.size() : text.find('\n'));
  return text;
}

}  // namespace

namespace {

// Functions that share an experiment, transitively: the groups whose points can be told apart
// (a check on an experiment that uses f and g is worth points to both). Indices into functions.
std::vector<std::vector<std::size_t>> functionGroups(const Lab& lab) {
  std::vector<std::size_t> parent(lab.functions.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = i;
  auto root = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  auto index = [&](const std::string& name) {
    for (std::size_t i = 0; i < lab.functions.size(); ++i)
      if (lab.functions[i].name == name) return i;
    return std::size_t(0);  // unreachable: the loader checked every name of `uses`
  };
  for (const Experiment& e : lab.experiments)
    for (std::size_t k = 1; k < e.uses.size(); ++k) parent[root(index(e.uses[k]))] = root(index(e.uses[0]));
  std::map<std::size_t, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < parent.size(); ++i) groups[root(i)].push_back(i);
  std::vector<std::vector<std::size_t>> out;
  for (auto& [_, g] : groups) out.push_back(std::move(g));
  return out;
}

std::string pointsNumber(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

// "'f'", "'f' and 'g'", "'f', 'g' and 'h'".
std::string quotedNames(const Lab& lab, const std::vector<std::size_t>& group) {
  std::string s;
  for (std::size_t k = 0; k < group.size(); ++k)
    s += (k == 0 ? "" : k + 1 == group.size() ? " and " : ", ") + ("'" + lab.functions[group[k]].name + "'");
  return s;
}

// The rule of docs/authoring.md ("points" of a function): a function's declared points equal
// the points of the checks on the experiments that use it; functions that share experiments
// declare points all or none, and their declared points together equal those of the checks on
// their experiments (one check cannot be split between them). The handout's points (the
// practice header) and the grader's then agree.
void checkDeclaredPoints(const Lab& lab, const Reader& r) {
  for (const std::vector<std::size_t>& group : functionGroups(lab)) {
    std::vector<std::string> declaring, silent;
    double declared = 0;
    for (std::size_t i : group) {
      const StudentFunction& f = lab.functions[i];
      (f.points >= 0 ? declaring : silent).push_back("'" + f.name + "'");
      declared += std::max(0.0, f.points);
    }
    if (declaring.empty()) continue;
    const std::string where = "functions[" + std::to_string(group[0] + 1) + "].points";
    if (!silent.empty())
      r.fail(where, joinList(declaring) + (declaring.size() == 1 ? " declares" : " declare") + " points but " +
                        joinList(silent) + (silent.size() == 1 ? " does" : " do") +
                        " not, though they share experiments: declare points for all of " + quotedNames(lab, group) +
                        " or for none");
    double checks = 0;
    std::set<std::string> experiments;
    for (const Check& c : lab.checks) {
      const Experiment& e = lab.experiments[static_cast<std::size_t>(c.experimentIndex)];
      const bool uses = std::any_of(group.begin(), group.end(), [&](std::size_t i) {
        return std::find(e.uses.begin(), e.uses.end(), lab.functions[i].name) != e.uses.end();
      });
      if (!uses) continue;
      checks += c.points;
      experiments.insert(e.name);
    }
    if (std::abs(declared - checks) <= 1e-9) continue;
    const std::string users = experiments.empty() ? "no experiment uses " + std::string(group.size() == 1 ? "it" : "them")
                                                  : "the checks on " + joinList({experiments.begin(), experiments.end()}) +
                                                        " give " + pointsNumber(checks);
    r.fail(where, (group.size() == 1 ? quotedNames(lab, group) + " declares " : quotedNames(lab, group) +
                                                                                  " share experiments and declare ") +
                      pointsNumber(declared) + (declared == 1 ? " point" : " points") +
                      (group.size() == 1 ? "" : " together") + ", but " + users +
                      ": make them agree (or leave points out)");
  }
}

// A declared function that the reference solution lacks would fail every check that uses it, for
// every student: the lab's mistake, said when the lab loads. A reference that does not load is
// left to its runs (a grader error there, with the reference's own message).
void checkReferenceDefinesFunctions(const Lab& lab, const Reader& r) {
  std::error_code ec;
  if (lab.solution.empty() || !fs::is_regular_file(lab.solution, ec)) return;
  StudentState reference;
  try {
    reference.load(lab.solution, displayPath(lab.solution));
  } catch (const std::exception&) {
    return;
  }
  for (std::size_t i = 0; i < lab.functions.size(); ++i)
    if (!reference.has(lab.functions[i].name))
      r.fail("functions[" + std::to_string(i + 1) + "]",
             "the reference solution " + displayPath(lab.solution) + " does not define '" + lab.functions[i].name +
                 "' (it should return a table with every declared function)");
}

}  // namespace

namespace {

// The lab's fresh Lua state given its libraries: the standard ones, osclab, the lab helpers. An
// error outside any protected call says what it was and leaves with the script-error code.
void openLabState(lua_State* L) {
  lua_atpanic(L, [](lua_State* P) -> int {
    const char* msg = lua_type(P, -1) == LUA_TSTRING ? lua_tostring(P, -1) : "(no message)";
    std::fprintf(stderr, "osclab: unprotected Lua error: %s\n", msg);
    std::fflush(stderr);
    std::_Exit(2);
  });
  luaL_openlibs(L);
  lua::openOsclab(L);
  lua_pop(L, 1);
  openLabHelpers(L);
}

// osclab.args: positional words and key=value pairs (numbers when they parse as one).
void setLabArguments(lua_State* L, const std::vector<std::string>& labArguments) {
  lua_getglobal(L, "osclab");
  lua_newtable(L);
  lua_Integer pos = 0;
  for (const std::string& a : labArguments) {
    const auto eq = a.find('=');
    if (eq != std::string::npos && eq > 0) {
      const std::string key = a.substr(0, eq), value = a.substr(eq + 1);
      lua_pushlstring(L, value.data(), value.size());
      if (lua_stringtonumber(L, value.c_str()) != 0) lua_remove(L, -2);
      lua_setfield(L, -2, key.c_str());
    } else {
      lua_pushstring(L, a.c_str());
      lua_rawseti(L, -2, ++pos);
    }
  }
  lua_setfield(L, -2, "args");
  lua_pop(L, 1);
}

// Runs the script (text only, with the lab arguments as `...`), leaving what it returned on top
// of the stack; which must be an osclab.lab{...} declaration.
void runLabScript(const Reader& r, const std::string& path, const std::string& script,
                  const std::vector<std::string>& labArguments) {
  lua_State* L = r.L;
  std::string error;
  const std::string chunkname = "@" + path;  // as luaL_loadfile names it
  if (luaL_loadbufferx(L, script.data(), script.size(), chunkname.c_str(), "t") != LUA_OK) {
    error = lua_tostring(L, -1);
    lua_pop(L, 1);
    throw LabError(error);
  }
  for (const std::string& a : labArguments) lua_pushstring(L, a.c_str());
  if (!protectedCall(L, static_cast<int>(labArguments.size()), 1, error)) throw LabError(error);

  const int t = lua_gettop(L);
  lua_getfield(L, LUA_REGISTRYINDEX, "osclab.lab_declarations");
  lua_pushvalue(L, t);
  lua_rawget(L, -2);
  const bool isDeclaration = lua_toboolean(L, -1);
  lua_pop(L, 2);
  if (!isDeclaration && lua_isnil(L, t))
    throw ScratchScript(r.file + ": the script must end with `return osclab.lab{ ... }`, it returned nothing");
  if (!isDeclaration)
    throw LabError(r.file + ": the script must end with `return osclab.lab{ ... }`, it returned " +
                   (lua_isnil(L, t) ? std::string("nothing") : "a " + r.typeOf(t)));
}

// osclab.lab's own fields: id, title, visibility, and the files it names (relative to the lab's
// folder `dir`).
void readLabFields(const Reader& r, int t, const std::string& dir, Lab& lab) {
  r.allowKeys(t, "osclab.lab", {"id", "title", "handout", "starter", "solution", "functions",
                                 "experiments", "checks", "limits", "summary", "equivalent_mutants", "visibility"});
  lab.id = r.string(t, "id", "osclab.lab", true);
  if (!std::regex_match(lab.id, std::regex("[A-Za-z0-9_-]+")))
    r.fail("osclab.lab.id", "expected letters, digits, '_' and '-' only, got \"" + lab.id + "\"");
  lab.title = r.string(t, "title", "osclab.lab", true);
  lab.resultsVisibility = parseVisibility(r, r.string(t, "visibility", "osclab.lab", false, "visible"), "osclab.lab");
  auto resolve = [&](const char* key) {
    std::string p = r.string(t, key, "osclab.lab", false);
    if (p.empty()) return p;
    fs::path fp(p);
    return (fp.is_absolute() ? fp : fs::path(dir) / fp).lexically_normal().string();
  };
  lab.handout = resolve("handout");
  lab.starter = resolve("starter");
  lab.solution = resolve("solution");
}

// functions[i], on top of the stack.
StudentFunction readFunction(const Reader& r, const Lab& lab, int i) {
  const std::string where = "functions[" + std::to_string(i) + "]";
  r.allowKeys(-1, where, {"name", "receives", "returns", "result", "points"});
  StudentFunction f;
  f.name = r.string(-1, "name", where, true);
  f.receives = r.string(-1, "receives", where, false);
  f.returns = r.string(-1, "returns", where, false);
  f.result = r.string(-1, "result", where, false);
  static const std::set<std::string> kinds{"number", "vector", "matrix", "table", "boolean", "string"};
  if (!f.result.empty() && !kinds.count(f.result))
    r.fail(where + ".result", "expected \"number\", \"vector\", \"matrix\", \"table\", \"boolean\" or \"string\", got \"" +
                                  f.result + "\"");
  f.points = r.number(-1, "points", where, false, -1);
  if (!std::regex_match(f.name, std::regex("[A-Za-z_][A-Za-z0-9_]*")))
    r.fail(where + ".name", "expected a Lua name, got \"" + f.name + "\"");
  for (const auto& g : lab.functions)
    if (g.name == f.name) r.fail(where + ".name", "'" + f.name + "' is declared twice");
  return f;
}

// An experiment's `uses` (the table on top of the stack, or nil): names of declared functions.
std::vector<std::string> readUses(const Reader& r, const Lab& lab, const std::string& where) {
  lua_State* L = r.L;
  std::vector<std::string> uses;
  if (r.field(-1, "uses") == LUA_TTABLE) {
    for (lua_Integer k = 1; k <= static_cast<lua_Integer>(lua_rawlen(L, -1)); ++k) {
      lua_rawgeti(L, -1, k);
      std::string name = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "";
      lua_pop(L, 1);
      bool known = std::any_of(lab.functions.begin(), lab.functions.end(),
                               [&](const StudentFunction& f) { return f.name == name; });
      if (!known) {
        std::vector<std::string> names;
        for (const auto& f : lab.functions) names.push_back(f.name);
        lua_pop(L, 1);
        r.fail(where + ".uses[" + std::to_string(k) + "]",
               "expected one of the declared functions (" + joinList(names) + "), got '" + name + "'");
      }
      uses.push_back(name);
    }
  } else if (!lua_isnil(L, -1)) {
    lua_pop(L, 1);
    r.fail(where + ".uses", "expected a list of function names");
  }
  lua_pop(L, 1);
  return uses;
}

// experiments[i], on top of the stack.
Experiment readExperiment(const Reader& r, const Lab& lab, int i) {
  const std::string where = "experiments[" + std::to_string(i) + "]";
  r.allowKeys(-1, where, {"name", "run", "params", "controller", "task", "uses", "seconds"});
  Experiment e;
  e.name = r.string(-1, "name", where, true);
  if (!std::regex_match(e.name, std::regex("[A-Za-z0-9_]+")))
    r.fail(where + ".name", "expected letters, digits and '_' only (it names files), got \"" + e.name + "\"");
  if (lab.experimentIndex(e.name) >= 0) r.fail(where + ".name", "'" + e.name + "' is declared twice");
  e.controller = r.string(-1, "controller", where, false);
  e.task = r.string(-1, "task", where, false);
  e.seconds = r.number(-1, "seconds", where, false, 0);
  if (e.seconds < 0) r.fail(where + ".seconds", "expected a number > 0");
  e.params = r.params(-1, where);
  e.uses = readUses(r, lab, where);
  e.runRef = r.function(-1, "run", where);
  return e;
}

// A check's experiment, by name: its index into lab.experiments.
int checkExperiment(const Reader& r, const Lab& lab, const Check& c, const std::string& where) {
  const int index = lab.experimentIndex(c.experiment);
  if (index < 0) {
    std::vector<std::string> names;
    for (const auto& e : lab.experiments) names.push_back(e.name);
    r.fail(where + ".experiment", "expected one of " + joinList(names) + ", got '" + c.experiment + "'");
  }
  return index;
}

// A check's params must be params of its experiment.
void checkParamsKnown(const Reader& r, const Lab& lab, const Check& c, const std::string& where) {
  const Json& known = lab.experiments[static_cast<std::size_t>(c.experimentIndex)].params;
  for (auto it = c.params.begin(); it != c.params.end(); ++it)
    if (!known.contains(it.key())) {
      std::vector<std::string> names;
      for (auto k = known.begin(); k != known.end(); ++k) names.push_back(k.key());
      r.fail(where + ".params." + it.key(), "not a param of experiment '" + c.experiment +
                                                "' (its params: " + (names.empty() ? "none" : joinList(names)) + ")");
    }
}

// checks[i], on top of the stack.
Check readCheck(const Reader& r, const Lab& lab, int i) {
  lua_State* L = r.L;
  const std::string where = "checks[" + std::to_string(i) + "]";
  r.allowKeys(-1, where, {"name", "experiment", "points", "visibility", "params", "tolerance",
                          "message", "check"});
  Check c;
  c.name = r.string(-1, "name", where, true);
  for (const auto& o : lab.checks)
    if (o.name == c.name) r.fail(where + ".name", "'" + c.name + "' is declared twice");
  c.experiment = r.string(-1, "experiment", where, true);
  c.experimentIndex = checkExperiment(r, lab, c, where);
  c.points = r.number(-1, "points", where, true, 0);
  if (c.points < 0) r.fail(where + ".points", "expected a number >= 0, got " + std::to_string(c.points));
  c.visibility = parseVisibility(r, r.string(-1, "visibility", where, false, "visible"), where);
  c.tolerance = r.number(-1, "tolerance", where, false, 0, &c.hasTolerance);
  c.message = r.string(-1, "message", where, false);
  c.params = r.params(-1, where);
  checkParamsKnown(r, lab, c, where);
  std::vector<std::string> parameters;
  bool vararg = false;
  c.checkRef = r.function(-1, "check", where, &parameters, &vararg);
  c.usesReference = checkUsesReference(parameters, vararg);
  lua_pushvalue(L, -1);
  c.tableRef = luaL_ref(L, LUA_REGISTRYINDEX);
  return c;
}

// osclab.lab.limits, when given: every limit a number > 0.
void readLimits(const Reader& r, int t, LabLimits& limits) {
  if (r.field(t, "limits") == LUA_TTABLE) {
    r.allowKeys(-1, "limits", {"seconds", "call_seconds", "memory_mb"});
    limits.seconds = r.number(-1, "seconds", "limits", false, limits.seconds);
    limits.callSeconds = r.number(-1, "call_seconds", "limits", false, limits.callSeconds);
    limits.memoryMb = r.number(-1, "memory_mb", "limits", false, limits.memoryMb);
    if (limits.seconds <= 0 || limits.callSeconds <= 0 || limits.memoryMb <= 0)
      r.fail("limits", "expected numbers > 0");
  } else if (!lua_isnil(r.L, -1)) {
    r.fail("osclab.lab.limits", "expected a table, got a " + r.typeOf(-1));
  }
  lua_pop(r.L, 1);
}

// equivalent_mutants[i], on top of the stack: a mutant the lab declares the same as the solution.
EquivalentMutant readEquivalentMutant(const Reader& r, int i) {
  EquivalentMutant e;
  e.where = "equivalent_mutants[" + std::to_string(i) + "]";
  r.allowKeys(-1, e.where, {"rule", "line", "mutant", "reason"});
  e.rule = r.string(-1, "rule", e.where, true);
  const auto& rules = mutationRules();
  if (std::find(rules.begin(), rules.end(), e.rule) == rules.end())
    r.fail(e.where + ".rule", "expected one of " + joinList(rules) + ", got '" + e.rule + "'");
  const double line = r.number(-1, "line", e.where, true, 0);
  if (line < 1 || line != std::floor(line))
    r.fail(e.where + ".line", "expected a line number of the reference solution (a whole number >= 1), got " +
                                  std::to_string(line));
  e.line = static_cast<int>(line);
  e.mutant = r.string(-1, "mutant", e.where, false);
  e.reason = r.string(-1, "reason", e.where, true);
  if (e.reason.find_first_not_of(" \t\n") == std::string::npos)
    r.fail(e.where + ".reason", "expected why the mutant computes the same as the solution, got an empty string");
  return e;
}

// osclab.lab.summary, when given: a reference to the function (LUA_NOREF without one).
int readSummary(const Reader& r, int t) {
  if (r.field(t, "summary") == LUA_TFUNCTION) return luaL_ref(r.L, LUA_REGISTRYINDEX);
  if (!lua_isnil(r.L, -1)) r.fail("osclab.lab.summary", "expected a function, got a " + r.typeOf(-1));
  lua_pop(r.L, 1);
  return LUA_NOREF;
}

}  // namespace

std::unique_ptr<Lab> Lab::load(const std::string& path, const std::vector<std::string>& labArguments,
                               const std::string& outputDirectory) {
  std::unique_ptr<Lab> lab(new Lab());
  lab->path_ = path;
  const std::string display = displayPath(path);
  const std::string script = readLabScript(path, display);
  lab->dir_ = fs::path(path).parent_path().string();
  if (lab->dir_.empty()) lab->dir_ = ".";
  lua_State* L = luaL_newstate();
  if (!L) throw LabError("cannot create a Lua state (out of memory)");
  lab->L_ = L;  // closed by ~Lab whatever fails from here on
  openLabState(L);
  setLabArguments(L, labArguments);
  lua::setOutputDirectory(L, outputDirectory.empty() ? "out/" + fs::path(path).stem().string() : outputDirectory);

  Reader r{L, display};
  runLabScript(r, path, script, labArguments);
  const int t = lua_gettop(L);
  readLabFields(r, t, lab->dir_, *lab);
  r.list(t, "functions", "osclab.lab.", true, [&](int i) { lab->functions.push_back(readFunction(r, *lab, i)); });
  r.list(t, "experiments", "osclab.lab.", true, [&](int i) { lab->experiments.push_back(readExperiment(r, *lab, i)); });
  if (lab->experiments.empty()) r.fail("osclab.lab.experiments", "expected at least one experiment");
  r.list(t, "checks", "osclab.lab.", false, [&](int i) { lab->checks.push_back(readCheck(r, *lab, i)); });
  readLimits(r, t, lab->limits);
  r.list(t, "equivalent_mutants", "osclab.lab.", false,
         [&](int i) { lab->equivalentMutants.push_back(readEquivalentMutant(r, i)); });
  lab->summaryRef = readSummary(r, t);

  checkDeclaredPoints(*lab, r);
  checkReferenceDefinesFunctions(*lab, r);
  lab->loadedFiles = filesLoadedBy(L);
  lua_settop(L, 0);
  return lab;
}

}  // namespace osclab::grader
