// The student's globals (see sandbox_core.hpp, docs/sandbox.md): the libraries offered, the
// functions replaced or wrapped, the metatables locked, and the absent libraries that stop the run
// with a message saying why. setupSandbox runs in each new state.
#include "grader/sandbox/sandbox_core.hpp"

namespace osclab::grader::sandbox {

// ---- Absent libraries: touching them stops the run with a message that says why -------------
constexpr const char* kAbsentGlobals[] = {"os",      "io",       "debug",          "package",
                                          "require", "dofile",   "loadfile",       "collectgarbage",
                                          "loadstring", "warn",  "module",         "setfenv",
                                          "getfenv", "newproxy", "jit",            "ffi"};

void markAbsent(lua_State* L, const std::string& what) {
  markStop(L, Abort::Forbidden,
           "forbidden: '" + what + "' is not available in the sandbox (student code gets no io, "
           "os, debug, package, require, dofile, loadfile, collectgarbage or string.dump)");
}

// __index of the globals table: nil for unknown names, a stop for the removed libraries.
int absentGlobal(lua_State* L) {
  if (lua_type(L, 2) == LUA_TSTRING) {
    const char* k = lua_tostring(L, 2);
    for (const char* name : kAbsentGlobals)
      if (std::strcmp(k, name) == 0) {
        markAbsent(L, name);
        raiseAbort(L, implOf(L));
      }
    // Strict globals: a misspelt name is an error at the student's line, not a silent nil.
    luaL_where(L, 1);  // level 1: the student function that read the global
    lua_pushfstring(L, "undefined global '%s'", k);
    lua_concat(L, 2);
    return lua_error(L);
  }
  return 0;
}

// __index of the string library table (and so of every string value): string.dump is absent.
int absentStringField(lua_State* L) {
  if (lua_type(L, 2) == LUA_TSTRING && std::strcmp(lua_tostring(L, 2), "dump") == 0) {
    markAbsent(L, "string.dump");
    raiseAbort(L, implOf(L));
  }
  return 0;
}

void setAbsentIndex(lua_State* L, int tableIdx, lua_CFunction index) {
  tableIdx = lua_absindex(L, tableIdx);
  lua_newtable(L);
  lua_pushcfunction(L, index);
  lua_setfield(L, -2, "__index");
  lua_pushliteral(L, "locked");
  lua_setfield(L, -2, "__metatable");
  lua_setmetatable(L, tableIdx);
}

// ---- Building the sandbox's globals -------------------------------------------------------
void wrapField(lua_State* L, int tableIdx, const char* name, lua_CFunction wrapper, int id) {
  tableIdx = lua_absindex(L, tableIdx);
  lua_getfield(L, tableIdx, name);
  int nup = 1;
  if (id >= 0) {
    lua_pushinteger(L, id);
    nup = 2;
  }
  lua_pushcclosure(L, wrapper, nup);
  lua_setfield(L, tableIdx, name);
}

void removeField(lua_State* L, int tableIdx, const char* name) {
  tableIdx = lua_absindex(L, tableIdx);
  lua_pushnil(L);
  lua_setfield(L, tableIdx, name);
}

// Locks the metatable of the value on top of the stack (getmetatable returns a marker string).
void lockMetatable(lua_State* L, const char* marker) {
  if (lua_getmetatable(L, -1)) {
    lua_pushstring(L, marker);
    lua_setfield(L, -2, "__metatable");
    lua_pop(L, 1);
  }
}

// Locks every metatable the host registered (luaL_newmetatable's convention: a table with a
// __name under a string key in the registry): vectors, matrices, matrix rows, contexts, and any
// type the bindings add later. Their metamethods are C functions that check their arguments'
// types; locked, they cannot be replaced, extended with a __gc or __close, or even read.
void lockRegisteredMetatables(lua_State* L) {
  lua_pushnil(L);
  while (lua_next(L, LUA_REGISTRYINDEX)) {
    if (lua_type(L, -2) == LUA_TSTRING && lua_type(L, -1) == LUA_TTABLE) {
      lua_pushliteral(L, "__name");
      const bool isMetatable = lua_rawget(L, -2) == LUA_TSTRING;
      lua_pop(L, 1);
      lua_pushliteral(L, "__metatable");
      const bool locked = lua_rawget(L, -2) != LUA_TNIL;
      lua_pop(L, 1);
      if (isMetatable && !locked) {
        lua_pushliteral(L, "__metatable");
        lua_pushliteral(L, "locked");
        lua_rawset(L, -3);
      }
    }
    lua_pop(L, 1);
  }
}


// The libraries the sandbox offers: base, string, table, math, utf8 and coroutine (no io, os,
// package, debug).
void openSafeLibraries(lua_State* L) {
  luaL_requiref(L, LUA_GNAME, luaopen_base, 1);
  lua_pop(L, 1);
  for (auto [name, open] : {std::pair{LUA_STRLIBNAME, luaopen_string},
                            std::pair{LUA_TABLIBNAME, luaopen_table},
                            std::pair{LUA_MATHLIBNAME, luaopen_math},
                            std::pair{LUA_UTF8LIBNAME, luaopen_utf8},
                            std::pair{LUA_COLIBNAME, luaopen_coroutine}}) {
    luaL_requiref(L, name, open, 1);
    lua_pop(L, 1);
  }
}

// A new table with weak keys and a locked metatable, kept in the registry under `key`.
void newWeakKeyRegistryTable(lua_State* L, const void* key) {
  lua_newtable(L);
  lua_createtable(L, 0, 2);
  lua_pushliteral(L, "k");
  lua_setfield(L, -2, "__mode");
  lua_pushliteral(L, "locked");
  lua_setfield(L, -2, "__metatable");
  lua_setmetatable(L, -2);
  lua_rawsetp(L, LUA_REGISTRYINDEX, key);
}

// The base library's functions the sandbox removes, replaces or wraps, with the registry tables
// the replacements keep their state in.
void sandboxBaseLibrary(lua_State* L, int G) {
  for (const char* name : {"dofile", "loadfile", "collectgarbage", "warn"}) removeField(L, G, name);
  lua_pushcfunction(L, sandboxPrint);
  lua_setfield(L, G, "print");
  lua_pushcfunction(L, sandboxLoad);
  lua_setfield(L, G, "load");
  lua_pushcfunction(L, sandboxTostring);
  lua_setfield(L, G, "tostring");
  lua_pushcfunction(L, sandboxPairs);
  lua_setfield(L, G, "pairs");
  lua_pushcfunction(L, sandboxNext);
  lua_setfield(L, G, "next");
  lua_newtable(L);  // next's ordered keys of the table last traversed
  lua_rawsetp(L, LUA_REGISTRYINDEX, &kNextKey);
  newWeakKeyRegistryTable(L, &kObjectIdsKey);  // tostring's numbers for objects: plain numbers as values
  lua_pushcfunction(L, sandboxSetmetatable);
  lua_setfield(L, G, "setmetatable");
  // The copies of students' metatables (see sandboxSetmetatable): weak keys, so a metatable no
  // longer used is collected with its copy (each copy refers only to its own key and to what
  // that key refers to, so the ephemeron table converges in one extra pass).
  newWeakKeyRegistryTable(L, &kCopiesKey);
  wrapField(L, G, "pcall", callOriginalThenRethrow);
  wrapField(L, G, "tonumber", sandboxScanning);
  wrapField(L, G, "xpcall", sandboxXpcall);
}

// string: no dump; rep, format and the pattern functions bounded; its metatable locked.
void sandboxStringLibrary(lua_State* L, int G) {
  lua_getfield(L, G, LUA_STRLIBNAME);
  removeField(L, -1, "dump");
  wrapField(L, -1, "rep", sandboxRep);
  wrapField(L, -1, "format", sandboxFormat);
  for (const char* name : {"byte", "char", "unpack"}) wrapField(L, -1, name, sandboxScanning);
  wrapField(L, -1, "find", sandboxPattern, kFind);
  wrapField(L, -1, "match", sandboxPattern, kMatch);
  wrapField(L, -1, "gmatch", sandboxPattern, kGmatch);
  wrapField(L, -1, "gsub", sandboxPattern, kGsub);
  setAbsentIndex(L, -1, absentStringField);
  lua_pop(L, 1);
  lua_pushliteral(L, "");
  lockMetatable(L, "the string metatable is locked in the sandbox");
  lua_pop(L, 1);
}

// table, math, utf8 and coroutine: bounded work per call, a fixed random seed, errors that
// stay uncatchable.
void sandboxOtherLibraries(lua_State* L, int G) {
  lua_getfield(L, G, LUA_TABLIBNAME);
  wrapField(L, -1, "insert", sandboxTable, kInsert);
  wrapField(L, -1, "remove", sandboxTable, kRemove);
  wrapField(L, -1, "move", sandboxTable, kMove);
  wrapField(L, -1, "concat", sandboxTable, kConcat);
  wrapField(L, -1, "sort", sandboxTable, kSort);
  wrapField(L, -1, "unpack", sandboxTable, kUnpack);
  lua_pop(L, 1);

  lua_getfield(L, G, LUA_MATHLIBNAME);
  wrapField(L, -1, "randomseed", sandboxRandomseed);
  lua_getfield(L, -1, "randomseed");
  lua_call(L, 0, 0);  // fixed seed
  lua_pop(L, 1);

  lua_getfield(L, G, LUA_UTF8LIBNAME);
  for (const char* name : {"len", "offset", "codepoint", "char"}) wrapField(L, -1, name, sandboxScanning);
  lua_pop(L, 1);

  lua_getfield(L, G, LUA_COLIBNAME);
  wrapField(L, -1, "resume", callOriginalThenRethrow);
  wrapField(L, -1, "close", callOriginalThenRethrow);
  lua_pop(L, 1);
}

int setupSandbox(lua_State* L) {
  openSafeLibraries(L);
  lua_pushglobaltable(L);
  const int G = lua_gettop(L);
  sandboxBaseLibrary(L, G);
  sandboxStringLibrary(L, G);
  sandboxOtherLibraries(L, G);
#ifndef OSCLAB_SANDBOX_NO_MATRICES
  lua::openMatrices(L);
  guardMatrices(L);
#endif
  lockRegisteredMetatables(L);
  setAbsentIndex(L, G, absentGlobal);
  lua_settop(L, 0);
  return 0;
}


}  // namespace osclab::grader::sandbox
