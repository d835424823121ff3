// osclab.labkit: the lab helper library, written in Lua (labkit.lua beside this file) and
// embedded at build time (CMake turns it into labkit_source.inc, a raw string).
#include <cstring>
#include <stdexcept>
#include <string>

#include "lua_bindings/osclab_lua.hpp"

extern "C" {
#include <lauxlib.h>
}

namespace osclab::lua {

namespace {
const char* const kLabkitSource =
#include "labkit_source.inc"
    ;
}  // namespace

void pushLabkit(lua_State* L) {
  // "=[osclab]": the traceback filter drops the frames of osclab's own Lua (grader/lab.cpp).
  if (luaL_loadbufferx(L, kLabkitSource, std::strlen(kLabkitSource), "=[osclab]", "t") != LUA_OK) {
    std::string error = lua_tostring(L, -1);
    lua_pop(L, 1);
    throw std::logic_error("osclab.labkit: " + error);
  }
  lua_call(L, 0, 1);
}

}  // namespace osclab::lua
