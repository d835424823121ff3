// Work that Lua instructions do not show: C functions and metamethod chains that loop inside one
// call. Each is charged to the instruction budgets (docs/sandbox.md, "Work done in C"), and a
// call's CPU time is bounded even where nothing is charged. What decides is counted work: every
// verdict here is a budget's or a limit's, never a measured time.
#include <catch2/catch.hpp>

#include <string>

#include "grader/sandbox/student_state.hpp"
#include "grader/sandbox/worker.hpp"
#include "sandbox_support.hpp"

using osclab::grader::runIsolated;
using osclab::grader::SandboxLimits;
using osclab::grader::StudentError;
using osclab::grader::StudentState;
using osclab::grader::WorkerLimits;
using Kind = StudentError::Kind;
using Status = osclab::grader::WorkerOutcome::Status;
using sandbox_test::LabState;
using sandbox_test::TempDir;

namespace {

// Budgets small enough that charged work meets them in well under a second, and a CPU-time
// limit far above that (a budget of 2e7 is ~0.1 s of work): a call stopped by the CPU-time
// limit here means its work was not charged.
SandboxLimits chargedLimits() {
  SandboxLimits l;
  l.callInstructions = 20'000'000;
  l.runInstructions = 100'000'000;
  l.callCpuSeconds = 10;
  l.callWallSeconds = 100;
  l.memoryBytes = 64u << 20;
  return l;
}

struct Loaded {
  TempDir dir;
  StudentState state;
  explicit Loaded(const std::string& source, const SandboxLimits& limits = chargedLimits())
      : state(limits) {
    state.load(dir.write("my.lua", source), "my.lua");
  }
};

// Calls fn(n) and returns its number result, or throws what call throws.
double call(StudentState& s, const std::string& fn, double n = 0) {
  LabState lab;
  lua_pushnumber(lab.L, n);
  s.call(lab.L, fn, 1);
  REQUIRE(lua_type(lab.L, -1) == LUA_TNUMBER);
  return lua_tonumber(lab.L, -1);
}

template <typename F>
StudentError errorOf(F&& f) {
  try {
    f();
  } catch (const StudentError& e) {
    return e;
  }
  FAIL("no StudentError was thrown");
  return StudentError(Kind::Runtime, "");
}

void requireBudgetStop(const StudentError& e) {
  INFO(e.what());
  CHECK(e.kind() == Kind::Timeout);
  CHECK_THAT(e.what(), Catch::Contains("instruction budget"));
}

}  // namespace

TEST_CASE("C work inside one call is charged to the instruction budgets", "[sandbox][charged]") {
  // Each function loops over a call that does much C work in a few instructions; none of them
  // would meet a budget of 2e7 instructions by its instructions alone before the CPU-time limit
  // of 10 s.
  Loaded s(R"(
    local chain = {}
    for i = 1, 1990 do chain = setmetatable({}, { __index = chain }) end
    local empties = {}
    for i = 1, 1000000 do empties[i] = '' end
    return {
      gsubChain = function() local s = string.rep('a', 100000) while true do s:gsub('.', chain) end end,
      lookupChain = function() while true do local _ = chain.missing end end,
      concat = function() while true do table.concat(empties) end end,
      rep = function() while true do local _ = string.rep('x', 1 << 22) end end,
      pattern = function() local s = string.rep('a', 2000) while true do s:find('(%w+)=(%w+)') end end,
    })");
  for (const char* fn : {"gsubChain", "lookupChain", "concat", "rep", "pattern"}) {
    INFO(fn);
    requireBudgetStop(errorOf([&] { call(s.state, fn); }));
  }
}

#ifndef OSCLAB_SANDBOX_NO_MATRICES
TEST_CASE("vector and matrix work is charged: products, decompositions, reading entries",
          "[sandbox][charged]") {
  Loaded s(R"(return {
    products = function() local A = mat.ones(300, 300) while true do local _ = A * A end end,
    inverse = function() local A = mat.identity(150) while true do local _ = A:inverse() end end,
    equal = function() local v, w = vec.zeros(1000000), vec.zeros(1000000) while v == w do end end,
    dot = function() local v = vec.ones(1000000) while true do local _ = v:dot(v) end end,
  })");
  for (const char* fn : {"products", "inverse", "equal", "dot"}) {
    INFO(fn);
    requireBudgetStop(errorOf([&] { call(s.state, fn); }));
  }
}
#endif

