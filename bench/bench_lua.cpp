// osclab_bench_lua: a computed-torque controller written in Lua against the built-in C++ one
// (docs/performance.md). The two-link and the spatial arm, 10 s at 1 kHz along the via points of
// osclab_bench, Kp 100, Kv 20, recording on, for each integrator a lab would choose; and the
// 7-joint Panda under operational space control of its 6-D pose (F = Lambda F* + mu + p with a
// null-space posture) along a pose path, written in Lua against the built-in one. Every run
// goes through osclab.simulate in one lab-like Lua state (openOsclab). Prints CPU and wall us per
// control step, simulated s per CPU s, the final-state error against a reference run (RK
// Feldberg, accuracy 1e-12, steps <= 0.1 ms) and the difference between the Lua and C++ runs.
// Usage: osclab_bench_lua [--quick]   (--quick: 2 s runs)
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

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

// Returns the runs of one arm: runs.lua(integrator), runs.cpp(integrator), runs.reference().
const char* kScript = R"lua(
local D, which = ...
local arm, a, b, c
if which == "two_link" then
  arm = osclab.two_link_arm()
  a, b, c = {0.2, 0.4}, {1.2, -0.8}, {-0.3, 1.5}
else  -- the spatial arm: home -> ready -> ready turned and raised -> home, as in osclab_bench
  arm = osclab.spatial_arm()
  a, b, c = {}, {}, {}
  for i = 1, arm.dof do
    a[i], b[i] = arm:pose("home")[i], arm:pose("ready")[i]
    c[i] = b[i]
  end
  c[1], c[3] = -0.8, 1.0
end
local path = osclab.via_points{ points = { a, b, c, a }, times = { 0, 0.3 * D, 0.6 * D, 0.9 * D } }
local function computed_torque(ctx)
  local kp, kv = ctx.gains.kp, ctx.gains.kv
  return ctx.M * (ctx.qdd_d + kv * (ctx.qd_d - ctx.qd) + kp * (ctx.q_d - ctx.q)) + ctx.Cqd + ctx.g
end
local builtin = osclab.computed_torque{ kp = 100, kv = 20 }
local runs = {}
runs.lua = function(integrator)
  return osclab.simulate{ plant = arm, q0 = a, duration = D, trajectory = path, integrator = integrator,
                          controller = computed_torque, gains = { kp = 100, kv = 20 } }
end
runs.cpp = function(integrator)
  return osclab.simulate{ plant = arm, q0 = a, duration = D, trajectory = path, integrator = integrator,
                          controller = builtin }
end
runs.reference = function()
  return osclab.simulate{ plant = arm, q0 = a, duration = D, trajectory = path,
                          integrator = "runge_kutta_feldberg", accuracy = 1e-12, max_step = 1e-4,
                          controller = builtin }
end
return runs
)lua";

// The Panda's runs, with the same three entries. The Lua law is the built-in one's equation:
// F = Lambda (xdd_d + Kv (xd_d - xdot) + Kp e - Jdot qd) + Jbar^T (C qd + g), e's angular rows the
// rotation vector log(R_d R^T); tau = J^T F + N^T (C qd + g + M (Kp0 (q0 - q) - Kv0 qd)).
const char* kPandaScript = R"lua(
local D = ...
local arm = osclab.panda_arm()
local q0 = arm:pose("ready")
local m0 = arm:model(q0)
local x0, R0 = m0.x, m0.R
local line = osclab.straight_line{ from = {x0[1], x0[2], x0[3]}, to = {x0[1] + 0.1, x0[2] - 0.1, x0[3] + 0.05},
                                   duration = 0.5 * D }
local path = osclab.pose_trajectory{ path = line, from = R0, to = osclab.exp_map{0.2, -0.3, 0.2} * R0,
                                     duration = 0.5 * D }
local kp, kv, kp0, kv0 = 100, 20, 25, 10
local function osc(ctx)
  local x, xd = ctx.x, ctx.x_d
  local eo = osclab.orientation_error(osclab.exp_map{xd[4], xd[5], xd[6]}, ctx.R)
  local e = vec{xd[1] - x[1], xd[2] - x[2], xd[3] - x[3], eo[1], eo[2], eo[3]}
  local Lambda, Jt = ctx.Lambda, ctx.J:transpose()
  local JbarT = (ctx.M:inverse() * Jt * Lambda):transpose()
  local F = Lambda * (ctx.xdd_d + kv * (ctx.xd_d - ctx.xdot) + kp * e - ctx.Jdqd) + JbarT * (ctx.Cqd + ctx.g)
  local tau0 = ctx.Cqd + ctx.g + ctx.M * (kp0 * (q0 - ctx.q) - kv0 * ctx.qd)
  return Jt * F + (mat.identity(7) - Jt * JbarT) * tau0
end
local builtin = osclab.cartesian_computed_torque{ kp = kp, kv = kv, posture = q0, posture_kp = kp0, posture_kv = kv0 }
local function run(controller, integrator, extra)
  local o = { plant = arm, q0 = q0, duration = D, trajectory = path, integrator = integrator, controller = controller }
  for k, v in pairs(extra or {}) do o[k] = v end
  return osclab.simulate(o)
end
return {
  lua = function(integrator) return run(osc, integrator) end,
  cpp = function(integrator) return run(builtin, integrator) end,
  reference = function() return run(builtin, "runge_kutta_feldberg", { accuracy = 1e-12, max_step = 1e-4 }) end,
}
)lua";

