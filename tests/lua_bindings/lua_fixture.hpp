// A lab-script Lua state for tests: the whole osclab API opened, outputs under the test's folder.
// run() executes a snippet (chunk name "snippet", so messages read "snippet:LINE: ...") and
// throws std::runtime_error with the Lua error message; CHECK_THROWS_WITH can match it.
#pragma once

#include <stdexcept>
#include <string>

#include "engine/types.hpp"
#include "lua_bindings/osclab_lua.hpp"

extern "C" {
#include <lauxlib.h>
#include <lualib.h>
}

namespace osclab::test {

class LuaFixture {
 public:
  LuaFixture() : L(luaL_newstate()) {
    luaL_openlibs(L);
    lua::openOsclab(L);
    lua_pop(L, 1);
    lua::setOutputDirectory(L, OSCLAB_TEST_OUT);
  }
  ~LuaFixture() { lua_close(L); }
  LuaFixture(const LuaFixture&) = delete;
  LuaFixture& operator=(const LuaFixture&) = delete;

  /// Runs `code`, leaving its results on the stack (popped by the helpers below).
  void run(const std::string& code, int results = 0, const char* chunkName = "=snippet") {
    int top = lua_gettop(L);
    if (luaL_loadbuffer(L, code.data(), code.size(), chunkName) != LUA_OK || lua_pcall(L, 0, results, 0) != LUA_OK) {
      std::string msg = lua_tostring(L, -1) ? lua_tostring(L, -1) : "(non-string error)";
      lua_settop(L, top);
      throw std::runtime_error(msg);
    }
  }
  double number(const std::string& expr) {
    run("return " + expr, 1);
    if (!lua_isnumber(L, -1)) throw std::runtime_error(expr + " is not a number");
    double x = lua_tonumber(L, -1);
    lua_pop(L, 1);
    return x;
  }
  std::string string(const std::string& expr) {
    run("return " + expr, 1);
    std::string s = lua_tostring(L, -1) ? lua_tostring(L, -1) : "(not a string)";
    lua_pop(L, 1);
    return s;
  }
  bool boolean(const std::string& expr) {
    run("return " + expr, 1);
    bool b = lua_toboolean(L, -1);
    lua_pop(L, 1);
    return b;
  }
  Vec vector(const std::string& expr) {
    run("return " + expr, 1);
    if (!lua::isVector(L, -1)) throw std::runtime_error(expr + " is not a vector");
    Vec v = lua::checkVector(L, -1);
    lua_pop(L, 1);
    return v;
  }
  Mat matrix(const std::string& expr) {
    run("return " + expr, 1);
    if (!lua::isMatrix(L, -1)) throw std::runtime_error(expr + " is not a matrix");
    Mat m = lua::checkMatrix(L, -1);
    lua_pop(L, 1);
    return m;
  }
  void setVector(const char* name, const Vec& v) {
    lua::pushVector(L, v);
    lua_setglobal(L, name);
  }
  void setMatrix(const char* name, const Mat& m) {
    lua::pushMatrix(L, m);
    lua_setglobal(L, name);
  }

  lua_State* L;
};

}  // namespace osclab::test
