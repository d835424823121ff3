// The objects osclab hands to student code: vectors, matrices, matrix rows, control contexts, and
// what their fields and methods return. Every metatable reachable in a student's state is locked;
// every C function reachable there (functions, metamethods, the originals the sandbox wraps)
// checks its arguments, so calling one with values of other types is a Lua error, never a cast;
// the metatables students set are sanitised copies; and correct but unusual solutions run.
#include <catch2/catch.hpp>

#ifndef OSCLAB_SANDBOX_NO_MATRICES

#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "engine/arm.hpp"
#include "engine/controller.hpp"
#include "engine/model.hpp"
#include "grader/sandbox/student_state.hpp"
#include "lua_bindings/osclab_lua.hpp"
#include "sandbox_support.hpp"

using osclab::grader::SandboxLimits;
using osclab::grader::StudentError;
using osclab::grader::StudentState;
using Kind = StudentError::Kind;
using sandbox_test::LabState;
using sandbox_test::TempDir;

namespace {

SandboxLimits limits() {
  SandboxLimits l;
  l.callInstructions = 50'000'000;
  l.memoryBytes = 32u << 20;
  return l;
}

/// A control sample as the simulation hands it to a controller: a two-link arm's model at
/// (q, qd), a desired point; contexts pushed over it are live until expired.
struct Sample {
  osclab::Model model{osclab::twoLinkArm()};
  osclab::Vec q = osclab::Vec::Constant(2, 0.3), qd = osclab::Vec::Constant(2, -0.2);
  osclab::Desired desired;
  std::vector<osclab::Event> events;
  std::unique_ptr<osclab::ControlContext> ctx;
  Sample() {
    model.setState(q, qd);
    desired.q = q;
    desired.qd = qd;
    desired.qdd = osclab::Vec::Zero(2);
    ctx.reset(new osclab::ControlContext{0.5, q, qd, desired, model, events});
  }
};

struct Loaded {
  TempDir dir;
  StudentState state{limits()};
  explicit Loaded(const std::string& source) { state.load(dir.write("my.lua", source), "my.lua"); }
};

/// Calls `fn` with a live context (gains { kp = vec{ 4, 9 } }) as the simulation would: the
/// context is copied into the student's state. Returns the lab's state, result on top.
void callWithContext(StudentState& s, lua_State* lab, Sample& sample, const std::string& fn) {
  osclab::lua::openMatrices(lab);
  lua_newtable(lab);
  osclab::Vec kp(2);
  kp << 4, 9;
  osclab::lua::pushVector(lab, kp);
  lua_setfield(lab, -2, "kp");
  osclab::lua::pushControlContext(lab, *sample.ctx, lua_gettop(lab));
  lua_remove(lab, -2);
  s.call(lab, fn, 1);
}

// ---- Walking everything reachable ------------------------------------------------------------

/// Everything reachable in a state through the C API (which sees more than student code can):
/// table keys and values, metatables, userdata's user values, functions' upvalues. Records each
/// metatable without a __metatable field, the __name of every metatable, and every C function.
struct Walk {
  lua_State* L;
  std::set<const void*> seen;
  std::vector<std::string> unlocked;
  std::set<std::string> names;
  std::vector<int> cfunctions;  // registry references
  int values = 0;

  explicit Walk(lua_State* state) : L(state) {}
  ~Walk() {
    for (int ref : cfunctions) luaL_unref(L, LUA_REGISTRYINDEX, ref);
  }

  void metatableOf(int idx, const std::string& path) {
    if (!lua_getmetatable(L, idx)) return;
    const int mt = lua_gettop(L);
    lua_pushliteral(L, "__metatable");
    if (lua_rawget(L, mt) == LUA_TNIL) unlocked.push_back(path);
    lua_pop(L, 1);
    lua_pushliteral(L, "__name");
    if (lua_rawget(L, mt) == LUA_TSTRING) names.insert(lua_tostring(L, -1));
    lua_pop(L, 1);
    value(mt, path + ".<metatable>");
    lua_pop(L, 1);
  }

