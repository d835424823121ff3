// Every error the bindings raise, by its message: lauxlib's form ("bad argument #1 to 'simulate'
// (...)"), the option or field named, what was expected and what was found, the script's line;
// and no C++ exception ever leaves a bound function.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "lua_fixture.hpp"

using osclab::test::LuaFixture;
using Catch::Matchers::Contains;
using Catch::Matchers::EndsWith;
using Catch::Matchers::StartsWith;

TEST_CASE("option tables reject unknown keys, listing the valid ones", "[lua][errors]") {
  LuaFixture lua;
  lua.run("arm = osclab.two_link_arm(); ct = osclab.computed_torque{ kp = 100, kv = 20 }");
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, durration = 1 }"),
                    "snippet:1: bad argument #1 to 'simulate' (unknown option 'durration'; did you mean "
                    "'duration'?; valid options: plant, controller, model, trajectory, q0, qd0, duration, rate, "
                    "integrator, accuracy, torque_limit, noise, delay, disturbance, gains, label, record, "
                    "max_joint_speed, max_joint_angle, max_step)");
  CHECK_THROWS_WITH(lua.run("osclab.computed_torque{ kp = 100, kd = 20 }"),
                    "snippet:1: bad argument #1 to 'computed_torque' (unknown option 'kd'; did you mean 'kp' or "
                    "'kv'?; valid options: kp, kv)");
  CHECK_THROWS_WITH(lua.run("osclab.two_link_arm{ lenght = 1 }"),
                    StartsWith("snippet:1: bad argument #1 to 'two_link_arm' (unknown option 'lenght'; valid "
                               "options: masses, l1, l2,"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, noise = { q_sdt = 1 } }"),
                    "snippet:1: bad argument #1 to 'simulate' (option 'noise': unknown field 'q_sdt'; did you "
                    "mean 'q_std'?; valid fields: q_std, qd_std, seed)");
  CHECK_THROWS_WITH(lua.run("osclab.inverse_jacobian{ kp = 1, kv = 1, singularity = { methd = 'none' } }"),
                    Contains("(option 'singularity': unknown field 'methd'; did you mean 'method'?; valid fields: "
                             "method, max_damping, threshold, eigenvalue_floor, max_condition)"));
  CHECK_THROWS_WITH(lua.run("osclab.arm{ links = { { length = 1, mass = 1, mas = 2 } } }"),
                    Contains("(links[1]: unknown field 'mas'; did you mean 'mass'?"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ arm, ct }"),
                    StartsWith("snippet:1: bad argument #1 to 'simulate' (unknown option positional value #1; "
                               "valid options: plant,"));
  CHECK_THROWS_WITH(lua.run("arm:with{ link = 1, mass_scael = 2 }"),
                    Contains("bad argument #1 to 'with' (unknown option 'mass_scael'; did you mean 'mass_scale'?"));
}