TEST_CASE("a chain lookup costs four units per table it visits", "[sandbox][charged]") {
  // n lookups through a chain of k tables cost 4 n k units (plus a few instructions each): with
  // a budget of 2e7, 20000 lookups through 2000 tables (1.6e8) are stopped, through 1 table pass.
  Loaded s(R"(
    local function chain(k)
      local t = { found = 1 }
      for i = 2, k do t = setmetatable({}, { __index = t }) end
      return t
    end
    local long, short = chain(2000), chain(1)
    return {
      long = function(n) local s = 0 for i = 1, n do s = s + long.found end return s end,
      short = function(n) local s = 0 for i = 1, n do s = s + short.found end return s end,
    })");
  CHECK(call(s.state, "short", 20000) == 20000);
  requireBudgetStop(errorOf([&] { call(s.state, "long", 20000); }));
  // 2000 lookups through the long chain (1.6e7 units) fit; 3000 (2.4e7) do not.
  CHECK(call(s.state, "long", 2000) == 2000);
  requireBudgetStop(errorOf([&] { call(s.state, "long", 3000); }));
}

TEST_CASE("__index and __newindex chains behave as in Lua", "[sandbox][charged]") {
  Loaded s(R"(
    local Base = {} Base.__index = Base
    function Base.kind() return 'base' end
    function Base:name() return self.n end
    local Derived = setmetatable({}, Base) Derived.__index = Derived
    function Derived.kind() return 'derived' end
    return {
      run = function()
        local o = setmetatable({ n = 'x' }, Derived)
        assert(o:kind() == 'derived' and o:name() == 'x' and o.nothing == nil)
        -- __newindex to a table: the value lands there, not in the object
        local store = {}
        local p = setmetatable({}, { __newindex = store, __index = store })
        p.a = 1
        assert(rawget(p, 'a') == nil and store.a == 1 and p.a == 1)
        -- a chain of __newindex tables ending in a function
        local seen
        local last = setmetatable({}, { __newindex = function(t, k, v) seen = k .. '=' .. v end })
        local q = setmetatable({}, { __newindex = setmetatable({}, { __newindex = last }) })
        q.b = 2
        assert(seen == 'b=2')
        -- an existing key is assigned in place
        local r = setmetatable({ c = 1 }, { __newindex = store })
        r.c = 3
        assert(r.c == 3 and store.c == nil)
        -- gsub with a replacement table through a chain, false keeps the match
        local repl = setmetatable({ a = 'A' }, { __index = setmetatable({ b = false }, { __index = { c = 'C' } }) })
        assert(('abcd'):gsub('%a', repl) == 'AbCd')
        assert(('k=v'):gsub('(%w)=(%w)', { k = 'K' }) == 'K')
        -- a loop of __index tables is Lua's own error
        local x, y = {}, {}
        setmetatable(x, { __index = y }) setmetatable(y, { __index = x })
        local ok, err = pcall(function() return x.missing end)
        assert(not ok and err:find("'__index' chain too long; possibly a loop"), err)
        return 1
      end,
    })");
  CHECK(call(s.state, "run") == 1);
}

namespace {
// Test-only C functions put into a student's state: work with no Lua instruction, no charge.
int spinForever(lua_State*) {
  volatile unsigned long n = 0;
  for (;;) n = n + 1;
}
int allocateForever(lua_State* L) {
  for (;;) {
    lua_pushstring(L, "some bytes to allocate");
    lua_pushlstring(L, "and more bytes to allocate, again and again", 40);
    lua_concat(L, 2);
    lua_pop(L, 1);
  }
}
}  // namespace

TEST_CASE("the per-call CPU-time limit acts inside a C function that allocates", "[sandbox][charged]") {
  SandboxLimits l = chargedLimits();
  l.callInstructions = l.runInstructions = 1'000'000'000'000;  // so that only CPU time decides
  l.callCpuSeconds = 0.3;
  TempDir dir;
  StudentState s(l);
  lua_register(s.state(), "allocateForever", allocateForever);
  s.load(dir.write("my.lua", "return { f = function() allocateForever() end }"), "my.lua");
  auto e = errorOf([&] { call(s, "f"); });
  CHECK(e.kind() == Kind::Timeout);
  CHECK(std::string(e.what()) == "timeout: the call to 'f' used more than 0.3 s of CPU time (the "
                                 "per-call CPU-time limit)");
}

TEST_CASE("a C function looping without end ends the worker as a CPU-time timeout", "[sandbox][charged]") {
  // Nothing can unwind it: no instruction, no charge, no allocation. The worker has no RLIMIT_CPU
  // here and a kill timer of a minute: only the sandbox's CPU timer can end it as a CPU-time
  // limit (SIGXCPU), a second past the call's limit of 0.3 s.
  WorkerLimits w;
  w.cpuSeconds = 0;
  w.wallSeconds = 60;
  auto out = runIsolated([] {
    SandboxLimits l = chargedLimits();
    l.callCpuSeconds = 0.3;
    StudentState s(l);
    lua_register(s.state(), "spinForever", spinForever);
    s.loadSource("return { f = function() spinForever() end }", "my.lua");
    call(s, "f");
    return std::string("returned");
  }, w);
  INFO(out.statusName() << ": " << out.message);
  CHECK(out.status == Status::TimedOut);
  CHECK(out.cpuLimit);
}