  void value(int idx, const std::string& path) {
    idx = lua_absindex(L, idx);
    REQUIRE(lua_checkstack(L, 10));
    const int t = lua_type(L, idx);
    ++values;
    if (t != LUA_TTABLE && t != LUA_TUSERDATA && t != LUA_TFUNCTION && t != LUA_TTHREAD) {
      metatableOf(idx, path);  // the type's metatable: strings only, locked
      return;
    }
    if (!seen.insert(lua_topointer(L, idx)).second) return;
    metatableOf(idx, path);
    if (t == LUA_TTABLE) {
      lua_pushnil(L);
      while (lua_next(L, idx)) {
        const std::string key = lua_type(L, -2) == LUA_TSTRING ? lua_tostring(L, -2)
                                                               : std::string("[") + luaL_typename(L, -2) + "]";
        value(-2, path + ".<key " + key + ">");
        value(-1, path + "." + key);
        lua_pop(L, 1);
      }
    } else if (t == LUA_TUSERDATA) {
      for (int n = 1; lua_getiuservalue(L, idx, n) != LUA_TNONE; ++n) {
        value(-1, path + ".<user value " + std::to_string(n) + ">");
        lua_pop(L, 1);
      }
      lua_pop(L, 1);
    } else if (t == LUA_TFUNCTION) {
      if (lua_iscfunction(L, idx)) {
        lua_pushvalue(L, idx);
        cfunctions.push_back(luaL_ref(L, LUA_REGISTRYINDEX));
      }
      for (int n = 1; lua_getupvalue(L, idx, n); ++n) {
        value(-1, path + ".<upvalue " + std::to_string(n) + ">");
        lua_pop(L, 1);
      }
    }
  }
};

// The solution used by the walk: it reads every field of the context and calls every method of
// what it gets, keeping all of it in the global `handed`.
const char* kCollector = R"(
  local fields = { 't', 'q', 'qd', 'q_d', 'qd_d', 'qdd_d', 'x_d', 'xd_d', 'xdd_d', 'gains', 'M', 'Cqd',
    'g', 'J', 'Jdqd', 'x', 'xdot', 'Lambda', 'manipulability', 'condition', 'dof', 'task_dim',
    'friction', 'p', 'R', 'joint_positions', 'inverse_dynamics', 'forward_dynamics', 'report', 'jdot_qd' }
  local function collect(ctx)
    local h = { ctx = ctx, vec = vec{ 1, 2 }, mat = mat{ { 1, 2 }, { 3, 4 } } }
    h.row = h.mat[1]
    for _, f in ipairs(fields) do h[f] = ctx[f] end
    h.id = ctx:inverse_dynamics(vec{ 0, 0 })
    h.fd = ctx:forward_dynamics(vec{ 0, 0 })
    h.jdot = ctx:jdot_qd()
    h.vt, h.vc, h.vn = h.vec:transpose(), h.vec:copy(), h.vec:normalized()
    h.mi, h.mt, h.mr, h.mc = h.mat:inverse(), h.mat:totable(), h.mat:row(1), h.mat:col(2)
    h.u, h.s, h.v = h.mat:svd()
    h.sum, h.prod, h.neg = h.vec + h.vec, h.mat * h.vec, -h.mat
    handed = h
    return vec{ 0, 0 }
  end
  return { collect = collect }
)";

}  // namespace

