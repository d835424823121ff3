// openOsclab, the output directory, and copyValue (what crosses between a lab's state and a
// student's).
#include "lua_bindings/osclab_lua.hpp"

#include <filesystem>

#include "lua_bindings/bindings.hpp"

namespace osclab::lua {

bool copyContext(lua_State* from, int idx, lua_State* to);  // wrap_context.cpp

namespace {

struct CopyBudget {
  int maxDepth;
  int itemsLeft;
};

void copyRecursive(lua_State* from, int idx, lua_State* to, int depth, CopyBudget& budget) {
  idx = lua_absindex(from, idx);
  if (--budget.itemsLeft < 0)
    throw LuaError(cat("value too large to copy between states (more than ", "the allowed number of entries)"));
  if (!lua_checkstack(to, 4) || !lua_checkstack(from, 4)) throw LuaError("stack overflow while copying a value");
  switch (lua_type(from, idx)) {
    case LUA_TNIL: lua_pushnil(to); return;
    case LUA_TBOOLEAN: lua_pushboolean(to, lua_toboolean(from, idx)); return;
    case LUA_TNUMBER:
      if (lua_isinteger(from, idx)) lua_pushinteger(to, lua_tointeger(from, idx));
      else lua_pushnumber(to, lua_tonumber(from, idx));
      return;
    case LUA_TSTRING: {
      size_t len = 0;
      const char* s = lua_tolstring(from, idx, &len);
      lua_pushlstring(to, s, len);
      return;
    }
    case LUA_TUSERDATA: {
      if (MatrixData* v = testVector(from, idx)) {
        pushVector(to, v->vec());
        return;
      }
      if (MatrixData* m = testMatrix(from, idx)) {
        pushMatrix(to, m->map());
        return;
      }
      if (copyContext(from, idx, to)) {
        if (depth >= budget.maxDepth) throw LuaError("value nested too deeply to copy between states");
        lua_getiuservalue(from, idx, 1);
        copyRecursive(from, -1, to, depth + 1, budget);
        if (from == to) lua_remove(from, -2);  // the original gains, below their copy
        else lua_pop(from, 1);
        lua_setiuservalue(to, -2, 1);
        return;
      }
      throw LuaError(cat("cannot copy a ", typeName(from, idx),
                         " between states (only numbers, strings, booleans, vectors, matrices and plain tables)"));
    }
    case LUA_TTABLE: {
      if (lua_getmetatable(from, idx)) {
        lua_pop(from, 1);
        throw LuaError("cannot copy a table with a metatable between states");
      }
      if (depth >= budget.maxDepth)
        throw LuaError(cat("value nested too deeply to copy between states (more than ", budget.maxDepth, " levels)"));
      lua_newtable(to);
      // Absolute indices: `from` and `to` may be the same state (a same-state copy).
      const int table = lua_gettop(to);
      lua_pushnil(from);
      while (lua_next(from, idx)) {
        const int value = lua_gettop(from), key = value - 1;
        copyRecursive(from, key, to, depth + 1, budget);
        copyRecursive(from, value, to, depth + 1, budget);
        lua_rawset(to, table);
        lua_pop(from, 1);
      }
      return;
    }
    default:
      throw LuaError(cat("cannot copy a ", typeName(from, idx),
                         " between states (only numbers, strings, booleans, vectors, matrices and plain tables)"));
  }
}

}  // namespace

void copyValueOrThrow(lua_State* from, int idx, lua_State* to, int maxDepth, int maxItems) {
  idx = lua_absindex(from, idx);
  int toTop = lua_gettop(to);
  try {
    CopyBudget budget{maxDepth, maxItems};
    copyRecursive(from, idx, to, 0, budget);
  } catch (...) {
    if (to != from) lua_settop(to, toTop);
    throw;
  }
}

void copyValue(lua_State* from, int idx, lua_State* to, int maxDepth, int maxItems) {
  idx = lua_absindex(from, idx);
  int toTop = lua_gettop(to), fromTop = lua_gettop(from);
  bool failed = false;
  try {
    CopyBudget budget{maxDepth, maxItems};
    copyRecursive(from, idx, to, 0, budget);
  } catch (const std::exception& e) {
    failed = true;
    if (to != from) lua_settop(to, toTop);
    lua_settop(from, fromTop);
    lua_pushstring(from, e.what());
  }
  if (failed) lua_error(from);
}

// ---- Output directory ------------------------------------------------------------------------

static const char kOutputDirKey = 0;  // registry key (its address)

void setOutputDirectory(lua_State* L, const std::string& dir) {
  lua_pushstring(L, dir.c_str());
  lua_rawsetp(L, LUA_REGISTRYINDEX, &kOutputDirKey);
}

std::string outputDirectory(lua_State* L) {
  std::string dir = "out";
  if (lua_rawgetp(L, LUA_REGISTRYINDEX, &kOutputDirKey) == LUA_TSTRING) dir = lua_tostring(L, -1);
  lua_pop(L, 1);
  return dir;
}

std::string outputPath(lua_State* L, const std::string& name) {
  namespace fs = std::filesystem;
  if (name.empty()) throw std::invalid_argument("output file name is empty");
  fs::path p(name);
  if (p.is_relative()) p = fs::path(outputDirectory(L)) / p;
  std::error_code ec;
  if (p.has_parent_path()) {
    fs::create_directories(p.parent_path(), ec);
    if (ec) throw std::runtime_error(cat("cannot create folder '", p.parent_path().string(), "': ", ec.message()));
  }
  return p.string();
}

// ---- Opening the API -------------------------------------------------------------------------

int openOsclab(lua_State* L) {
  registerMatrices(L);
  registerContext(L);
  lua_newtable(L);
  registerArms(L);
  registerTrajectories(L);
  registerControllers(L);
  registerSimulation(L);
  lua_getglobal(L, "vec");
  lua_setfield(L, -2, "vec");
  lua_getglobal(L, "mat");
  lua_setfield(L, -2, "mat");
  lua_pushstring(L, OSCLAB_VERSION);
  lua_setfield(L, -2, "version");
#ifdef OSCLAB_HAVE_PLOTS
  openPlots(L);
#endif
  lua_pushvalue(L, -1);
  lua_setglobal(L, "osclab");
  // In package.loaded too: require "osclab" works, and lauxlib names functions called through
  // pcall "osclab.simulate" in its messages.
  luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
  lua_pushvalue(L, -2);
  lua_setfield(L, -2, "osclab");
  lua_pop(L, 1);
  return 1;
}

}  // namespace osclab::lua
