// What the sandbox costs: a fresh StudentState with a small solution loaded, one call and close;
// one call into a loaded state (4 numbers in, a table of 2 out) against a bare lua_pcall; the
// count hook's overhead on a Lua loop; one runIsolated round trip; how fast Lua code of several
// kinds burns the instruction budget (units of work per CPU second under the hook: Lua
// instructions plus the C work charged as instructions, docs/sandbox.md; the CPU-time limits must
// stay far above what the budgets take). Prints microseconds.
// Run: build-<you>/tests/sandbox/bench_sandbox [repetitions]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <time.h>
#include <unistd.h>

extern "C" {
#include <lauxlib.h>
#include <lualib.h>
}

#include "grader/sandbox/student_state.hpp"
#include "grader/sandbox/worker.hpp"

using namespace osclab::grader;
using Clock = std::chrono::steady_clock;

namespace {

const char* kSolution =
    "local function controller(q1, q2, qd1, qd2)\n"
    "  local kp, kd = 100, 20\n"
    "  return { kp * (1 - q1) - kd * qd1, kp * (0.5 - q2) - kd * qd2 }\n"
    "end\n"
    "local function spin(n) local s = 0 for i = 1, n do s = s + i * 0.5 end return s end\n"
    "return { controller = controller, spin = spin }\n";

template <typename F>
double microsPer(int n, F&& f) {
  const auto t0 = Clock::now();
  for (int i = 0; i < n; ++i) f();
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / n;
}

double cpuNow() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Endless loops of several kinds, each stopped by the per-call budget.
const char* kLoops =
    "return {\n"
    "  arithmetic = function() local i = 0 while true do i = i + 1 end end,\n"
    "  calls = function() local function f() end while true do f() end end,\n"
    "  index_metamethod = function() local t = setmetatable({}, { __index = function() return 1 end })\n"
    "    local s = 0 while true do s = s + t.x end end,\n"
    "  vector_index = function() local v = vec{ 1, 2 } local s = 0 while true do s = s + v[1] end end,\n"
    "  vector_add = function() local v = vec{ 1, 2 } while true do v = v + v end end,\n"
    "  strings = function() local s while true do s = 'a' .. tostring(1) end end,\n"
    "  tables = function() while true do local t = { 1, 2, 3 } end end,\n"
    "  method_calls = function() local C = {} C.__index = C function C:f() return 1 end\n"
    "    local o = setmetatable({}, C) local s = 0 while true do s = s + o:f() end end,\n"
    "  products_7x7 = function() local A = mat.identity(7) while true do A = A * A end end,\n"
    "  index_chain_100 = function() local t = { x = 1 } for i = 1, 99 do t = setmetatable({}, { __index = t }) end\n"
    "    local s = 0 while true do s = s + t.x end end,\n"
    "  gsub_table = function() local t = setmetatable({}, { __index = { a = 'b' } }) local s = string.rep('a', 1000)\n"
    "    while true do s:gsub('.', t) end end,\n"
    "  pairs_7_keys = function() local t = { a = 1, b = 2, c = 3, d = 4, e = 5, f = 6, g = 7 }\n"
    "    local s = 0 while true do for k, v in pairs(t) do s = s + v end end end,\n"
    "}\n";

void push4(lua_State* L) {
  for (double x : {0.1, 0.2, 0.3, 0.4}) lua_pushnumber(L, x);
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 2000;
  const auto dir = std::filesystem::temp_directory_path() / ("osclab-bench-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "sol.lua").string();
  std::ofstream(path) << kSolution;

  lua_State* lab = luaL_newstate();
  luaL_openlibs(lab);

  // 1. Fresh sandboxed state + load + one call + close, against a bare state doing the same.
  const double fresh = microsPer(n, [&] {
    StudentState s;
    s.load(path, "sol.lua");
    push4(lab);
    s.call(lab, "controller", 4);
    lua_settop(lab, 0);
  });
  const double bare = microsPer(n, [&] {
    lua_State* L = luaL_newstate();
    luaL_openlibs(L);
    luaL_loadstring(L, kSolution);
    lua_pcall(L, 0, 1, 0);
    lua_getfield(L, -1, "controller");
    push4(L);
    lua_pcall(L, 4, 1, 0);
    lua_close(L);
  });

  // 2. One call into a loaded state: StudentState::call vs lua_pcall in a bare state.
  StudentState s;
  s.load(path, "sol.lua");
  lua_State* B = luaL_newstate();
  luaL_openlibs(B);
  luaL_loadstring(B, kSolution);
  lua_pcall(B, 0, 1, 0);
  const int table = lua_gettop(B);
  const int calls = n * 50;
  const double sandboxCall = microsPer(calls, [&] {
    push4(lab);
    s.call(lab, "controller", 4);
    lua_settop(lab, 0);
  });
  const double bareCall = microsPer(calls, [&] {
    lua_getfield(B, table, "controller");
    push4(B);
    lua_pcall(B, 4, 1, 0);
    lua_pop(B, 1);
  });

  // 3. The count hook on pure Lua work: spin(1e6) in the sandbox vs the bare state.
  const int reps = 20;
  const double hooked = microsPer(reps, [&] {
    lua_pushinteger(lab, 1000000);
    s.call(lab, "spin", 1);
    lua_settop(lab, 0);
  });
  const double unhooked = microsPer(reps, [&] {
    lua_getfield(B, table, "spin");
    lua_pushinteger(B, 1000000);
    lua_pcall(B, 1, 1, 0);
    lua_pop(B, 1);
  });

  // 4. runIsolated round trip with a trivial job, and with the fresh-state job inside.
  const int forks = std::max(1, n / 20);
  const double isolated = microsPer(forks, [&] { runIsolated([] { return std::string("x"); }); });
  const double isolatedCheck = microsPer(forks, [&] {
    runIsolated([&] {
      StudentState t;
      t.load(path, "sol.lua");
      lua_State* l = luaL_newstate();
      push4(l);
      t.call(l, "controller", 4);
      lua_close(l);
      return std::string("ok");
    });
  });

  // 5. Instructions per CPU second, per kind of code, until the per-call budget stops it.
  const std::string loops = (dir / "loops.lua").string();
  std::ofstream(loops) << kLoops;
  SandboxLimits budget;
  budget.callInstructions = 100'000'000;
  budget.callCpuSeconds = budget.callWallSeconds = 1000;
  std::string speeds;
  for (const char* kind : {"arithmetic", "calls", "index_metamethod", "vector_index", "vector_add",
                           "strings", "tables", "method_calls", "products_7x7", "index_chain_100", "gsub_table", "pairs_7_keys"}) {
    StudentState t(budget);
    t.load(loops, "loops.lua");
    const double c0 = cpuNow();
    try {
      t.call(lab, kind, 0);
    } catch (const StudentError&) {
    }
    char line[128];
    std::snprintf(line, sizeof line, "  %-17s %6.1f million units per CPU second\n", kind,
                  1e8 / (cpuNow() - c0) / 1e6);
    speeds += line;
  }

  std::printf("fresh StudentState + load + 1 call + close: %8.1f us  (bare lua_State: %.1f us)\n", fresh, bare);
  std::printf("one call (4 numbers in, table of 2 out):    %8.3f us  (bare lua_pcall: %.3f us)\n", sandboxCall, bareCall);
  std::printf("Lua loop of 1e6 iterations:                 %8.0f us  (no hook: %.0f us, overhead %.0f %%)\n",
              hooked, unhooked, 100.0 * (hooked / unhooked - 1));
  std::printf("runIsolated, trivial job:                   %8.0f us\n", isolated);
  std::printf("runIsolated, fresh state + load + 1 call:   %8.0f us\n", isolatedCheck);
  std::printf("Lua code under the hook until a budget of 1e8 units (instructions and charged C work) runs out:\n%s",
              speeds.c_str());
  lua_close(B);
  lua_close(lab);
  std::filesystem::remove_all(dir);
  return 0;
}