struct Run {
  double cpu = 0, wall = 0;
  std::vector<double> q, qd;
  int samples = 0;
  std::string label;
};

[[noreturn]] void die(lua_State* L) {
  std::fprintf(stderr, "osclab_bench_lua: %s\n", lua_tostring(L, -1));
  std::exit(1);
}

// Calls runs[name](integrator) `repeats` times; keeps the best by process CPU time and the final state.
Run timedRun(lua_State* L, int runsIdx, const char* name, const char* integrator, int repeats) {
  Run best;
  for (int i = 0; i < repeats; ++i) {
    lua_getfield(L, runsIdx, name);
    lua_pushstring(L, integrator);
    const double c0 = clockSeconds(CLOCK_PROCESS_CPUTIME_ID), w0 = clockSeconds(CLOCK_MONOTONIC);
    if (lua_pcall(L, 1, 1, 0) != LUA_OK) die(L);
    const double cpu = clockSeconds(CLOCK_PROCESS_CPUTIME_ID) - c0, wall = clockSeconds(CLOCK_MONOTONIC) - w0;
    osclab::lua::LuaResult* r = osclab::lua::checkResult(L, -1);
    if (i == 0 || cpu < best.cpu) {
      best.cpu = cpu;
      best.wall = wall;
      best.samples = r->result.recording.matrix("tau").rows();
      best.label = r->label;
      const auto& fq = r->result.finalQ;
      const auto& fqd = r->result.finalQd;
      best.q.assign(fq.data(), fq.data() + fq.size());
      best.qd.assign(fqd.data(), fqd.data() + fqd.size());
    }
    lua_pop(L, 1);
    lua_gc(L, LUA_GCCOLLECT);
  }
  return best;
}

/// max |q, qd| difference of two final states.
double difference(const Run& a, const Run& b) {
  double d = 0;
  for (size_t j = 0; j < a.q.size(); ++j) d = std::max({d, std::fabs(a.q[j] - b.q[j]), std::fabs(a.qd[j] - b.qd[j])});
  return d;
}

/// Runs `script` (duration, which) for its runs table, and prints the table of its runs.
void benchArm(lua_State* L, const char* script, const char* which, const char* controller, double duration) {
  const double steps = duration * 1000;
  if (luaL_loadbuffer(L, script, std::strlen(script), "=bench_lua") != LUA_OK) die(L);
  lua_pushnumber(L, duration);
  lua_pushstring(L, which);
  if (lua_pcall(L, 2, 1, 0) != LUA_OK) die(L);
  const int runsIdx = lua_gettop(L);
  const Run reference = timedRun(L, runsIdx, "reference", "", 1);
  std::printf("\n== %s arm, %g s at 1 kHz, %s, recording on, via osclab.simulate ==\n", which, duration, controller);
  std::printf("reference: runge_kutta_feldberg, accuracy 1e-12, max_step 1e-4, C++ controller\n");
  std::printf("%-22s %-10s %10s %10s %10s %9s %11s\n", "integrator", "controller", "us/step", "wall us", "sim s/s",
              "samples", "final err");
  for (const char* integrator : {"runge_kutta_merson", "runge_kutta4", "runge_kutta_nystrom4"}) {
    const Run cpp = timedRun(L, runsIdx, "cpp", integrator, 3);
    const Run lua = timedRun(L, runsIdx, "lua", integrator, 3);
    auto row = [&](const char* what, const Run& r) {
      std::printf("%-22s %-10s %10.2f %10.2f %10.1f %9d %11.3g\n", integrator, what, r.cpu / steps * 1e6,
                  r.wall / steps * 1e6, duration / r.cpu, r.samples, difference(r, reference));
    };
    row("C++", cpp);
    row("Lua", lua);
    std::printf("%-22s Lua adds %.0f%% to the C++ run (CPU time); Lua - C++ final state: %.3g\n", "",
                100 * (lua.cpu / cpp.cpu - 1), difference(lua, cpp));
  }
  lua_pop(L, 1);
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  if (argc > 1 && !quick) {
    std::fprintf(stderr, "usage: osclab_bench_lua [--quick]\n");
    return 2;
  }
  const double duration = quick ? 2.0 : 10.0;
  lua_State* L = luaL_newstate();
  luaL_openlibs(L);
  osclab::lua::openOsclab(L);
  lua_pop(L, 1);
  std::printf("osclab_bench_lua: best of 3 runs by process CPU time; wall time beside it\n");
  std::printf("C++ = the built-in osclab.computed_torque{kp = 100, kv = 20}; Lua = function(ctx) returning\n"
              "ctx.M * (ctx.qdd_d + kv * (ctx.qd_d - ctx.qd) + kp * (ctx.q_d - ctx.q)) + ctx.Cqd + ctx.g\n");
  const char* ct = "computed torque (Kp 100, Kv 20)";
  benchArm(L, kScript, "two_link", ct, duration);
  benchArm(L, kScript, "spatial", ct, duration);
  std::printf("\nPanda: C++ = the built-in osclab.cartesian_computed_torque{kp = 100, kv = 20, posture = ready, ...};\n"
              "Lua = the same law as a Lua function over ctx.Lambda, ctx.J, ctx.M, ctx.R (kPandaScript)\n");
  benchArm(L, kPandaScript, "panda (7 joints)",
           "operational space control of the pose (Kp 100, Kv 20, posture Kp0 25, Kv0 10) along a line with a slerp",
           duration);
  lua_close(L);
  return 0;
}
