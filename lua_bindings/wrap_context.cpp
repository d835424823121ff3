// The control context Lua controllers receive, the model queries by name, and the controller
// that calls a Lua function at every control sample.
//
// The per-sample path is kept lean: the context userdata, its gains table and the storage of the
// model queries are reused from sample to sample; a query is evaluated on first access in a
// sample; field names are resolved with one table lookup.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <memory>
#include <string_view>

#include "engine/controllers/controllers.hpp"
#include "engine/model.hpp"
#include "lua_bindings/bindings.hpp"

namespace osclab::lua {

const TypeInfo kContextType{"osclab.Context", "Context"};

namespace {

enum Field : int {
  F_t = 1, F_dt, F_q, F_qd, F_q_d, F_qd_d, F_qdd_d, F_x_d, F_xd_d, F_xdd_d, F_gains,
  F_M, F_Cqd, F_g, F_J, F_Jdqd, F_x, F_xdot, F_Lambda, F_manipulability, F_condition, F_dof,
  F_task_dim, F_friction, F_p, F_R, F_joint_positions,
  F_inverse_dynamics, F_forward_dynamics, F_report, F_jdot_qd,
  F_count
};

const char* const kFieldNames[F_count] = {
    "", "t", "dt", "q", "qd", "q_d", "qd_d", "qdd_d", "x_d", "xd_d", "xdd_d", "gains",
    "M", "Cqd", "g", "J", "Jdqd", "x", "xdot", "Lambda", "manipulability", "condition", "dof",
    "task_dim", "friction", "p", "R", "joint_positions",
    "inverse_dynamics", "forward_dynamics", "report", "jdot_qd"};

int fieldId(const char* key) {
  for (int i = 1; i < F_count; ++i)
    if (!std::strcmp(key, kFieldNames[i])) return i;
  return 0;
}

/// The field a student meant by another common name for the same quantity (the notes', Python's,
/// or another toolbox's spelling), or "". Spelling alone misses these: 'xd' is closer to 'qd'.
std::string meantField(const std::string& key) {
  static const std::pair<const char*, const char*> kAliases[] = {
      {"xd", "xdot"},        {"x_dot", "xdot"},      {"xdot_", "xdot"},     {"v", "xdot"},
      {"dx", "xdot"},        {"qdot", "qd"},         {"q_dot", "qd"},       {"dq", "qd"},
      {"qddot_d", "qdd_d"},   {"qdot_d", "qd_d"},    {"q_dot_d", "qd_d"},
      {"xdot_d", "xd_d"},    {"x_dot_d", "xd_d"},    {"xddot_d", "xdd_d"},
      {"q_des", "q_d"},      {"q_desired", "q_d"},   {"qd_des", "qd_d"},    {"x_des", "x_d"},
      {"x_desired", "x_d"},  {"xd_des", "xd_d"},     {"target", "x_d"},     {"Jdot", "Jdqd"},
      {"Jd", "Jdqd"},        {"Jdotqd", "Jdqd"},     {"Jdot_qd", "Jdqd"},   {"Jdqdot", "Jdqd"},
      {"jacobian", "J"},     {"mass_matrix", "M"},   {"H", "M"},            {"C", "Cqd"},
      {"Cq", "Cqd"},         {"coriolis", "Cqd"},    {"G", "g"},            {"gravity", "g"},
      {"Hx", "Lambda"},      {"lambda", "gains.lambda' or 'Lambda"},   {"time", "t"},         {"n", "dof"},
      {"h", "dt"},           {"Ts", "dt"},
      {"gain", "gains"},     {"kp", "gains.kp"},     {"kv", "gains.kv"},    {"kd", "gains.kd"},
  };
  for (const auto& a : kAliases)
    if (key == a.first) return a.second;
  return "";
}

/// "a' or 'b" (closestMatch's form) as a list.
std::vector<std::string> splitHints(const std::string& hints) {
  std::vector<std::string> out;
  const std::string sep = "' or '";
  std::size_t start = 0;
  while (!hints.empty()) {
    const std::size_t p = hints.find(sep, start);
    out.push_back(hints.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + sep.size();
  }
  return out;
}

/// Pushes a model query that is not cached; false if `id` is not one.
bool pushQueryById(lua_State* L, const Model& m, int id) {
  switch (id) {
    case F_q: pushVector(L, m.q()); return true;
    case F_qd: pushVector(L, m.qd()); return true;
    case F_M: pushMatrix(L, m.massMatrix()); return true;
    case F_Cqd: pushVector(L, m.coriolisTimesQdot()); return true;
    case F_g: pushVector(L, m.gravityTorque()); return true;
    case F_J: pushMatrix(L, m.jacobian()); return true;
    case F_Jdqd: pushVector(L, m.jacobianDotTimesQdot()); return true;
    case F_x: pushVector(L, m.taskPosition()); return true;
    case F_xdot: pushVector(L, m.taskVelocity()); return true;
    case F_Lambda: pushMatrix(L, m.taskInertia()); return true;
    case F_manipulability: lua_pushnumber(L, m.manipulability()); return true;
    case F_condition: lua_pushnumber(L, m.conditionNumber()); return true;
    case F_dof: lua_pushinteger(L, m.dof()); return true;
    case F_task_dim: lua_pushinteger(L, m.taskDim()); return true;
    case F_friction: pushVector(L, m.frictionTorque()); return true;
    case F_p: pushVector(L, m.endEffectorPosition()); return true;
    case F_R: pushMatrix(L, m.endEffectorOrientation()); return true;
    case F_joint_positions: {
      std::vector<Vec3> points = m.jointPositions();
      lua_createtable(L, int(points.size()), 0);
      for (size_t i = 0; i < points.size(); ++i) {
        pushVector(L, points[i]);
        lua_rawseti(L, -2, lua_Integer(i + 1));
      }
      return true;
    }
    default: return false;
  }
}

}  // namespace

bool pushModelQuery(lua_State* L, const Model& model, const char* key) {
  return pushQueryById(L, model, fieldId(key));
}

namespace {

/// Shared by a context and its copies in other states (copyValue): expiring the slot expires
/// them all, and a copy made at an earlier sample is recognised by its generation.
struct ContextSlot {
  const ControlContext* ctx = nullptr;
  std::uint64_t generation = 0;
};

struct LuaContext {
  std::shared_ptr<ContextSlot> slot;
  std::uint64_t generation = 0;
  // Queries computed in this sample (bit i: field i) and their values.
  std::uint64_t have = 0;
  Mat M, J, Lambda;
  Vec Cqd, g, Jdqd, x, xdot;

