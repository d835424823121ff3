// osclab_bench_lua: a computed-torque controller written in Lua against the built-in C++ one
// (docs/performance.md). Two-link arm, 10 s at 1 kHz along the same via points as osclab_bench,
// Kp 100, Kv 20, recording on, default integrator; both runs go through osclab.simulate in one
// lab-like Lua state (openOsclab). Prints CPU and wall us per control step, simulated s per CPU s,
// and the final-state difference between the two runs.
// Usage: osclab_bench_lua [--quick]   (--quick: 2 s runs)
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "lua_bindings/osclab_lua.hpp"

extern "C" {
#include <lauxlib.h>
#include <lualib.h>
}

namespace {

double clockSeconds(clockid_t id) {
  timespec ts;
  clock_gettime(id, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

const char* kScript = R"lua(
local D = ...
local arm = osclab.two_link_arm()
local path = osclab.via_points{ points = { {0.2, 0.4}, {1.2, -0.8}, {-0.3, 1.5}, {0.2, 0.4} },
                                times = { 0, 0.3 * D, 0.6 * D, 0.9 * D } }
local function computed_torque(ctx)
  local kp, kv = ctx.gains.kp, ctx.gains.kv
  return ctx.M * (ctx.qdd_d + kv * (ctx.qd_d - ctx.qd) + kp * (ctx.q_d - ctx.q)) + ctx.Cqd + ctx.g
end
local builtin = osclab.computed_torque{ kp = 100, kv = 20 }
local runs = {}
runs.lua = function(integrator)
  return osclab.simulate{ plant = arm, q0 = {0.2, 0.4}, duration = D, trajectory = path, integrator = integrator,
                          controller = computed_torque, gains = { kp = 100, kv = 20 } }
end
runs.cpp = function(integrator)
  return osclab.simulate{ plant = arm, q0 = {0.2, 0.4}, duration = D, trajectory = path, integrator = integrator,
                          controller = builtin }
end
runs.reference = function()
  return osclab.simulate{ plant = arm, q0 = {0.2, 0.4}, duration = D, trajectory = path,
                          integrator = "runge_kutta_feldberg", accuracy = 1e-12, max_step = 1e-4,
                          controller = builtin }
end
return runs
)lua";

struct Run {
  double cpu = 0, wall = 0;
  double q[2] = {0, 0}, qd[2] = {0, 0};
  int samples = 0;
  std::string label;
};

// Calls runs[name]() `repeats` times; keeps the best by process CPU time and the final state.
Run timedRun(lua_State* L, int runsIdx, const char* name, const char* integrator, int repeats) {
  Run best;
  for (int i = 0; i < repeats; ++i) {
    lua_getfield(L, runsIdx, name);
    lua_pushstring(L, integrator);
    const double c0 = clockSeconds(CLOCK_PROCESS_CPUTIME_ID), w0 = clockSeconds(CLOCK_MONOTONIC);
    if (lua_pcall(L, 1, 1, 0) != LUA_OK) {
      std::fprintf(stderr, "osclab_bench_lua: %s\n", lua_tostring(L, -1));
      std::exit(1);
    }
    const double cpu = clockSeconds(CLOCK_PROCESS_CPUTIME_ID) - c0, wall = clockSeconds(CLOCK_MONOTONIC) - w0;
    osclab::lua::LuaResult* r = osclab::lua::checkResult(L, -1);
    if (i == 0 || cpu < best.cpu) {
      best.cpu = cpu;
      best.wall = wall;
      best.samples = r->result.recording.matrix("tau").rows();
      best.label = r->label;
      for (int j = 0; j < 2; ++j) {
        best.q[j] = r->result.finalQ[j];
        best.qd[j] = r->result.finalQd[j];
      }
    }
    lua_pop(L, 1);
    lua_gc(L, LUA_GCCOLLECT);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  if (argc > 1 && !quick) {
    std::fprintf(stderr, "usage: osclab_bench_lua [--quick]\n");
    return 2;
  }
  const double duration = quick ? 2.0 : 10.0;
  const double steps = duration * 1000;
  lua_State* L = luaL_newstate();
  luaL_openlibs(L);
  osclab::lua::openOsclab(L);
  lua_pop(L, 1);
  if (luaL_loadbuffer(L, kScript, std::strlen(kScript), "=bench_lua") != LUA_OK) {
    std::fprintf(stderr, "osclab_bench_lua: %s\n", lua_tostring(L, -1));
    return 1;
  }
  lua_pushnumber(L, duration);
  if (lua_pcall(L, 1, 1, 0) != LUA_OK) {
    std::fprintf(stderr, "osclab_bench_lua: %s\n", lua_tostring(L, -1));
    return 1;
  }
  const int runsIdx = lua_gettop(L);
  const Run reference = timedRun(L, runsIdx, "reference", "", 1);
  auto error = [&](const Run& r) {
    double e = 0;
    for (int j = 0; j < 2; ++j) e = std::max({e, std::fabs(r.q[j] - reference.q[j]), std::fabs(r.qd[j] - reference.qd[j])});
    return e;
  };
  std::printf("osclab_bench_lua: best of 3 runs by process CPU time; wall time beside it\n");
  std::printf("\n== two-link arm, %g s at 1 kHz, computed torque (Kp 100, Kv 20), recording on, via osclab.simulate ==\n",
              duration);
  std::printf("reference: runge_kutta_feldberg, accuracy 1e-12, max_step 1e-4, C++ controller\n");
  for (const char* integrator : {"runge_kutta_merson", "runge_kutta4", "runge_kutta_nystrom4"}) {
    const Run cpp = timedRun(L, runsIdx, "cpp", integrator, 3);
    const Run lua = timedRun(L, runsIdx, "lua", integrator, 3);
    std::printf("\nintegrator = \"%s\"\n", integrator);
    std::printf("%-36s %10s %10s %10s %9s %11s  %s\n", "controller", "us/step", "wall us", "sim s/s", "samples",
                "final err", "label");
    auto row = [&](const char* what, const Run& r) {
      std::printf("%-36s %10.2f %10.2f %10.1f %9d %11.3g  %s\n", what, r.cpu / steps * 1e6, r.wall / steps * 1e6,
                  duration / r.cpu, r.samples, error(r), r.label.c_str());
    };
    row("built-in C++ osclab.computed_torque", cpp);
    row("Lua function(ctx) computed torque", lua);
    double diff = 0;
    for (int j = 0; j < 2; ++j)
      diff = std::max({diff, std::fabs(lua.q[j] - cpp.q[j]), std::fabs(lua.qd[j] - cpp.qd[j])});
    std::printf("Lua controller adds %.0f%% to the C++ run (CPU time); final-state difference max|q, qd| = %.3g\n",
                100 * (lua.cpu / cpp.cpu - 1), diff);
  }
  lua_close(L);
  return 0;
}
