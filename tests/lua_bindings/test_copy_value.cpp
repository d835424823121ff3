// copyValue: what crosses between a lab's state and a student's (numbers, strings, booleans,
// vectors, matrices, plain tables of them, and control contexts over the same sample).
#include <catch2/catch.hpp>

#include "lua_fixture.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using osclab::test::LuaFixture;
using osclab::test::WithinAbsMatrix;
using Catch::Matchers::Contains;

namespace {

/// A student-like state: only vec and mat (what the sandbox opens).
struct StudentLike {
  StudentLike() : L(luaL_newstate()) {
    luaL_openlibs(L);
    lua::openMatrices(L);
  }
  ~StudentLike() { lua_close(L); }
  lua_State* L;
};

lua_State* gTarget = nullptr;
int gDepth = 8, gItems = 100000;

/// copy(value): copies its argument into gTarget's stack (copyValue raises in the caller's state).
int copyToTarget(lua_State* L) {
  lua::copyValue(L, 1, gTarget, gDepth, gItems);
  return 0;
}

/// call_student(fname, arg): copies arg into gTarget, calls global fname there, copies the result back.
int callStudent(lua_State* L) {
  lua_State* S = gTarget;
  lua_getglobal(S, lua_tostring(L, 1));
  lua::copyValue(L, 2, S);
  if (lua_pcall(S, 1, 1, 0) != LUA_OK) {
    lua_pushstring(L, lua_tostring(S, -1));
    lua_pop(S, 1);
    return lua_error(L);
  }
  lua::copyValue(S, -1, L);
  lua_pop(S, 1);
  return 1;
}

}  // namespace

TEST_CASE("plain values, vectors and matrices cross between states", "[lua][copy]") {
  LuaFixture lab;
  StudentLike student;
  gTarget = student.L;
  gDepth = 8, gItems = 100000;
  lua_register(lab.L, "copy", copyToTarget);
  lab.run(R"(copy{ n = 3, x = 2.5, s = "text", b = true, list = {1, 2, {3}},
                   v = vec{1, 2}, m = mat{{1, 2}, {3, 4}}, [7] = "seven" })");
  lua_setglobal(student.L, "got");
  auto check = [&](const char* expr) {
    INFO(expr);
    REQUIRE(luaL_dostring(student.L, (std::string("return ") + expr).c_str()) == LUA_OK);
    CHECK(lua_toboolean(student.L, -1));
    lua_pop(student.L, 1);
  };
  check("math.type(got.n) == 'integer' and got.n == 3 and got.x == 2.5 and got.s == 'text' and got.b == true");
  check("got.list[3][1] == 3 and got[7] == 'seven'");
  check("vec.is_vector(got.v) and got.v == vec{1, 2} and mat.is_matrix(got.m) and got.m == mat{{1, 2}, {3, 4}}");
  // A copy: changing it does not change the lab's value.
  check("(function() got.v[1] = 99; return true end)()");
  CHECK(lab.number("(function() local v = vec{1, 2}; copy(v); return v[1] end)()") == 1);
  lua_settop(student.L, 0);
}

TEST_CASE("copyValue refuses what must not cross, with a Lua error in the source state", "[lua][copy][errors]") {
  LuaFixture lab;
  StudentLike student;
  gTarget = student.L;
  gDepth = 8, gItems = 100000;
  lua_register(lab.L, "copy", copyToTarget);
  CHECK_THROWS_WITH(lab.run("copy(print)"),
                    Contains("cannot copy a function between states (only numbers, strings, booleans, vectors, "
                             "matrices and plain tables)"));
  CHECK_THROWS_WITH(lab.run("copy{ arm = osclab.two_link_arm() }"), Contains("cannot copy a Arm between states"));
  CHECK_THROWS_WITH(lab.run("copy(setmetatable({}, { __index = function() end }))"),
                    Contains("cannot copy a table with a metatable between states"));
  CHECK_THROWS_WITH(lab.run("copy(coroutine.create(print))"), Contains("cannot copy a thread"));
  gDepth = 2;
  CHECK_THROWS_WITH(lab.run("copy{ { { 1 } } }"), Contains("value nested too deeply to copy between states (more than 2 levels)"));
  gDepth = 8, gItems = 10;
  CHECK_THROWS_WITH(lab.run("local t = {} for i = 1, 20 do t[i] = i end copy(t)"), Contains("value too large to copy"));
  // A self-referencing table hits the depth limit instead of looping.
  gItems = 100000;
  CHECK_THROWS_WITH(lab.run("local t = {}; t.t = t; copy(t)"), Contains("nested too deeply"));
  // The target's stack is left as it was after every refusal.
  CHECK(lua_gettop(student.L) == 0);
}

TEST_CASE("a control context crosses as a context over the same sample, and expires with it", "[lua][copy][context]") {
  LuaFixture lab;
  StudentLike student;
  gTarget = student.L;
  lua_register(lab.L, "call_student", callStudent);
  // The student's law, in its own state: joint computed torque from the copied context.
  REQUIRE(luaL_dostring(student.L, R"(
    function law(ctx)
      kept = ctx
      return ctx.M * (ctx.qdd_d + ctx.gains.kv * (ctx.qd_d - ctx.qd) + ctx.gains.kp * (ctx.q_d - ctx.q)) + ctx.Cqd + ctx.g
    end)") == LUA_OK);
  lab.run(R"(
    local arm = osclab.two_link_arm()
    local common = { plant = arm, duration = 0.5, trajectory = osclab.quintic{ from = {0, 0}, to = {0.5, 0.5}, duration = 0.4 } }
    via_student = osclab.simulate{ plant = arm, duration = 0.5, trajectory = common.trajectory,
      gains = { kp = 100, kv = 20 }, controller = function(ctx) return call_student("law", ctx) end }
    builtin = osclab.simulate{ plant = arm, duration = 0.5, trajectory = common.trajectory,
      controller = osclab.computed_torque{ kp = 100, kv = 20 } }
  )");
  CHECK_THAT(lab.matrix("via_student.tau"), WithinAbsMatrix(lab.matrix("builtin.tau"), 1e-12));
  // The student kept the context: reading it after the run is an error in the student's state.
  REQUIRE(luaL_dostring(student.L, "return kept.q") != LUA_OK);
  CHECK_THAT(std::string(lua_tostring(student.L, -1)), Contains("context used after its control sample"));
}