TEST_CASE("missing, mistyped and out-of-range options name the option", "[lua][errors]") {
  LuaFixture lua;
  lua.run("arm = osclab.two_link_arm(); ct = osclab.computed_torque{ kp = 100, kv = 20 }");
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ controller = ct }"),
                    "snippet:1: bad argument #1 to 'simulate' (missing option 'plant' (an Arm or a SpringMassDamper))");
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm }"),
                    Contains("(missing option 'controller' (a built-in controller or a function(ctx) returning torques))"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = 5, controller = ct }"),
                    Contains("(option 'plant': Arm or SpringMassDamper expected, got number)"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = 'ct' }"),
                    Contains("(option 'controller': Controller or function(ctx) expected, got string)"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, trajectory = {1, 2} }"),
                    Contains("(option 'trajectory': Trajectory expected (osclab.set_point{...}, osclab.quintic{...}, "
                             "...; or one written in Lua: a function(t) returning position, velocity, acceleration, "
                             "or a table { at = function(t) ... end, dim = ... }), got table)"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, duration = '1' }"),
                    Contains("(option 'duration': number expected, got string)"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, duration = -1 }"),
                    Contains("(option 'duration': must be finite and > 0, got -1)"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, q0 = {1, 2, 3} }"),
                    Contains("(option 'q0': expected 2 values (the plant's joints), got 3)"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, q0 = 'elbow_sideways' }"),
                    Contains("(option 'q0': the plant 'two_link' has no pose 'elbow_sideways' (poses: elbow_down, "
                             "elbow_up, zero))"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, integrator = 'rk4' }"),
                    Contains("(option 'integrator': unknown value 'rk4'; expected one of: runge_kutta_merson, "
                             "runge_kutta4, runge_kutta_nystrom4, runge_kutta_feldberg, runge_kutta3, "
                             "semi_explicit_euler2, explicit_euler)"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, max_step = 0 }"),
                    Contains("option 'max_step'"));
  // The result names the integrator that ran: the default, or the one asked for.
  lua.run("zero = function() return {0, 0} end");
  CHECK(lua.string("osclab.simulate{ plant = arm, controller = zero, duration = 0.01 }.integrator") ==
        "runge_kutta_merson");
  CHECK(lua.string("osclab.simulate{ plant = arm, controller = zero, duration = 0.01, max_step = 5e-4, "
                   "integrator = 'runge_kutta_nystrom4' }.integrator") == "runge_kutta_nystrom4");
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, torque_limit = {10, 0} }"),
                    Contains("(option 'torque_limit': entry 2 must be > 0 (math.huge for none), got 0)"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, gains = { kp = 1 } }"),
                    Contains("(option 'gains': only for Lua controllers: the built-in controller 'computed_torque' "
                             "has its own gains (change them with ctrl:with{...}))"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, model = osclab.three_link_arm() }"),
                    Contains("(option 'model': the model 'three_link' has 3 joints, the plant 'two_link' has 2)"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = ct, disturbance = { force = {1, 0}, start = 1 } }"),
                    Contains("(option 'disturbance': missing field 'stop' (the time the force ends [s] (or 'duration')))"));
  CHECK_THROWS_WITH(lua.run("osclab.computed_torque{ kv = 20 }"),
                    Contains("(missing option 'kp' (a number or a vector, one entry per joint or task coordinate))"));
  CHECK_THROWS_WITH(lua.run("osclab.cartesian_computed_torque{ kp = 1, kv = 1, jdot = 'exact' }"),
                    Contains("(option 'jdot': unknown value 'exact'; expected one of: simbody, finite_difference, auto_diff)"));
  CHECK_THROWS_WITH(lua.run("arm:with{ link = 3, mass_scale = 2 }"),
                    "snippet:1: bad argument #1 to 'with' (option 'link': must be between 1 and 2 (the arm's links), got 3)");
  CHECK_THROWS_WITH(lua.run("arm:with{ links = { { mass_scale = 2 } } }"),
                    Contains("(links[1]: missing field 'link' (the 1-based index of the link, 1 to 2))"));
  CHECK_THROWS_WITH(lua.run("osclab.arm{ links = { { length = 1 } } }"),
                    Contains("(links[1]: missing field 'mass' (a number [kg]))"));
  CHECK_THROWS_WITH(lua.run("osclab.set_point{ q = {1}, x = {2} }"),
                    Contains("give exactly one of 'q' (joint set point), 'x' (task set point) or 'target'"));
  CHECK_THROWS_WITH(lua.run("osclab.quintic{ from = {0}, to = {1} }"), Contains("(missing option 'duration' (a number))"));
  CHECK_THROWS_WITH(lua.run("osclab.quintic{ from = {0}, to = {1, 'a'}, duration = 1 }"),
                    Contains("(option 'to': element 2 must be a number, got string)"));
  CHECK_THROWS_WITH(lua.run("arm:pose('elbow')"),
                    Contains("arm 'two_link' has no pose 'elbow'; did you mean 'elbow_up'? (poses: elbow_down, elbow_up, zero)"));
}