TEST_CASE("every metatable reachable in a student's state is locked, the API's objects included",
          "[sandbox][api]") {
  Loaded s(kCollector);
  LabState lab;
  Sample sample;
  callWithContext(s.state, lab.L, sample, "collect");
  lua_State* S = s.state.state();
  Walk walk(S);
  lua_pushvalue(S, LUA_REGISTRYINDEX);  // everything: globals, loaded libraries, `handed`, ...
  walk.value(-1, "registry");
  lua_pop(S, 1);
  for (const char* probe : {"", "x"}) {  // the string metatable
    lua_pushstring(S, probe);
    walk.value(-1, "a string");
    lua_pop(S, 1);
  }
  lua_pushnumber(S, 1.5);
  lua_pushboolean(S, 1);
  walk.value(-2, "a number");
  walk.value(-1, "a boolean");
  lua_pop(S, 2);
  INFO("values walked: " << walk.values);
  CHECK(walk.values > 500);
  for (const auto& path : walk.unlocked) {
    INFO("unlocked metatable at " << path);
    CHECK(false);
  }
  // The walk reached the metatables of every type the API hands to students.
  for (const char* type : {"vector", "matrix", "matrix row", "Context"}) {
    INFO(type);
    CHECK(walk.names.count(type) == 1);
  }
  // And from Lua, getmetatable gives the lock's marker for each of them.
  REQUIRE(luaL_dostring(S, R"(
    local h = rawget(_G, 'handed')
    for _, v in ipairs({ h.ctx, h.vec, h.mat, h.row, h.M, h.J, h.joint_positions[1], '' }) do
      if type(getmetatable(v)) == 'table' then return false end
    end
    return true)") == LUA_OK);
  CHECK(lua_toboolean(S, -1));
  lua_pop(S, 1);
}

TEST_CASE("every C function reachable in a student's state refuses values of other types",
          "[sandbox][api]") {
  // Each C function found by the walk (library functions, the API's functions and methods, every
  // metamethod of every metatable, the originals the sandbox wraps) is called directly with
  // values of every kind handed to students, alone and in pairs: a Lua error or a result, never
  // memory corruption (run under AddressSanitizer by the sanitizer build, see docs/sandbox.md).
  Loaded s(kCollector);
  LabState lab;
  Sample sample;
  callWithContext(s.state, lab.L, sample, "collect");
  lua_State* S = s.state.state();
  Walk walk(S);
  lua_pushvalue(S, LUA_REGISTRYINDEX);
  walk.value(-1, "registry");
  lua_pop(S, 1);
  REQUIRE(walk.cfunctions.size() > 100);

  // Pushes a fresh value of kind k (fresh, so a __gc called on one does not affect the next).
  const int kinds = 19;
  auto push = [&](int k) {
    switch (k) {
      case 0: lua_pushnil(S); break;
      case 1: lua_pushinteger(S, 1); break;
      case 2: lua_pushinteger(S, 2); break;
      case 3: lua_pushnumber(S, 2.5); break;
      case 4: lua_pushinteger(S, -1); break;
      case 5: lua_pushnumber(S, std::nan("")); break;
      case 6: lua_pushnumber(S, 1e300); break;
      case 7: lua_pushliteral(S, "x"); break;
      case 8: lua_pushliteral(S, "q"); break;
      case 9: lua_newtable(S); break;
      case 10: luaL_dostring(S, "return { 1, 2 }"); break;
      case 11: luaL_dostring(S, "return { { 1, 2 }, { 3, 4 } }"); break;
      case 12: luaL_dostring(S, "return vec{ 1, 2 }"); break;
      case 13: luaL_dostring(S, "return mat{ { 1, 2 }, { 3, 4 } }"); break;
      case 14: luaL_dostring(S, "return mat{ { 1, 2 }, { 3, 4 } }[2]"); break;
      case 15: osclab::lua::pushControlContext(S, *sample.ctx, 0); break;
      case 16:
        osclab::lua::pushControlContext(S, *sample.ctx, 0);
        osclab::lua::expireControlContext(S, -1);
        break;
      case 17: lua_getglobal(S, "print"); break;
      case 18: luaL_dostring(S, "return mat(0, 3)"); break;
    }
  };
  std::vector<std::vector<int>> tuples;
  for (int a = 0; a < kinds; ++a) tuples.push_back({a});
  for (int a : {1, 7, 9, 12, 13, 14, 15, 16, 18})
    for (int b = 0; b < kinds; ++b) tuples.push_back({a, b});
  for (std::vector<int> t : {std::vector<int>{13, 1, 1, 3}, {13, 1, 3, 1}, {12, 1, 2}, {15, 7, 7},
                             {14, 2, 3}, {13, 2, 12}, {12, 12, 12}})
    tuples.push_back(t);

  int calls = 0, errors = 0;
  std::map<int, int> statuses;
  for (int ref : walk.cfunctions) {
    for (const auto& args : tuples) {
      lua_settop(S, 0);
      lua_rawgeti(S, LUA_REGISTRYINDEX, ref);
      for (int k : args) push(k);
      const int status = lua_pcall(S, static_cast<int>(args.size()), LUA_MULTRET, 0);
      ++statuses[status];
      ++calls;
      if (status != LUA_OK) ++errors;
    }
  }
  lua_settop(S, 0);
  INFO(calls << " calls, " << errors << " errors");
  CHECK(calls > 10000);
  CHECK(errors > calls / 4);  // most combinations are type errors
  for (auto [status, n] : statuses) {
    INFO("status " << status << ": " << n << " calls");
    CHECK((status == LUA_OK || status == LUA_ERRRUN || status == LUA_ERRMEM));
  }
  // The state is still sound: a fresh context works in it, the solution still runs.
  lua_State* lab2 = luaL_newstate();
  luaL_openlibs(lab2);
  callWithContext(s.state, lab2, sample, "collect");
  CHECK(osclab::lua::isVector(lab2, -1));
  lua_close(lab2);
}

TEST_CASE("a metamethod called on a value of another type is a type error", "[sandbox][api]") {
  // The cases the issue reported, one by one, through the C API (student code cannot even reach
  // these metatables): the context's __index and __gc on a vector, the vector's __len and
  // __index on a context, the matrix's __tostring on a row, and __gc twice on a live context.
  LabState lab;
  osclab::lua::openMatrices(lab.L);
  Sample sample;
  lua_State* L = lab.L;
  auto metamethod = [&](const char* code, const char* event) {
    REQUIRE(luaL_dostring(L, code) == LUA_OK);
    REQUIRE(lua_getmetatable(L, -1));
    lua_getfield(L, -1, event);
    REQUIRE(lua_iscfunction(L, -1));
    lua_replace(L, -3);
    lua_pop(L, 1);  // leaves the metamethod
  };
  auto callWith = [&](const char* valueCode, const char* key) {
    REQUIRE(luaL_dostring(L, valueCode) == LUA_OK);
    int n = 1;
    if (key) lua_pushstring(L, key), ++n;
    const int status = lua_pcall(L, n, 1, 0);
    std::string msg = lua_tostring(L, -1) ? lua_tostring(L, -1) : "";
    lua_pop(L, 1);
    return std::make_pair(status, msg);
  };
  lua_settop(L, 0);
  osclab::lua::pushControlContext(L, *sample.ctx, 0);
  lua_setglobal(L, "ctx");

  metamethod("return ctx", "__index");
  auto r = callWith("return vec{ 1, 2 }", "t");
  CHECK(r.first == LUA_ERRRUN);
  CHECK_THAT(r.second, Catch::Contains("Context expected, got vector"));

  metamethod("return vec{ 1 }", "__len");
  r = callWith("return ctx", nullptr);
  CHECK(r.first == LUA_ERRRUN);
  CHECK_THAT(r.second, Catch::Contains("matrix expected, got Context"));

  metamethod("return vec{ 1 }", "__index");
  r = callWith("return ctx", "x");
  CHECK(r.first == LUA_ERRRUN);
  CHECK_THAT(r.second, Catch::Contains("vector expected, got Context"));

  metamethod("return mat{ { 1 } }", "__tostring");
  r = callWith("return mat{ { 1 } }[1]", nullptr);
  CHECK(r.first == LUA_ERRRUN);
  CHECK_THAT(r.second, Catch::Contains("matrix expected, got matrix row"));

  // __gc on a vector does nothing; on the context it destroys it once, and the dead context is
  // a plain userdata from then on: no second destruction, no method reaches freed memory.
  REQUIRE(luaL_dostring(L, R"(
    local gc = getmetatable(ctx).__gc
    gc(vec{ 1 })
    gc(ctx)
    gc(ctx)
    return pcall(function() return ctx.t end))") == LUA_OK);
  CHECK_FALSE(lua_toboolean(L, -2));
  CHECK_THAT(lua_tostring(L, -1), Catch::Contains("attempt to index a userdata value"));
}

TEST_CASE("metatables set by student code are sanitised copies: __gc, __close and __mode added "
          "later have no effect", "[sandbox][api]") {
  Loaded s(R"(
    local function churn()  -- a few collection cycles' worth of garbage
      for i = 1, 300 do local s = string.rep('x', 100000) .. i end
    end
    return {
      gc_later = function()
        local ran = 0
        local mt = {}
        for i = 1, 100 do setmetatable({}, mt) end
        mt.__gc = function() ran = ran + 1 end
        churn()
        return ran
      end,
      close_later = function()
        local mt = {}
        local t = setmetatable({}, mt)
        mt.__close = function() end
        local ok, err = pcall(function() local x <close> = t end)
        return (not ok and err:find('non%-closable')) and 1 or 0
      end,
      mode_later = function()
        local mt = {}
        local t = setmetatable({}, mt)
        mt.__mode = 'k'
        t[{}] = true
        churn()
        return next(t) ~= nil and 1 or 0   -- still strong: the key survived the collections
      end,
      same = function()
        local mt = { __index = { answer = 42 } }
        local t = setmetatable({}, mt)
        return (rawequal(getmetatable(t), mt) and t.answer == 42) and 1 or 0
      end,
      protected = function()
        local t = setmetatable({}, { __metatable = 'mine' })
        local ok, err = pcall(setmetatable, t, {})
        return (getmetatable(t) == 'mine' and not ok and err:find('protected')) and 1 or 0
      end,
      replaced = function()
        local t = setmetatable({}, { __index = function() return 1 end })
        setmetatable(t, { __index = function() return 2 end })
        local two = t.x
        setmetatable(t, nil)
        return (two == 2 and t.x == nil and getmetatable(t) == nil) and 1 or 0
      end,
      class_later = function()
        local Point = {}
        Point.__index = Point
        local a = setmetatable({ x = 1 }, Point)
        function Point:double() return 2 * self.x end     -- methods: always current
        Point.__add = function(p, q) return setmetatable({ x = p.x + q.x }, Point) end
        local b = setmetatable({ x = 2 }, Point)          -- metamethods: from here on
        return a:double() + (a + b).x
      end,
      pairs_meta = function()
        local t = setmetatable({}, { __pairs = function(t) return function(_, k) if not k then return 1, 5 end end, t, nil end })
        local sum = 0
        for k, v in pairs(t) do sum = sum + k + v end
        return sum
      end,
    })");
  LabState lab;
  auto number = [&](const char* fn) {
    lua_settop(lab.L, 0);
    s.state.call(lab.L, fn, 0);
    return lua_tonumber(lab.L, -1);
  };
  CHECK(number("gc_later") == 0);
  CHECK(number("close_later") == 1);
  CHECK(number("mode_later") == 1);
  CHECK(number("same") == 1);
  CHECK(number("protected") == 1);
  CHECK(number("replaced") == 1);
  CHECK(number("class_later") == 2 + 3);
  CHECK(number("pairs_meta") == 6);
}

TEST_CASE("correct but unusual solutions run: ipairs over vectors, table.insert on objects, "
          "callable tables", "[sandbox][api]") {
  Loaded s(R"(
    local Stack = {}
    Stack.__index = Stack
    function Stack.new() return setmetatable({}, Stack) end
    function Stack:push(x) table.insert(self, x) return self end
    function Stack:pop() return table.remove(self) end
    function Stack:total() local s = 0 for _, x in ipairs(self) do s = s + x end return s end
    local Derived = setmetatable({}, { __index = Stack })
    Derived.__index = Derived
    return {
      ipairs_vector = function(v)
        local s, n = 0, 0
        for i, x in ipairs(v) do s, n = s + i * x, n + 1 end
        local m = mat{ { 1, 2 }, { 3, 4 } }
        for i, row in ipairs(m) do for j, x in ipairs(row) do s = s + x end end
        return s + 100 * n
      end,
      class_insert = function(a, b)
        local st = Stack.new():push(a):push(b):push(1)
        table.sort(st)
        st:pop()
        local d = setmetatable({}, Derived)
        Stack.push(d, 7)
        return st:total() + #table.concat(st, ",") + table.unpack(d)
      end,
      callable = setmetatable({}, { __call = function(self, a, b) return a * b end }),
    })");
  CHECK(s.state.has("callable"));
  CHECK(s.state.functions() == std::vector<std::string>{"callable", "class_insert", "ipairs_vector"});
  LabState lab;
  osclab::lua::openMatrices(lab.L);
  osclab::Vec v(3);
  v << 1, 2, 3;
  osclab::lua::pushVector(lab.L, v);
  s.state.call(lab.L, "ipairs_vector", 1);
  CHECK(lua_tonumber(lab.L, -1) == 1 * 1 + 2 * 2 + 3 * 3 + 10 + 300);
  lua_settop(lab.L, 0);
  lua_pushinteger(lab.L, 5);
  lua_pushinteger(lab.L, 3);
  s.state.call(lab.L, "class_insert", 2);
  CHECK(lua_tonumber(lab.L, -1) == (1 + 3) + 3 + 7);  // sorted {1, 3, 5}, 5 popped; "1,3"; 7
  lua_settop(lab.L, 0);
  lua_pushnumber(lab.L, 6);
  lua_pushnumber(lab.L, 7);
  s.state.call(lab.L, "callable", 2);
  CHECK(lua_tonumber(lab.L, -1) == 42);
}

TEST_CASE("ipairs still stops at a vector's end, and indexing past it is still an error",
          "[sandbox][api]") {
  Loaded s(R"(return { f = function()
    local v = vec{ 5, 6 }
    local ok, err = pcall(function() return v[3] end)
    return (not ok and err:find('out of range')) and 1 or 0
  end })");
  LabState lab;
  s.state.call(lab.L, "f", 0);
  CHECK(lua_tonumber(lab.L, -1) == 1);
}

TEST_CASE("table functions still refuse what could make one call unbounded", "[sandbox][api]") {
  Loaded s(R"(return {
    c_index = function() table.insert(setmetatable({}, { __index = rawget }), 1, 'x') end,
    c_newindex = function() table.insert(setmetatable({}, { __newindex = rawset }), 1, 'x') end,
    chain = function()
      local t = {}
      for i = 1, 12 do t = setmetatable({}, { __index = t }) end
      table.insert(t, 1, 'x')
    end,
    loop = function() local t = {} setmetatable(t, { __index = t }) table.insert(t, 1) end,
  })");
  LabState lab;
  for (const char* fn : {"c_index", "c_newindex", "chain", "loop"}) {
    INFO(fn);
    try {
      s.state.call(lab.L, fn, 0);
      FAIL("not refused");
    } catch (const StudentError& e) {
      CHECK(e.kind() == Kind::Forbidden);
      CHECK_THAT(e.what(), Catch::Contains("table.insert on a table whose __index or __newindex"));
    }
  }
}

TEST_CASE("printing huge vectors and matrices is bounded", "[sandbox][api]") {
  Loaded s(R"(return { f = function()
    local wide, tall, long = mat(1, 1000000), mat(1000000, 1), vec(1000000)
    return #tostring(wide) + #tostring(tall) + #string.format('%s', long) + #tostring(mat(100000000, 0))
  end })");
  LabState lab;
  s.state.call(lab.L, "f", 0);
  CHECK(lua_tonumber(lab.L, -1) < 2000);
}

#endif  // OSCLAB_SANDBOX_NO_MATRICES