  const ControlContext* live() const {
    return slot->ctx && slot->generation == generation ? slot->ctx : nullptr;
  }
};

LuaContext* newContext(lua_State* L, std::shared_ptr<ContextSlot> slot) {
  auto* c = newUserdata<LuaContext>(L, kContextType, 1);
  c->slot = std::move(slot);
  c->generation = c->slot->generation;
  return c;
}

void bind(LuaContext* c, const ControlContext& ctx) {
  c->slot->ctx = &ctx;
  c->generation = ++c->slot->generation;
  c->have = 0;
}

template <typename T, typename F>
const T& cached(LuaContext* c, int id, T& storage, F compute) {
  if (!(c->have & (std::uint64_t(1) << id))) {
    storage = compute();
    c->have |= std::uint64_t(1) << id;
  }
  return storage;
}

void pushOrNil(lua_State* L, const Vec& v) {
  if (v.size()) pushVector(L, v);
  else lua_pushnil(L);
}

}  // namespace

int pushJdotQd(lua_State* L, const Model& model) {
  static const char* const names[] = {"simbody", "finite_difference", "auto_diff"};
  static const JdotSource sources[] = {JdotSource::Simbody, JdotSource::FiniteDifference, JdotSource::AutoDiff};
  JdotSource source = JdotSource::Simbody;
  if (!lua_isnoneornil(L, 2)) {
    if (lua_type(L, 2) != LUA_TSTRING)
      throw ArgError(2, "a Jdot qd source expected (\"simbody\", \"finite_difference\" or \"auto_diff\"), got a " +
                            typeName(L, 2));
    const char* name = lua_tostring(L, 2);
    int i = 0;
    while (i < 3 && std::strcmp(name, names[i]) != 0) ++i;
    if (i == 3)
      throw ArgError(2, cat("unknown Jdot qd source '", name, "'; expected one of: simbody, finite_difference, auto_diff"));
    source = sources[i];
  }
  pushVector(L, jacobianDotTimesQdot(model, source));
  return 1;
}

namespace {

LuaContext* selfContext(lua_State* L, const ControlContext** ctx) {
  auto* c = static_cast<LuaContext*>(testUserdata(L, 1, kContextType));
  if (!c) typeError(L, 1, "Context");
  *ctx = c->live();
  if (!*ctx) throw LuaError("context used after its control sample (keep the values you need, not ctx)");
  return c;
}

int contextIndex(lua_State* L) {  // upvalue 1: name -> field id
  const ControlContext* ctx;
  LuaContext* c = selfContext(L, &ctx);
  lua_pushvalue(L, 2);
  int id = lua_rawget(L, lua_upvalueindex(1)) == LUA_TNUMBER ? int(lua_tointeger(L, -1)) : 0;
  lua_pop(L, 1);
  const Model& m = ctx->model;
  switch (id) {
    case F_t: lua_pushnumber(L, ctx->t); return 1;
    case F_dt: lua_pushnumber(L, ctx->dt); return 1;
    case F_q: pushVector(L, ctx->q); return 1;
    case F_qd: pushVector(L, ctx->qd); return 1;
    case F_q_d: pushOrNil(L, ctx->desired.q); return 1;
    case F_qd_d: pushOrNil(L, ctx->desired.qd); return 1;
    case F_qdd_d: pushOrNil(L, ctx->desired.qdd); return 1;
    case F_x_d: pushOrNil(L, ctx->desired.x); return 1;
    case F_xd_d: pushOrNil(L, ctx->desired.xd); return 1;
    case F_xdd_d: pushOrNil(L, ctx->desired.xdd); return 1;
    case F_gains: lua_getiuservalue(L, 1, 1); return 1;
    case F_M: pushMatrix(L, cached(c, id, c->M, [&] { return m.massMatrix(); })); return 1;
    case F_Cqd: pushVector(L, cached(c, id, c->Cqd, [&] { return m.coriolisTimesQdot(); })); return 1;
    case F_g: pushVector(L, cached(c, id, c->g, [&] { return m.gravityTorque(); })); return 1;
    case F_J: pushMatrix(L, cached(c, id, c->J, [&] { return m.jacobian(); })); return 1;
    case F_Jdqd: pushVector(L, cached(c, id, c->Jdqd, [&] { return m.jacobianDotTimesQdot(); })); return 1;
    case F_x: pushVector(L, cached(c, id, c->x, [&] { return m.taskPosition(); })); return 1;
    case F_xdot: pushVector(L, cached(c, id, c->xdot, [&] { return m.taskVelocity(); })); return 1;
    case F_Lambda:
      try {
        pushMatrix(L, cached(c, id, c->Lambda, [&] { return m.taskInertia(); }));
      } catch (const std::domain_error& e) {
        throw LuaError(cat("ctx.Lambda at t = ", formatNumber(ctx->t), " s, q = ", formatVector(ctx->q), ": ", e.what()));
      }
      return 1;
    case F_inverse_dynamics:
    case F_forward_dynamics:
    case F_report:
    case F_jdot_qd:
      lua_pushvalue(L, 2);
      lua_rawget(L, lua_upvalueindex(2));  // the methods table
      return 1;
    default:
      if (id && pushQueryById(L, m, id)) return 1;
  }
  // At most 65 bytes of the key are copied: a key of megabytes must not cost a copy per lookup
  // (a loop of pcall(ctx[key]) would do that work uncharged by the sandbox's budgets).
  std::size_t keyLength = 0;
  const char* keyBytes = lua_type(L, 2) == LUA_TSTRING ? lua_tolstring(L, 2, &keyLength) : nullptr;
  std::string key = keyBytes ? std::string(keyBytes, std::min<std::size_t>(keyLength, 65)) : typeName(L, 2);
  std::vector<std::string> names(kFieldNames + 1, kFieldNames + F_count);
  // A hint only for keys of a name's length: the edit distance costs |key| * |name| steps.
  // The field meant first (xd -> xdot), then the fields spelt alike.
  std::string hint = key.size() <= 64 ? meantField(key) : "";
  if (key.size() <= 64) {
    const std::vector<std::string> meant = splitHints(hint);
    for (const std::string& h : splitHints(closestMatch(key, names)))
      if (std::find(meant.begin(), meant.end(), h) == meant.end()) hint += (hint.empty() ? "" : "' or '") + h;
  }
  if (key.size() > 64) key = key.substr(0, 64) + "...";
  throw LuaError(cat("Context has no field '", key, "'", hint.empty() ? "" : "; did you mean '" + hint + "'?",
                     " (fields: ", joinNames(names), ")"));
}

int contextNewindex(lua_State*) {
  throw LuaError("Context is read-only: compute into local variables instead");
}

int contextInverseDynamics(lua_State* L) {
  const ControlContext* ctx;
  selfContext(L, &ctx);
  Vec qdd = argVector(L, 2);
  if (qdd.size() != ctx->model.dof())
    throw ArgError(2, cat("qdd must have ", ctx->model.dof(), " values, got ", qdd.size()));
  pushVector(L, ctx->model.inverseDynamics(qdd));
  return 1;
}

int contextJdotQd(lua_State* L) {
  const ControlContext* ctx;
  selfContext(L, &ctx);
  return pushJdotQd(L, ctx->model);
}

int contextForwardDynamics(lua_State* L) {
  const ControlContext* ctx;
  selfContext(L, &ctx);
  Vec tau = argVector(L, 2);
  if (tau.size() != ctx->model.dof())
    throw ArgError(2, cat("tau must have ", ctx->model.dof(), " values, got ", tau.size()));
  pushVector(L, ctx->model.forwardDynamics(tau));
  return 1;
}

/// ctx:report(kind, detail): an event of the run (shown in result.events). The controller may be
/// a student's: the event's size and the number of events are bounded (the memory they take is
/// the lab's, outside the sandbox's limit).
constexpr std::size_t kMaxEventKind = 64, kMaxEventDetail = 256, kMaxEvents = 10000;

/// The kinds the engine reports itself (engine/simulation.cpp, the controllers), which the
/// practice run and the labs read as the engine's word: a controller's ctx:report cannot use them
/// (a student's detail would be shown as the engine's note).
constexpr const char* kEngineEventKinds[] = {"singularity", "singularity_crossed", "saturation", "ik_failed"};

bool engineEventKind(std::string_view kind) {
  return std::any_of(std::begin(kEngineEventKinds), std::end(kEngineEventKinds),
                     [&](const char* k) { return kind == k; });
}

int contextReport(lua_State* L) {
  const ControlContext* ctx;
  selfContext(L, &ctx);
  if (lua_type(L, 2) != LUA_TSTRING) typeError(L, 2, "string");
  if (!lua_isnoneornil(L, 3) && lua_type(L, 3) != LUA_TSTRING) typeError(L, 3, "string");
  std::size_t kindBytes = 0;
  const char* kind = lua_tolstring(L, 2, &kindBytes);
  if (engineEventKind(std::string_view(kind, kindBytes)))
    throw ArgError(2, cat("kind '", kind, "' is reserved for the engine's own events (singularity, "
                          "singularity_crossed, saturation, ik_failed); report under another name"));
  if (ctx->events.size() >= kMaxEvents)
    throw LuaError(cat("ctx:report: more than ", kMaxEvents, " events in one run"));
  // Only the first bytes are copied, however long the strings are.
  auto cut = [L](int idx, std::size_t max) {
    std::size_t n = 0;
    const char* s = lua_isnoneornil(L, idx) ? "" : lua_tolstring(L, idx, &n);
    return n > max ? std::string(s, max) + "..." : std::string(s, n);
  };
  ctx->report(cut(2, kMaxEventKind), cut(3, kMaxEventDetail));
  return 0;
}

int contextTostring(lua_State* L) {
  auto* c = static_cast<LuaContext*>(testUserdata(L, 1, kContextType));
  if (!c) typeError(L, 1, "Context");
  const ControlContext* ctx = c->live();
  std::string s = ctx ? cat("Context at t = ", formatNumber(ctx->t), " s, q = ", formatVector(ctx->q))
                      : std::string("Context (expired)");
  lua_pushstring(L, s.c_str());
  return 1;
}

/// Pushes a plain-table copy of the value at idx (same state), for ctx.gains.
void pushGainsCopy(lua_State* L, int idx) {
  if (!idx || lua_isnoneornil(L, idx)) {
    lua_pushnil(L);
    return;
  }
  copyValueOrThrow(L, idx, L);
}

}  // namespace

void registerContext(lua_State* L) {
  newMetatable(L, kContextType);
  lua_pushcfunction(L, gcUserdata<LuaContext>), lua_setfield(L, -2, "__gc");
  lua_createtable(L, 0, F_count);
  for (int i = 1; i < F_count; ++i) {
    lua_pushinteger(L, i);
    lua_setfield(L, -2, kFieldNames[i]);
  }
  lua_newtable(L);
  const luaL_Reg methods[] = {{"inverse_dynamics", wrap<contextInverseDynamics>},
                              {"forward_dynamics", wrap<contextForwardDynamics>},
                              {"report", wrap<contextReport>},
                              {"jdot_qd", wrap<contextJdotQd>},
                              {nullptr, nullptr}};
  setFunctions(L, methods);
  lua_pushcclosure(L, wrap<contextIndex>, 2), lua_setfield(L, -2, "__index");
  lua_pushcfunction(L, wrap<contextNewindex>), lua_setfield(L, -2, "__newindex");
  lua_pushcfunction(L, wrap<contextTostring>), lua_setfield(L, -2, "__tostring");
  lua_pop(L, 1);
}

// ---- The contract's context functions ------------------------------------------------------

void pushControlContext(lua_State* L, const ControlContext& ctx, int gainsIdx) {
  if (gainsIdx) gainsIdx = lua_absindex(L, gainsIdx);
  LuaContext* c = newContext(L, std::make_shared<ContextSlot>());
  bind(c, ctx);
  pushGainsCopy(L, gainsIdx);
  lua_setiuservalue(L, -2, 1);
}

const ControlContext* toControlContext(lua_State* L, int idx) {
  auto* c = static_cast<LuaContext*>(testUserdata(L, idx, kContextType));
  return c ? c->live() : nullptr;
}

void expireControlContext(lua_State* L, int idx) {
  if (auto* c = static_cast<LuaContext*>(testUserdata(L, idx, kContextType))) c->slot->ctx = nullptr;
}

/// For copyValue: a context in `to` over the same sample as the live context at idx in `from`
/// (sharing its slot, so it expires with it), its gains copied by the caller. Returns false if
/// idx is not a context.
bool copyContext(lua_State* from, int idx, lua_State* to) {
  auto* c = static_cast<LuaContext*>(testUserdata(from, idx, kContextType));
  if (!c) return false;
  LuaContext* copy = newContext(to, c->slot);
  copy->generation = c->generation;
  return true;
}

// ---- LuaFunctionController -------------------------------------------------------------------

namespace {

/// The name a user would recognise: the global holding the function, else where it is defined.
constexpr const char* kFunctionNames = "osclab.function_names";

std::string functionName(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  std::string found;
  if (lua_getfield(L, LUA_REGISTRYINDEX, kFunctionNames) == LUA_TTABLE) {
    lua_pushvalue(L, idx);
    if (lua_rawget(L, -2) == LUA_TSTRING) found = lua_tostring(L, -1);
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
  if (!found.empty()) return found;
  lua_pushglobaltable(L);
  lua_pushnil(L);
  while (lua_next(L, -2)) {
    if (lua_rawequal(L, -1, idx) && lua_type(L, -2) == LUA_TSTRING) {
      found = lua_tostring(L, -2);
      lua_pop(L, 2);
      break;
    }
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
  if (!found.empty()) return found;
  lua_Debug ar;
  lua_pushvalue(L, idx);
  lua_getinfo(L, ">S", &ar);
  if (ar.currentline < 0 && ar.linedefined < 0) return "C function";
  return cat("function defined at ", ar.short_src, ":", ar.linedefined);
}

}  // namespace

void nameFunction(lua_State* L, int idx, const std::string& name) {
  idx = lua_absindex(L, idx);
  if (lua_getfield(L, LUA_REGISTRYINDEX, kFunctionNames) != LUA_TTABLE) {
    lua_pop(L, 1);
    lua_newtable(L);
    lua_createtable(L, 0, 1);
    lua_pushliteral(L, "k");
    lua_setfield(L, -2, "__mode");
    lua_setmetatable(L, -2);
    lua_pushvalue(L, -1);
    lua_setfield(L, LUA_REGISTRYINDEX, kFunctionNames);
  }
  lua_pushvalue(L, idx);
  lua_pushlstring(L, name.data(), name.size());
  lua_rawset(L, -3);
  lua_pop(L, 1);
}

LuaFunctionController::LuaFunctionController(lua_State* L, int idx, int gainsIdx) : L_(L) {
  idx = lua_absindex(L, idx);
  if (gainsIdx) gainsIdx = lua_absindex(L, gainsIdx);
  if (lua_type(L, idx) == LUA_TFUNCTION) {
    name_ = functionName(L, idx);
    lua_pushvalue(L, idx);
    functionRef_ = luaL_ref(L, LUA_REGISTRYINDEX);
  } else {
    Options o(L, idx, 1, {"torque", "name", "reset"}, "option 'controller'");
    if (o.push("torque") != LUA_TFUNCTION) {
      std::string got = typeName(L, -1);
      lua_pop(L, 1);
      o.fail("torque", "function(ctx) returning the joint torques expected, got " + got);
    }
    name_ = o.has("name") ? o.string("name", "") : functionName(L, -1);
    functionRef_ = luaL_ref(L, LUA_REGISTRYINDEX);
    int t = o.push("reset");
    if (t == LUA_TFUNCTION) {
      resetRef_ = luaL_ref(L, LUA_REGISTRYINDEX);
    } else {
      std::string got = typeName(L, -1);
      lua_pop(L, 1);
      if (t != LUA_TNIL) o.fail("reset", "function expected, got " + got);
    }
  }
  newContext(L, std::make_shared<ContextSlot>());
  pushGainsCopy(L, gainsIdx);
  lua_setiuservalue(L, -2, 1);
  contextRef_ = luaL_ref(L, LUA_REGISTRYINDEX);
}

LuaFunctionController::~LuaFunctionController() {
  luaL_unref(L_, LUA_REGISTRYINDEX, functionRef_);
  luaL_unref(L_, LUA_REGISTRYINDEX, resetRef_);
  luaL_unref(L_, LUA_REGISTRYINDEX, contextRef_);
}

void LuaFunctionController::reset() {
  if (resetRef_ == LUA_NOREF) return;
  int top = lua_gettop(L_);
  lua_rawgeti(L_, LUA_REGISTRYINDEX, resetRef_);
  if (lua_pcall(L_, 0, 0, 0) != LUA_OK) {
    std::string msg = lua_type(L_, -1) == LUA_TSTRING ? lua_tostring(L_, -1) : "(error object is not a string)";
    lua_settop(L_, top);
    throw std::runtime_error(cat("controller '", name_, "': reset failed: ", msg));
  }
  lua_settop(L_, top);
}

/// Runs inside lua_pcall: no C++ object with a destructor is alive where this function, or the
/// Lua function it calls, raises.
int LuaFunctionController::callProtected(lua_State* L) {
  auto* self = static_cast<LuaFunctionController*>(lua_touserdata(L, 1));
  lua_rawgeti(L, LUA_REGISTRYINDEX, self->functionRef_);
  lua_rawgeti(L, LUA_REGISTRYINDEX, self->contextRef_);
  bind(static_cast<LuaContext*>(lua_touserdata(L, -1)), *self->ctx_);
  lua_call(L, 1, 1);
  const auto n = self->ctx_->q.size();
  if (MatrixData* v = testVector(L, -1); v && v->rows == static_cast<lua_Integer>(n)) {  // the common case: no conversion
    self->tau_ = v->vec();
    return 0;
  }
  bool ok;
  {
    std::string error;
    ok = toVector(L, -1, self->tau_, error);
    if (!ok) {
      if (lua_isnil(L, -1)) error = "nothing (nil)";
      else if (error.rfind("vector expected, got ", 0) == 0) error = error.substr(21);
      self->error_ = cat("controller '", self->name_, "' returned ", error, ", expected a vector of ", n,
                         " joint torques");
    } else if (self->tau_.size() != static_cast<Eigen::Index>(n)) {
      ok = false;
      self->error_ = cat("controller '", self->name_, "' returned ", self->tau_.size(), " torques, expected ", n);
    }
  }
  if (!ok) {
    // The refused torques and the function that returned them: whose mistake it is, by identity.
    lua_rawgeti(L, LUA_REGISTRYINDEX, self->functionRef_);
    noteRefusal(L, -2, -1);
    lua_pushstring(L, self->error_.c_str());
    return lua_error(L);
  }
  return 0;
}

Vec LuaFunctionController::torque(const ControlContext& ctx) {
  lua_State* L = L_;
  int top = lua_gettop(L);
  ctx_ = &ctx;
  lua_pushcfunction(L, callProtected);
  lua_pushlightuserdata(L, this);
  int status = lua_pcall(L, 1, 0, 0);
  // Expire the context whatever happened: a ctx kept by the script must not outlive the sample.
  lua_rawgeti(L, LUA_REGISTRYINDEX, contextRef_);
  static_cast<LuaContext*>(lua_touserdata(L, -1))->slot->ctx = nullptr;
  if (status != LUA_OK) {
    std::string msg = lua_type(L, top + 1) == LUA_TSTRING ? lua_tostring(L, top + 1)
                                                          : "(error object is a " + typeName(L, top + 1) + ")";
    lua_settop(L, top);
    if (msg.rfind("controller '", 0) == 0) throw std::runtime_error(msg);
    throw std::runtime_error(cat("controller '", name_, "' raised an error: ", msg));
  }
  lua_settop(L, top);
  return tau_;
}

}  // namespace osclab::lua