TEST_CASE("type errors name the expected type, as lauxlib does", "[lua][errors]") {
  LuaFixture lua;
  lua.run("arm = osclab.two_link_arm(); smd = osclab.spring_mass_damper()");
  CHECK_THROWS_WITH(lua.run("osclab.model(nil)"),
                    "snippet:1: bad argument #1 to 'model' (Arm or SpringMassDamper expected, got nil)");
  CHECK_THROWS_WITH(lua.run("arm.with(smd, { payload = 1 })"),
                    "snippet:1: bad argument #1 to 'with' (Arm expected, got SpringMassDamper)");
  CHECK_THROWS_WITH(lua.run("osclab.simulate(5)"), "snippet:1: bad argument #1 to 'simulate' (table of options expected, got number)");
  CHECK_THROWS_WITH(lua.run("arm:model('up')"), "snippet:1: bad argument #1 to 'model' (vector expected, got string)");
  CHECK_THROWS_WITH(lua.run("local m = arm:model(); m:set_state({1, 2, 3})"),
                    "snippet:1: bad argument #1 to 'set_state' (q must have 2 values, got 3)");
  // Called through pcall there is no call site; the name comes from package.loaded.osclab.
  CHECK(lua.string("select(2, pcall(osclab.simulate, {}))") ==
        "bad argument #1 to 'osclab.simulate' (missing option 'plant' (an Arm or a SpringMassDamper))");
  CHECK_THROWS_WITH(lua.run("arm.dof = 3"), "snippet:1: Arm is immutable: make a changed copy with :with{...}");
  CHECK_THROWS_WITH(lua.run("return arm.doff"), StartsWith("snippet:1: Arm has no field 'doff'; did you mean 'dof'?"));
  CHECK_THROWS_WITH(lua.run("local c = osclab.computed_torque{ kp = 1, kv = 1 }; c.kp = 5"),
                    "snippet:1: Controller gains are read-only: make a changed copy with ctrl:with{ kp = ... }");
  CHECK_THROWS_WITH(lua.run("return osclab.computed_torque{ kp = 1, kv = 1 }.kpp"),
                    StartsWith("snippet:1: Controller 'computed_torque' has no field 'kpp'; did you mean 'kp'?"));
  CHECK_THROWS_WITH(lua.run("return osclab.set_point{ q = {1} }.lenght"), StartsWith("snippet:1: Trajectory has no field 'lenght'"));
}

TEST_CASE("engine exceptions become Lua errors, never crashes", "[lua][errors]") {
  LuaFixture lua;
  // std::invalid_argument from the engine's factories and validation.
  CHECK_THROWS_WITH(lua.run("osclab.quintic{ from = {0, 0}, to = {1, 1}, duration = -2 }"),
                    StartsWith("snippet:1: ") && Contains("duration"));
  CHECK_THROWS_WITH(lua.run("osclab.circle{ centre = {0, 0}, radius = -1, period = 1 }"),
                    StartsWith("snippet:1: ") && Contains("radius"));
  CHECK_THROWS_WITH(lua.run("osclab.computed_torque{ kp = -1, kv = 20 }"), StartsWith("snippet:1: ") && Contains("kp"));
  CHECK_THROWS_WITH(lua.run("osclab.two_link_arm():with{ link = 2, mass_scale = 0 }"),
                    StartsWith("snippet:1: ") && Contains("link 2"));
  // A trajectory of the wrong dimension is caught by the engine before the run.
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = osclab.two_link_arm(), controller = osclab.zero_torque(), "
                            "trajectory = osclab.set_point{ q = {1, 2, 3} } }"),
                    StartsWith("snippet:1: ") && Contains("dimension"));
  // The state is still usable afterwards.
  CHECK(lua.number("osclab.two_link_arm().dof") == 2);
}

