// osclab_lua_test SCRIPT.lua [--out DIR]: runs a Lua test script in a state with the whole osclab
// API opened (as a lab script gets it). Exit code 0 if the script ran to its end, 1 if it raised
// an error (printed as file:line: message with a traceback), 2 for bad usage.
#include <cstdio>
#include <cstring>
#include <string>

#include "lua_bindings/osclab_lua.hpp"

extern "C" {
#include <lauxlib.h>
#include <lualib.h>
}

static int traceback(lua_State* L) {
  const char* msg = lua_tostring(L, 1);
  luaL_traceback(L, L, msg ? msg : "(error object is not a string)", 1);
  return 1;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: osclab_lua_test SCRIPT.lua [--out DIR]\n");
    return 2;
  }
  std::string script = argv[1], out = "out";
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--out") && i + 1 < argc) {
      out = argv[++i];
    } else {
      std::fprintf(stderr, "osclab_lua_test: unknown argument '%s'\n", argv[i]);
      return 2;
    }
  }
  lua_State* L = luaL_newstate();
  luaL_openlibs(L);
  osclab::lua::openOsclab(L);
  lua_pop(L, 1);
  osclab::lua::setOutputDirectory(L, out);
  // Helpers next to the script can be require()d.
  std::string dir = script.substr(0, script.find_last_of('/') + 1);
  lua_getglobal(L, "package");
  lua_pushstring(L, (dir + "?.lua;" + dir + "../../docs/?.lua").c_str());
  lua_setfield(L, -2, "path");
  lua_pop(L, 1);
  lua_pushcfunction(L, traceback);
  int status = luaL_loadfile(L, script.c_str());
  if (status == LUA_OK) status = lua_pcall(L, 0, 0, -2);
  if (status != LUA_OK) {
    std::fprintf(stderr, "%s\n", lua_tostring(L, -1));
    lua_close(L);
    return 1;
  }
  lua_close(L);
  return 0;
}
