// osclab.simulate{...} and the Result it returns: status, metrics, events and the recorded
// channels as vectors and matrices, and :csv(path).
#include <algorithm>
#include <cmath>
#include <cstring>

#include "engine/simulation.hpp"
#include "lua_bindings/bindings.hpp"

namespace osclab::lua {

const TypeInfo kResultType{"osclab.Result", "Result"};

namespace {
SimulationObserver& simulationObserver() {
  static SimulationObserver observer;
  return observer;
}
}  // namespace

void setSimulationObserver(SimulationObserver observer) { simulationObserver() = std::move(observer); }

void pushResult(lua_State* L, LuaResult&& r) {
  newUserdata<LuaResult>(L, kResultType, 1, std::move(r));  // user value 1: the channels read so far
}

LuaResult* checkResult(lua_State* L, int idx) {
  auto* r = static_cast<LuaResult*>(testUserdata(L, idx, kResultType));
  if (!r) {
    std::string msg = "Result expected, got " + typeName(L, idx);
    lua_pushstring(L, msg.c_str());
  }
  if (!r) luaL_argerror(L, idx, lua_tostring(L, -1));  // no C++ object alive here
  return r;
}

namespace {

LuaResult& selfResult(lua_State* L) {
  auto* r = static_cast<LuaResult*>(testUserdata(L, 1, kResultType));
  if (!r) typeError(L, 1, "Result");
  return *r;
}

/// q0 / qd0: a vector of n, or for q0 the name of one of the arm's poses.
Vec initialState(lua_State* L, const Options& o, const char* key, const SystemDescription& plant) {
  int n = dof(plant);
  if (!o.has(key)) return Vec::Zero(n);
  Vec v;
  if (o.push(key) == LUA_TSTRING) {
    std::string pose = lua_tostring(L, -1);
    lua_pop(L, 1);
    const auto* arm = std::get_if<ArmDescription>(&plant);
    if (!arm || !arm->poses.count(pose)) {
      std::vector<std::string> names;
      if (arm)
        for (const auto& p : arm->poses) names.push_back(p.first);
      o.fail(key, cat("the plant '", name(plant), "' has no pose '", pose, "' (poses: ",
                      names.empty() ? "none" : joinNames(names), ")"));
    }
    v = arm->poses.at(pose);
  } else {
    lua_pop(L, 1);
    v = o.vector(key);
  }
  if (v.size() != n) o.fail(key, cat("expected ", n, " values (the plant's joints), got ", v.size()));
  if (!v.allFinite()) o.fail(key, "must be finite, got " + formatVector(v));
  return v;
}

Disturbance readDisturbance(lua_State* L, int idx, int arg, const std::string& where) {
  Options d(L, idx, arg, {"force", "start", "stop", "duration"}, where);
  Disturbance out;
  if (!d.has("force")) d.missing("force", "a vector (fx, fy[, fz]) [N]");
  out.force = d.vec3("force", Vec3::Zero());
  out.start = d.nonNegative("start", 0.0);
  if (d.has("stop") && d.has("duration")) d.fail("duration", "give 'stop' or 'duration', not both");
  out.end = d.has("stop") ? d.number("stop") : out.start + d.positive("duration", 1.0);
  if (!d.has("stop") && !d.has("duration")) d.missing("stop", "the time the force ends [s] (or 'duration')");
  if (!(out.end > out.start))
    d.fail("stop", cat("must be after start (", formatNumber(out.start), " s), got ", formatNumber(out.end)));
  return out;
}

const char* statusName(RunStatus s) { return s == RunStatus::Completed ? "completed" : "diverged"; }

/// Option `key` (plant or model): an Arm or a SpringMassDamper.
const SystemDescription* systemOption(lua_State* L, Options& o, const char* key) {
  const SystemDescription* system = testSystem(L, -1);
  if (!system) o.fail(key, "Arm or SpringMassDamper expected, got " + typeName(L, -1));
  return system;
}

/// q0, qd0, duration, rate, the integrator and its step and accuracy.
void readTiming(lua_State* L, Options& o, const SystemDescription& plant, SimulationOptions& opt) {
  opt.q0 = initialState(L, o, "q0", plant);
  opt.qd0 = initialState(L, o, "qd0", plant);
  opt.duration = o.positive("duration", opt.duration);
  opt.controlRate = o.positive("rate", opt.controlRate);
  std::vector<const char*> integrators;
  for (const std::string& name : integratorNames()) integrators.push_back(name.c_str());
  opt.integrator = *integratorFromName(o.choice("integrator", integrators, integratorName(SimulationOptions().integrator)));
  if (o.has("max_step")) opt.maxStepSize = o.positive("max_step", 0);
  opt.accuracy = o.positive("accuracy", opt.accuracy);
  if (opt.accuracy >= 1) o.fail("accuracy", "must be in (0, 1), got " + formatNumber(opt.accuracy));
}

/// torque_limit: one number for every joint or one per joint, each > 0.
Vec readTorqueLimit(Options& o, int n) {
  Vec limit = o.gain("torque_limit", Vec());
  if (limit.size() == 1) limit = Vec::Constant(n, limit(0));
  if (limit.size() != n) o.fail("torque_limit", cat("expected a number or ", n, " values, got ", limit.size()));
  for (int i = 0; i < n; ++i)
    if (!(limit(i) > 0))
      o.fail("torque_limit", cat("entry ", i + 1, " must be > 0 (math.huge for none), got ", formatNumber(limit(i))));
  return limit;
}

/// noise = { q_std, qd_std, seed }, into opt.noise when given.
void readNoise(lua_State* L, Options& o, SimulationOptions& opt) {
  if (o.push("noise") != LUA_TNIL) {
    Options no(L, -1, 1, {"q_std", "qd_std", "seed"}, "option 'noise'");
    opt.noise.qStd = no.nonNegative("q_std", 0.0);
    opt.noise.qdStd = no.nonNegative("qd_std", 0.0);
    int seed = no.integer("seed", 1);
    if (seed < 0) no.fail("seed", cat("must be >= 0, got ", seed));
    opt.noise.seed = static_cast<std::uint64_t>(seed);
  }
  lua_pop(L, 1);
}

/// disturbance = { force, start, stop } or a list of them.
std::vector<Disturbance> readDisturbances(lua_State* L, Options& o) {
  std::vector<Disturbance> out;
  if (o.push("disturbance") != LUA_TNIL) {
    int idx = lua_gettop(L);
    if (lua_type(L, idx) != LUA_TTABLE) o.fail("disturbance", "table expected, got " + typeName(L, idx));
    lua_pushliteral(L, "force");
    bool single = lua_rawget(L, idx) != LUA_TNIL;
    lua_pop(L, 1);
    if (single) {
      out.push_back(readDisturbance(L, idx, 1, "option 'disturbance'"));
    } else {
      lua_Integer count = static_cast<lua_Integer>(lua_rawlen(L, idx));
      if (count == 0) o.fail("disturbance", "expected { force = ..., start = ..., stop = ... } or a list of them");
      for (lua_Integer i = 1; i <= count; ++i) {
        lua_rawgeti(L, idx, i);
        out.push_back(readDisturbance(L, -1, 1, cat("option 'disturbance'[", i, "]")));
        lua_pop(L, 1);
      }
    }
  }
  lua_pop(L, 1);
  return out;
}

/// trajectory: a Trajectory or a table { at = function(t) ..., dim, space, duration } into
/// opt.trajectory; a bare function of t stays on the stack and its index is returned (its
/// space and dim come from the controller: trajectoryFromFunction).
int readTrajectory(lua_State* L, Options& o, SimulationOptions& opt) {
  const int trajectoryType = o.push("trajectory");
  if (trajectoryType == LUA_TFUNCTION) return lua_gettop(L);
  bool luaTable = false;
  if (trajectoryType == LUA_TTABLE) {
    luaTable = lua_getfield(L, -1, "at") != LUA_TNIL;
    lua_pop(L, 1);
  }
  if (luaTable) {
    opt.trajectory = tableTrajectory(L, -1, 1, "option 'trajectory'");
  } else if (trajectoryType != LUA_TNIL) {
    if (!testUserdata(L, -1, kTrajectoryType))
      o.fail("trajectory", "Trajectory expected (osclab.set_point{...}, osclab.quintic{...}, ...; or one written in "
                           "Lua: a function(t) returning position, velocity, acceleration, or a table { at = "
                           "function(t) ... end, dim = ... }), got " + typeName(L, -1));
    opt.trajectory = argTrajectory(L, lua_gettop(L));
  }
  lua_pop(L, 1);
  return 0;
}

/// gains (for a Lua controller): its stack index, left on the stack; 0 when not given.
int readGains(lua_State* L, Options& o) {
  if (o.push("gains") == LUA_TNIL) {
    lua_pop(L, 1);
    return 0;
  }
  if (lua_type(L, -1) != LUA_TTABLE) o.fail("gains", "table expected, got " + typeName(L, -1));
  return lua_gettop(L);
}

/// The controller at the top of the stack: a built-in one (which has its own gains), or a Lua
/// function or table, wrapped into `luaController`.
Controller* controllerOption(lua_State* L, Options& o, int ctrlIdx, int gainsIdx,
                             std::unique_ptr<LuaFunctionController>& luaController) {
  if (LuaBuiltinController* b = testBuiltinController(L, ctrlIdx)) {
    if (gainsIdx)
      o.fail("gains", cat("only for Lua controllers: the built-in controller '", b->kind,
                          "' has its own gains (change them with ctrl:with{...})"));
    return b->controller.get();
  }
  if (lua_type(L, ctrlIdx) == LUA_TFUNCTION || lua_type(L, ctrlIdx) == LUA_TTABLE) {
    luaController = std::make_unique<LuaFunctionController>(L, ctrlIdx, gainsIdx);
    return luaController.get();
  }
  o.fail("controller", "Controller or function(ctx) expected, got " + typeName(L, ctrlIdx));
}

/// A bare function of t follows the space the built-in controller tracks in; a Lua controller
/// could read either, so it must say.
TrajectoryPtr trajectoryFromFunction(lua_State* L, Options& o, int function, int ctrlIdx, const SystemDescription& plant) {
  const LuaBuiltinController* b = testBuiltinController(L, ctrlIdx);
  if (!b)
    o.fail("trajectory", "a function of t with a Lua controller: say which space it is in with "
                         "osclab.trajectory{ at = f, dim = ..., space = \"joint\" or \"task\" }");
  const bool joint = b->kind == "alpha_beta" || b->kind == "joint_pd" || b->kind == "computed_torque";
  return functionTrajectory(L, function, joint ? dof(plant) : taskDim(plant),
                            joint ? TrajectorySpace::Joint : TrajectorySpace::Task);
}

/// The run, as a Result for Lua; the observer (the report's) sees it first.
LuaResult runSimulation(const SystemDescription& plant, Controller& controller, const SystemDescription& model,
                        const SimulationOptions& opt, const std::string& label) {
  LuaResult r;
  try {
    r.result = simulate(plant, controller, model, opt);
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    // The engine prefixes what a controller throws with "t = ... s"; its own checks name the time.
    std::string what = e.what();
    throw LuaError(what.rfind("t = ", 0) == 0 ? "simulate: run aborted at " + what : "simulate: run aborted: " + what);
  }
  r.plant = plant;
  r.label = label;
  if (const SimulationObserver& observe = simulationObserver()) {
    try {
      observe(r);
    } catch (...) {  // a report that misses a run, never a run that fails for a report
    }
  }
  return r;
}

/// osclab.simulate{ plant, controller, model, trajectory, q0, qd0, duration, rate, ... }:
/// the options read in a fixed order (so the first bad one is the one named), then the run.
int simulateFn(lua_State* L) {
  Options o(L, 1, 1,
            {"plant", "controller", "model", "trajectory", "q0", "qd0", "duration", "rate", "integrator",
             "accuracy", "torque_limit", "noise", "delay", "disturbance", "gains", "label", "record",
             "max_joint_speed", "max_joint_angle", "max_step"});
  if (!o.has("plant")) o.missing("plant", "an Arm or a SpringMassDamper");
  o.push("plant");
  SystemDescription plant = *systemOption(L, o, "plant");
  lua_pop(L, 1);
  SystemDescription model = plant;
  if (o.push("model") != LUA_TNIL) model = *systemOption(L, o, "model");
  lua_pop(L, 1);
  const int n = dof(plant);

  SimulationOptions opt;
  readTiming(L, o, plant, opt);
  if (o.has("torque_limit")) opt.torqueLimit = readTorqueLimit(o, n);
  readNoise(L, o, opt);
  opt.computationDelay = o.boolean("delay", false);
  opt.disturbances = readDisturbances(L, o);
  const int trajectoryFunction = readTrajectory(L, o, opt);
  opt.record = o.boolean("record", true);
  opt.maxJointSpeed = o.positive("max_joint_speed", opt.maxJointSpeed);
  opt.maxJointAngle = o.positive("max_joint_angle", opt.maxJointAngle);
  const int gainsIdx = readGains(L, o);

  if (!o.has("controller")) o.missing("controller", "a built-in controller or a function(ctx) returning torques");
  o.push("controller");
  const int ctrlIdx = lua_gettop(L);
  std::unique_ptr<LuaFunctionController> luaController;
  Controller* controller = controllerOption(L, o, ctrlIdx, gainsIdx, luaController);
  if (dof(model) != n)
    o.fail("model", cat("the model '", name(model), "' has ", dof(model), " joints, the plant '", name(plant),
                        "' has ", n));
  if (trajectoryFunction) opt.trajectory = trajectoryFromFunction(L, o, trajectoryFunction, ctrlIdx, plant);
  if (opt.trajectory) callTrajectoryFrom(L, *opt.trajectory);
  std::string label = o.string("label", controller->name());
  pushResult(L, runSimulation(plant, *controller, model, opt, label));
  return 1;
}

// ---- Result ----------------------------------------------------------------------------------

void pushMetrics(lua_State* L, const Metrics& m) {
  lua_createtable(L, 0, 7);
  lua_pushnumber(L, m.rmsError), lua_setfield(L, -2, "rms_error");
  lua_pushnumber(L, m.maxError), lua_setfield(L, -2, "max_error");
  lua_pushnumber(L, m.finalError), lua_setfield(L, -2, "final_error");
  lua_pushnumber(L, m.settlingTime), lua_setfield(L, -2, "settling_time");
  lua_pushnumber(L, m.overshoot), lua_setfield(L, -2, "overshoot");
  lua_pushnumber(L, m.peakTorque), lua_setfield(L, -2, "peak_torque");
  lua_pushnumber(L, m.torqueEffort), lua_setfield(L, -2, "torque_effort");
}

void pushEvents(lua_State* L, const std::vector<Event>& events) {
  lua_createtable(L, int(events.size()), 0);
  for (size_t i = 0; i < events.size(); ++i) {
    lua_createtable(L, 0, 3);
    lua_pushnumber(L, events[i].t), lua_setfield(L, -2, "t");
    lua_pushstring(L, events[i].kind.c_str()), lua_setfield(L, -2, "kind");
    lua_pushstring(L, events[i].detail.c_str()), lua_setfield(L, -2, "detail");
    lua_rawseti(L, -2, lua_Integer(i + 1));
  }
}

/// A channel as a vector (width 1) or a (samples x width) matrix.
void pushChannel(lua_State* L, const Recording& rec, const std::string& name) {
  const Channel& c = rec.channel(name);
  if (c.width == 1) {
    pushVector(L, Eigen::Map<const Vec>(c.data.data(), Eigen::Index(c.data.size())));
  } else {
    pushMatrix(L, rec.matrix(name));
  }
}

[[noreturn]] void unknownChannel(const LuaResult& r, const std::string& key, int arg) {
  std::vector<std::string> names = r.result.recording.channelNames();
  std::string hint = closestMatch(key, names);
  std::string msg = cat("no channel '", key, "'", hint.empty() ? "" : "; did you mean '" + hint + "'?",
                        " (channels: ", names.empty() ? "none: the run was not recorded" : joinNames(names), ")");
  if (arg) throw ArgError(arg, msg);
  throw LuaError("Result has " + msg);
}

/// The channel `name` of the Result at index 1, copied into Lua once and then the same vector or
/// matrix on every read: `for k = 1, #res.t do ... res.t[k] ... end` is linear, not quadratic.
void pushCachedChannel(lua_State* L, const Recording& rec, const std::string& name) {
  if (lua_getiuservalue(L, 1, 1) != LUA_TTABLE) {
    lua_pop(L, 1);
    lua_newtable(L);
    lua_pushvalue(L, -1);
    lua_setiuservalue(L, 1, 1);
  }
  if (lua_getfield(L, -1, name.c_str()) == LUA_TNIL) {
    lua_pop(L, 1);
    pushChannel(L, rec, name);
    lua_pushvalue(L, -1);
    lua_setfield(L, -3, name.c_str());
  }
  lua_remove(L, -2);
}

int resultChannel(lua_State* L) {
  LuaResult& r = selfResult(L);
  std::string key = checkString(L, 2);
  if (!r.result.recording.has(key)) unknownChannel(r, key, 2);
  pushCachedChannel(L, r.result.recording, key);
  return 1;
}

/// result:csv(path): every channel, written whole or not at all; returns the path written.
int resultCsv(lua_State* L) {
  LuaResult& r = selfResult(L);
  std::string path = outputPath(L, checkString(L, 2));
  if (r.result.recording.rows() == 0 && r.result.recording.channels().empty())
    throw LuaError("result:csv: the run was not recorded (record = false)");
  r.result.recording.writeCsv(path);
  lua_pushstring(L, path.c_str());
  return 1;
}

/// The plain-table summary an outcome holds (docs/authoring.md, "Outcomes").
int resultSummary(lua_State* L) {
  LuaResult& r = selfResult(L);
  const SimulationResult& s = r.result;
  lua_createtable(L, 0, 16);
  lua_pushstring(L, statusName(s.status)), lua_setfield(L, -2, "status");
  lua_pushstring(L, s.reason.c_str()), lua_setfield(L, -2, "reason");
  lua_pushnumber(L, s.endTime), lua_setfield(L, -2, "end_time");
  pushMetrics(L, s.metrics);
  lua_pushnil(L);
  while (lua_next(L, -2)) {  // metrics flattened into the summary
    lua_pushvalue(L, -2);
    lua_insert(L, -2);
    lua_rawset(L, -5);
  }
  lua_pop(L, 1);
  lua_pushinteger(L, s.saturatedSamples), lua_setfield(L, -2, "saturated_samples");
  pushVector(L, s.finalQ), lua_setfield(L, -2, "final_q");
  pushVector(L, s.finalQd), lua_setfield(L, -2, "final_qd");
  if (s.recording.has("x") && s.recording.rows() > 0) {
    const Channel& x = s.recording.channel("x");
    pushVector(L, Eigen::Map<const Vec>(x.data.data() + x.data.size() - size_t(x.width), x.width));
    lua_setfield(L, -2, "final_x");
  }
  lua_pushstring(L, r.label.c_str()), lua_setfield(L, -2, "label");
  pushEvents(L, s.events);
  lua_setfield(L, -2, "events");
  return 1;
}

int resultIndex(lua_State* L) {  // upvalue 1: methods
  LuaResult& r = selfResult(L);
  lua_pushvalue(L, 2);
  if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TNIL) return 1;
  lua_pop(L, 1);
  if (lua_type(L, 2) != LUA_TSTRING) throw LuaError("Result fields are named, got a " + typeName(L, 2) + " key");
  const char* key = lua_tostring(L, 2);
  const SimulationResult& s = r.result;
  if (!std::strcmp(key, "status")) return lua_pushstring(L, statusName(s.status)), 1;
  if (!std::strcmp(key, "end_time")) return lua_pushnumber(L, s.endTime), 1;
  if (!std::strcmp(key, "reason")) return lua_pushstring(L, s.reason.c_str()), 1;
  if (!std::strcmp(key, "metrics")) return pushMetrics(L, s.metrics), 1;
  if (!std::strcmp(key, "events")) return pushEvents(L, s.events), 1;
  if (!std::strcmp(key, "saturated_samples")) return lua_pushinteger(L, s.saturatedSamples), 1;
  if (!std::strcmp(key, "final_q")) return pushVector(L, s.finalQ), 1;
  if (!std::strcmp(key, "final_qd")) return pushVector(L, s.finalQd), 1;
  if (!std::strcmp(key, "wall_seconds")) return lua_pushnumber(L, s.wallSeconds), 1;
  if (!std::strcmp(key, "integrator")) return lua_pushstring(L, s.integrator.c_str()), 1;
  if (!std::strcmp(key, "final_x") && s.recording.has("x") && s.recording.rows() > 0) {
    const Channel& x = s.recording.channel("x");
    return pushVector(L, Eigen::Map<const Vec>(x.data.data() + x.data.size() - size_t(x.width), x.width)), 1;
  }
  if (!std::strcmp(key, "label")) return lua_pushstring(L, r.label.c_str()), 1;
  if (!std::strcmp(key, "plant")) return pushSystem(L, r.plant), 1;
  if (!std::strcmp(key, "samples")) return lua_pushinteger(L, s.recording.rows()), 1;
  if (!std::strcmp(key, "channels")) {
    std::vector<std::string> names = s.recording.channelNames();
    lua_createtable(L, int(names.size()), 0);
    for (size_t i = 0; i < names.size(); ++i) {
      lua_pushstring(L, names[i].c_str());
      lua_rawseti(L, -2, lua_Integer(i + 1));
    }
    return 1;
  }
  // Metrics by name (result.final_error), then channels (result.q).
  pushMetrics(L, s.metrics);
  lua_pushvalue(L, 2);
  if (lua_rawget(L, -2) != LUA_TNIL) return 1;
  lua_pop(L, 2);
  if (s.recording.has(key)) return pushCachedChannel(L, s.recording, key), 1;
  std::vector<std::string> names = {"status", "end_time", "reason", "metrics", "events", "saturated_samples",
                                    "final_q", "final_qd", "final_x", "wall_seconds", "integrator", "label", "plant", "samples",
                                    "channels", "rms_error", "max_error", "final_error", "settling_time", "overshoot",
                                    "peak_torque", "torque_effort"};
  for (const auto& c : s.recording.channelNames()) names.push_back(c);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_pushnil(L);
  while (lua_next(L, -2)) {
    lua_pop(L, 1);
    if (lua_type(L, -1) == LUA_TSTRING) names.push_back(lua_tostring(L, -1));
  }
  std::string hint = closestMatch(key, names);
  throw LuaError(cat("Result has no field '", key, "'", hint.empty() ? "" : "; did you mean '" + hint + "'?",
                     " (fields, metrics, channels and methods: ", joinNames(names), ")"));
}

int resultNewindex(lua_State* L) { throw LuaError(typeName(L, 1) + " is read-only"); }

int resultTostring(lua_State* L) {
  LuaResult& r = selfResult(L);
  const SimulationResult& s = r.result;
  std::string str = cat("Result '", r.label, "' on '", name(r.plant), "': ", statusName(s.status), " at t = ",
                        formatNumber(s.endTime), " s, final error ", formatNumber(s.metrics.finalError),
                        ", max error ", formatNumber(s.metrics.maxError), ", peak torque ",
                        formatNumber(s.metrics.peakTorque));
  if (!s.reason.empty()) str += " (" + s.reason + ")";
  lua_pushstring(L, str.c_str());
  return 1;
}

}  // namespace

void registerSimulation(lua_State* L) {
  newMetatable(L, kResultType);
  lua_pushcfunction(L, gcUserdata<LuaResult>), lua_setfield(L, -2, "__gc");
  lua_newtable(L);
  const luaL_Reg methods[] = {{"channel", wrap<resultChannel>},
                              {"csv", wrap<resultCsv>},
                              {"summary", wrap<resultSummary>},
                              {nullptr, nullptr}};
  setFunctions(L, methods);
  // The methods table is also the metatable's field "methods": wrap_plot.cpp adds result:plot there.
  lua_pushvalue(L, -1);
  lua_setfield(L, -3, "methods");
  lua_pushcclosure(L, wrap<resultIndex>, 1), lua_setfield(L, -2, "__index");
  lua_pushcfunction(L, wrap<resultNewindex>), lua_setfield(L, -2, "__newindex");
  lua_pushcfunction(L, wrap<resultTostring>), lua_setfield(L, -2, "__tostring");
  lua_pop(L, 1);

  const luaL_Reg fns[] = {{"simulate", wrap<simulateFn>}, {nullptr, nullptr}};
  setFunctions(L, fns);
}

}  // namespace osclab::lua