TEST_CASE("a Lua controller's errors name the function and the sample time", "[lua][errors][controllers]") {
  LuaFixture lua;
  lua.run("arm = osclab.two_link_arm()\n"
          "function run(f) return osclab.simulate{ plant = arm, controller = f, duration = 0.01, rate = 100 } end");
  CHECK_THROWS_WITH(lua.run("run(function(ctx) return vec{1, 2, 3} end)"),
                    "snippet:2: simulate: run aborted at t = 0 s: controller 'function defined at snippet:1' returned 3 "
                    "torques, expected 2");
  CHECK_THROWS_WITH(lua.run("run(function(ctx) if ctx.t > 0 then return vec{0/0, 0} end return vec{0, 0} end)"),
                    Contains("run aborted: controller 'function defined at snippet:1' returned a non-finite torque "
                             "(tau1 = ") && EndsWith(") at t = 0.01 s"));
  CHECK_THROWS_WITH(lua.run("run(function(ctx) end)"),
                    "snippet:2: simulate: run aborted at t = 0 s: controller 'function defined at snippet:1' returned "
                    "nothing (nil), expected a vector of 2 joint torques");
  CHECK_THROWS_WITH(lua.run("run(function(ctx) return 'up' end)"),
                    Contains("controller 'function defined at snippet:1' returned string, expected a vector of 2 joint torques"));
  CHECK_THROWS_WITH(lua.run("run(function(ctx) return {1, 'x'} end)"),
                    Contains("returned element 2 must be a number, got string, expected a vector of 2 joint torques"));
  CHECK_THROWS_WITH(lua.run("\n\nrun(function(ctx)\n  error('gains missing')\nend)"),
                    // The position is the call of osclab.simulate (inside run, line 2 of the first snippet).
                    "snippet:2: simulate: run aborted at t = 0 s: controller 'function defined at snippet:3' raised an "
                    "error: snippet:4: gains missing");
  CHECK_THROWS_WITH(lua.run("run(function(ctx) return ctx.M * ctx.J:transpose() * vec{1, 2, 3} end)"),
                    Contains("raised an error: snippet:1: size mismatch in matrix 2x2 * vector(3): 2 columns against 3 rows"));
  // Named by its table's name, or by the global that holds it.
  CHECK_THROWS_WITH(lua.run("run{ name = 'my_law', torque = function(ctx) return vec{1} end }"),
                    Contains("at t = 0 s: controller 'my_law' returned 1 torques, expected 2"));
  CHECK_THROWS_WITH(lua.run("function broken_law(ctx) return nil end; run(broken_law)"),
                    Contains("controller 'broken_law' returned nothing (nil)"));
  CHECK_THROWS_WITH(lua.run("run{ torque = 5 }"),
                    Contains("(option 'controller': field 'torque': function(ctx) returning the joint torques expected, got number)"));
  CHECK_THROWS_WITH(lua.run("run{ torque = function() end, reste = function() end }"),
                    Contains("option 'controller': unknown field 'reste'; did you mean 'reset'?"));
  CHECK_THROWS_WITH(lua.run("run{ torque = function(ctx) return vec{0, 0} end, reset = function() error('no') end }"),
                    Contains("controller 'function defined at snippet:1': reset failed: snippet:1: no"));
  // A context kept beyond its sample.
  lua.run("run(function(ctx) kept = ctx; return vec{0, 0} end)");
  CHECK_THROWS_WITH(lua.run("return kept.q"),
                    "snippet:1: context used after its control sample (keep the values you need, not ctx)");
  CHECK_THROWS_WITH(lua.run("run(function(ctx) ctx.q = vec{0, 0} end)"),
                    Contains("Context is read-only: compute into local variables instead"));
  CHECK_THROWS_WITH(lua.run("run(function(ctx) return ctx.qdd end)"),
                    Contains("Context has no field 'qdd'; did you mean 'qd'"));
  // The state is still usable after every failed run.
  CHECK(lua.string("run(function(ctx) return -ctx.qd end).status") == "completed");
}

TEST_CASE("results: unknown channels list the recorded ones", "[lua][errors][result]") {
  LuaFixture lua;
  lua.run("res = osclab.simulate{ plant = osclab.two_link_arm(), controller = osclab.zero_torque(), duration = 0.01 }");
  CHECK_THROWS_WITH(lua.run("return res:channel('torque')"),
                    StartsWith("snippet:1: bad argument #1 to 'channel' (no channel 'torque' (channels: t, q, qd,"));
  CHECK_THROWS_WITH(lua.run("return res.qdd"), StartsWith("snippet:1: Result has no field 'qdd'; did you mean 'qd'?"));
  CHECK_THROWS_WITH(lua.run("res.status = 'ok'"), "snippet:1: Result is read-only");
}

