// Values crossing between the lab's state and the student's (see sandbox_core.hpp,
// docs/sandbox.md): only finite numbers, vectors, matrices and plain tables of them, their copy
// charged to the call and bounded by the memory limit.
#include "grader/sandbox/sandbox_core.hpp"

namespace osclab::grader::sandbox {

// ---- Crossing values -----------------------------------------------------------------------
#ifdef OSCLAB_SANDBOX_NO_MATRICES
// Plain values only (numbers, strings, booleans, nil, tables of these without metatables);
// errors are raised in `from`. Stand-in for lua::copyValue while the bindings are not built.
void copyPlain(lua_State* from, int idx, lua_State* to, int depth, int& items) {
  idx = lua_absindex(from, idx);
  if (++items > kMaxCopyItems)
    luaL_error(from, "value too large to cross (more than %d items)", kMaxCopyItems);
  if (!lua_checkstack(to, 4) || !lua_checkstack(from, 4)) luaL_error(from, "stack overflow");
  switch (lua_type(from, idx)) {
    case LUA_TNIL: lua_pushnil(to); break;
    case LUA_TBOOLEAN: lua_pushboolean(to, lua_toboolean(from, idx)); break;
    case LUA_TNUMBER:
      if (lua_isinteger(from, idx)) lua_pushinteger(to, lua_tointeger(from, idx));
      else lua_pushnumber(to, lua_tonumber(from, idx));
      break;
    case LUA_TSTRING: {
      std::size_t len = 0;
      const char* s = lua_tolstring(from, idx, &len);
      lua_pushlstring(to, s, len);
      break;
    }
    case LUA_TTABLE:
      if (depth >= kMaxCopyDepth) luaL_error(from, "table nested deeper than %d levels", kMaxCopyDepth);
      if (lua_getmetatable(from, idx)) luaL_error(from, "a table with a metatable cannot cross");
      lua_newtable(to);
      lua_pushnil(from);
      while (lua_next(from, idx)) {
        copyPlain(from, -2, to, depth + 1, items);
        copyPlain(from, -1, to, depth + 1, items);
        lua_rawset(to, -3);
        lua_pop(from, 1);
      }
      break;
    default:
      luaL_error(from, "a %s value cannot cross between the lab and the solution",
                 luaL_typename(from, idx));
  }
}
#endif

void copyAcross(lua_State* from, int idx, lua_State* to) {
#ifdef OSCLAB_SANDBOX_NO_MATRICES
  int items = 0;
  copyPlain(from, idx, to, 0, items);
#else
  lua::copyValue(from, idx, to, kMaxCopyDepth, kMaxCopyItems);
#endif
}

// What exportResult finds in a result before anything is copied back to the lab: the first
// problem in a fixed order of kinds (not the order pairs happens to visit), and what the copy
// will cost.
struct ResultCheck {
  bool notFinite = false, notData = false, tooManyStrings = false;
  std::size_t stringBytes = 0;  // all strings of the result (each reference counted)
  double copyBytes = 0;         // what the copy allocates in the lab's state (each reference)
};
constexpr std::size_t kMaxResultStringBytes = 1u << 20;  // all strings of one result together
constexpr double kCopyBytesPerEntry = 40;  // a table entry in the copy (key, value, node)

// Walks the value at idx (recursively through plain tables, vectors and matrices): every number
// must be finite, its strings must not add up to more than kMaxResultStringBytes (a result of
// tens of megabytes would land in the lab's state, which has no memory limit), and the copy it
// would make is counted, every reference as its own copy (which is what copyValue makes): a
// table of 200 references to one 50 MB matrix is a 10 GB copy. The walk stops once the copy is
// over `maxCopyBytes`, so it never scans more than that. Raw access only: no metamethod runs.
void checkResult(lua_State* L, int idx, int depth, double maxCopyBytes, ResultCheck& r) {
  if (r.copyBytes > maxCopyBytes) return;
  idx = lua_absindex(L, idx);
  switch (lua_type(L, idx)) {
    case LUA_TNUMBER:
      if (!lua_isinteger(L, idx) && !std::isfinite(lua_tonumber(L, idx))) r.notFinite = true;
      return;
    case LUA_TSTRING:
      r.stringBytes += lua_rawlen(L, idx);
      r.copyBytes += static_cast<double>(lua_rawlen(L, idx));
      if (r.stringBytes > kMaxResultStringBytes) r.tooManyStrings = true;
      return;
    case LUA_TTABLE: {
      if (depth > kMaxCopyDepth || !lua_checkstack(L, 4)) return;  // the copy refuses it
      lua_pushnil(L);
      while (lua_next(L, idx)) {
        r.copyBytes += kCopyBytesPerEntry;
        checkResult(L, -2, depth + 1, maxCopyBytes, r);
        checkResult(L, -1, depth + 1, maxCopyBytes, r);
        lua_pop(L, 1);
        if (r.copyBytes > maxCopyBytes) {
          lua_pop(L, 1);
          return;
        }
      }
      return;
    }
#ifndef OSCLAB_SANDBOX_NO_MATRICES
    case LUA_TUSERDATA: {  // vectors and matrices only: a context handed in does not go back
      lua::MatrixData* d = lua::testVector(L, idx);
      if (!d) d = lua::testMatrix(L, idx);
      if (!d) {
        r.notData = true;
        return;
      }
      r.copyBytes += 8.0 * static_cast<double>(d->rows) * static_cast<double>(d->cols);
      if (r.copyBytes <= maxCopyBytes && !d->map().allFinite()) r.notFinite = true;
      return;
    }
#endif
    default: return;
  }
}

// Protected in the student's state, still inside the call: [1] = lightuserdata(from), [2] = the
// result. A result whose copy would be larger than the memory limit is the solution's memory
// use ("memory limit", at its function), never the lab's; the copy's work is charged to the
// call's budgets (one unit per kBytesPerUnit bytes, as allocations are).
int exportResult(lua_State* S) {
  auto* from = static_cast<lua_State*>(lua_touserdata(S, 1));
  Impl* I = implOf(S);
  const double maxCopy = static_cast<double>(I->limits.memoryBytes);
  ResultCheck r;
  checkResult(S, 2, 0, maxCopy, r);
  if (r.copyBytes > maxCopy) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.3g", r.copyBytes);
    const std::string what = I->function ? "the call to '" + *I->function + "'" : "loading " + I->displayName;
    markStop(S, Abort::Memory,
             "memory limit: " + what + " returned a value whose copy would need " + buf +
                 " bytes, more than the " + std::to_string(I->limits.memoryBytes >> 20) +
                 " MiB the solution may use (the per-run memory limit; a value referenced "
                 "several times in a result is copied once per reference)");
    raiseAbort(S, I);
  }
  if (r.notData) {
    markStop(S, Abort::BadResult,
             "bad result: the solution returned an object of the API (a Context?); only numbers, "
             "strings, booleans, vectors, matrices and plain tables of them are results");
    raiseAbort(S, I);
  }
  if (r.notFinite) {
    markStop(S, Abort::BadResult,
             "bad result: the solution returned NaN or infinity where a finite number is needed");
    raiseAbort(S, I);
  }
  if (r.tooManyStrings) {
    markStop(S, Abort::BadResult, "bad result: the solution returned more than 1 MiB of strings");
    raiseAbort(S, I);
  }
  charge(S, r.copyBytes / kBytesPerUnit);
  copyAcross(S, 2, from);
  return 0;
}

// Protected in the lab's state: [1] = lightuserdata(student state), [2..] = the arguments.
int importArgs(lua_State* from) {
  auto* S = static_cast<lua_State*>(lua_touserdata(from, 1));
  const int n = lua_gettop(from);
  if (!lua_checkstack(S, n + 8)) luaL_error(from, "too many arguments for the solution");
  for (int i = 2; i <= n; ++i) copyAcross(from, i, S);
  return 0;
}


}  // namespace osclab::grader::sandbox