TEST_CASE("load_urdf and to_urdf: a FIFO, deep nesting and a name XML cannot hold are errors at the script's line",
          "[lua][errors][urdf]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("osclab_lua_urdf_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  LuaFixture lua;
  // A FIFO would block load_urdf forever (this test hung under the old code).
  const std::string fifo = (dir / "pipe.urdf").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_THROWS_WITH(lua.run("osclab.load_urdf('" + fifo + "')"),
                    "snippet:1: " + fifo + ": is a FIFO (named pipe), expected a URDF file (.urdf)");
  // 100 000 levels crashed osclab inside the XML parser.
  const std::string deep = (dir / "deep.urdf").string();
  {
    std::ofstream out(deep);
    out << "<robot name=\"deep\">\n";
    for (int i = 0; i < 100000; ++i) out << "<a>";
  }
  CHECK_THROWS_WITH(lua.run("osclab.load_urdf('" + deep + "')"),
                    "snippet:1: " + deep + ":2: XML elements nested 100001 deep; osclab reads at most 256 (a URDF "
                    "needs about 5: robot > link > visual > geometry > mesh)");
  CHECK_THROWS_WITH(lua.run("osclab.two_link_arm{ name = 'esc\\27[2J' }:to_urdf('arm.urdf')"),
                    "snippet:1: the arm's name holds U+001B (at byte 4), which XML 1.0 cannot carry (control "
                    "characters other than tab, newline and CR, U+FFFE, U+FFFF): it cannot be written as URDF");
  fs::remove_all(dir);
}

TEST_CASE("a misspelt or mistyped option in a table spread over lines is reported at its own line",
          "[lua][errors]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("osclab_lua_lines_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string script = (dir / "lab.lua").string();
  {
    std::ofstream out(script);
    out << "local arm = osclab.two_link_arm()\n"                                        // 1
           "local ct = osclab.computed_torque{ kp = 100, kv = 20 }\n"                  // 2
           "if case == 'typo' then\n"                                                  // 3
           "  osclab.simulate{\n"                                                      // 4: the call
           "    plant = arm, controller = ct,   -- durration = 1 in a comment\n"       // 5
           "    label = \"durration = 2 in a string\",\n"                              // 6
           "    durration = 1,\n"                                                      // 7: the typo
           "  }\n"                                                                     // 8
           "elseif case == 'nested' then\n"                                            // 9
           "  osclab.simulate{ plant = arm, controller = ct,\n"                        // 10: the call
           "    noise = { q_sdt = 0 } }\n"                                             // 11: the typo
           "elseif case == 'type' then\n"                                              // 12
           "  osclab.simulate{\n"                                                      // 13: the call
           "    plant = arm, controller = ct,\n"                                       // 14
           "    duration = 'long' }\n"                                                 // 15: the bad value
           "elseif case == 'built before' then\n"                                      // 16
           "  local opts = { plant = arm, controller = ct,\n"                          // 17
           "                 durration = 1 }\n"                                        // 18: the typo
           "  osclab.simulate(opts)\n"                                                 // 19: the call
           "end\n";
  }
  LuaFixture lua;
  auto run = [&](const std::string& which) {
    lua.run("case = '" + which + "'; assert(loadfile('" + script + "'))()");
  };
  CHECK_THROWS_WITH(run("typo"), Contains("lab.lua:7: bad argument #1 to 'simulate' (unknown option 'durration'; "
                                          "did you mean 'duration'?"));
  CHECK_THROWS_WITH(run("nested"), Contains("lab.lua:11: bad argument #1 to 'simulate' (option 'noise': unknown "
                                            "field 'q_sdt'"));
  CHECK_THROWS_WITH(run("type"), Contains("lab.lua:15: bad argument #1 to 'simulate' (option 'duration': number "
                                          "expected, got string)"));
  // A table built before the call: the call's line, where the table is passed.
  CHECK_THROWS_WITH(run("built before"), Contains("lab.lua:19: bad argument #1 to 'simulate' (unknown option "
                                                  "'durration'"));
  // A chunk that is not a file keeps lauxlib's line, the call's.
  CHECK_THROWS_WITH(lua.run("arm = osclab.two_link_arm(); ct = osclab.computed_torque{ kp = 1, kv = 1 }\n"
                            "osclab.simulate{ plant = arm, controller = ct,\n durration = 1 }"),
                    StartsWith("snippet:2: bad argument #1 to 'simulate' (unknown option 'durration'"));
  fs::remove_all(dir);
}
