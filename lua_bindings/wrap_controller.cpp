// The built-in controllers of the lecture notes for Lua, their gains as named fields
// (ctrl.kp, ctrl.singularity.method, ...), and ctrl:with{...} for a copy with other gains.
// The control laws are documented where they are implemented, in engine/controllers/.
#include <cstring>
#include <map>

#include "engine/controllers/controllers.hpp"
#include "lua_bindings/bindings.hpp"

namespace osclab::lua {

const TypeInfo kControllerType{"osclab.Controller", "Controller"};

LuaBuiltinController* testBuiltinController(lua_State* L, int idx) {
  return static_cast<LuaBuiltinController*>(testUserdata(L, idx, kControllerType));
}

namespace {

/// Reads gains from an option table and records the values used (defaults included) in the table
/// at `out`, which becomes the controller's gains fields.
class GainReader {
 public:
  GainReader(lua_State* L, const Options& o, int out) : L_(L), o_(o), out_(out) {}

  Vec gain(const char* key, bool required) {
    if (required && !o_.has(key)) o_.missing(key, "a number or a vector, one entry per joint or task coordinate");
    Vec v = o_.gain(key, Vec());
    if (v.size()) pushVector(L_, v);
    else lua_pushnil(L_);
    lua_setfield(L_, out_, key);
    return v;
  }
  double number(const char* key, double fallback) {
    double x = o_.number(key, fallback);
    lua_pushnumber(L_, x);
    lua_setfield(L_, out_, key);
    return x;
  }
  int integer(const char* key, int fallback) {
    int i = o_.integer(key, fallback);
    if (i < 1) o_.fail(key, cat("must be >= 1, got ", i));
    lua_pushinteger(L_, i);
    lua_setfield(L_, out_, key);
    return i;
  }
  bool boolean(const char* key, bool fallback) {
    bool b = o_.boolean(key, fallback);
    lua_pushboolean(L_, b);
    lua_setfield(L_, out_, key);
    return b;
  }
  std::string choice(const char* key, const std::vector<const char*>& choices, const char* fallback) {
    std::string s = o_.choice(key, choices, fallback);
    lua_pushstring(L_, s.c_str());
    lua_setfield(L_, out_, key);
    return s;
  }

  /// A Trajectory (or a trajectory written in Lua: a table { at = f, dim, ... }) given for `key`,
  /// recorded as given; null when the option holds something else (read it as a gain then).
  TrajectoryPtr trajectory(const char* key) {
    TrajectoryPtr t;
    const int type = o_.push(key);
    if (testUserdata(L_, -1, kTrajectoryType)) t = argTrajectory(L_, lua_gettop(L_));
    else if (type == LUA_TTABLE && lua_getfield(L_, -1, "at") != LUA_TNIL) {
      lua_pop(L_, 1);
      t = tableTrajectory(L_, -1, o_.arg(), cat("option '", key, "'"));
    } else if (type == LUA_TTABLE) {
      lua_pop(L_, 1);
    }
    if (t) lua_setfield(L_, out_, key);
    else lua_pop(L_, 1);
    return t;
  }

  /// singularity = { method, max_damping, threshold, eigenvalue_floor }
  SingularityHandling singularity() {
    SingularityHandling s;
    lua_newtable(L_);
    int sub = lua_gettop(L_);
    int t = o_.push("singularity");
    if (t != LUA_TNIL) {
      Options so(L_, -1, o_.arg(), {"method", "max_damping", "threshold", "eigenvalue_floor", "max_condition"},
                 "option 'singularity'");
      GainReader r(L_, so, sub);
      std::string m = r.choice("method", {"none", "damped_least_squares", "truncation", "condition_clamp"}, "none");
      s.method = m == "none" ? SingularityHandling::Method::None
                 : m == "damped_least_squares" ? SingularityHandling::Method::DampedLeastSquares
                 : m == "truncation"           ? SingularityHandling::Method::Truncation
                                               : SingularityHandling::Method::ConditionClamp;
      s.maxDamping = r.number("max_damping", s.maxDamping);
      s.threshold = r.number("threshold", s.threshold);
      s.eigenvalueFloor = r.number("eigenvalue_floor", s.eigenvalueFloor);
      s.maxCondition = r.number("max_condition", s.maxCondition);
    } else {
      // Record the defaults, so ctrl.singularity.method reads "none".
      lua_pushstring(L_, "none"), lua_setfield(L_, sub, "method");
      lua_pushnumber(L_, s.maxDamping), lua_setfield(L_, sub, "max_damping");
      lua_pushnumber(L_, s.threshold), lua_setfield(L_, sub, "threshold");
      lua_pushnumber(L_, s.eigenvalueFloor), lua_setfield(L_, sub, "eigenvalue_floor");
      lua_pushnumber(L_, s.maxCondition), lua_setfield(L_, sub, "max_condition");
    }
    lua_pop(L_, 1);  // the option value
    lua_setfield(L_, out_, "singularity");
    return s;
  }

 private:
  lua_State* L_;
  const Options& o_;
  int out_;
};

using Builder = std::unique_ptr<Controller> (*)(GainReader&);

std::unique_ptr<Controller> buildAlphaBeta(GainReader& r) {
  AlphaBetaGains g;
  g.kp = r.number("kp", g.kp);
  g.kv = r.number("kv", g.kv);
  return makeAlphaBeta(g);
}

std::unique_ptr<Controller> buildJointPD(GainReader& r) {
  JointPDGains g;
  g.kp = r.gain("kp", true);
  g.kv = r.gain("kv", true);
  g.gravityCompensation = r.boolean("gravity_compensation", false);
  return makeJointPD(g);
}

std::unique_ptr<Controller> buildComputedTorque(GainReader& r) {
  ComputedTorqueGains g;
  g.kp = r.gain("kp", true);
  g.kv = r.gain("kv", true);
  return makeComputedTorque(g);
}

std::unique_ptr<Controller> buildJointSpaceIK(GainReader& r) {
  JointSpaceIKGains g;
  g.kp = r.gain("kp", true);
  g.kv = r.gain("kv", true);
  g.elbowUp = r.boolean("elbow_up", true);
  g.acceleration = r.choice("acceleration", {"analytic", "numerical_difference"}, "analytic") == "analytic"
                       ? JointSpaceIKGains::Acceleration::Analytic
                       : JointSpaceIKGains::Acceleration::NumericalDifference;
  g.ikIterations = r.integer("ik_iterations", g.ikIterations);
  g.ikTolerance = r.number("ik_tolerance", g.ikTolerance);
  g.singularity = r.singularity();
  return makeJointSpaceIK(g);
}

std::unique_ptr<Controller> buildInverseJacobian(GainReader& r) {
  InverseJacobianGains g;
  g.kp = r.gain("kp", true);
  g.kv = r.gain("kv", true);
  g.jointDamping = r.gain("joint_damping", false);
  g.gravityCompensation = r.boolean("gravity_compensation", true);
  g.singularity = r.singularity();
  return makeInverseJacobian(g);
}

std::unique_ptr<Controller> buildJacobianTranspose(GainReader& r) {
  JacobianTransposeGains g;
  g.stiffness = r.gain("stiffness", true);
  g.damping = r.gain("damping", true);
  g.jointDamping = r.gain("joint_damping", false);
  g.gravityCompensation = r.boolean("gravity_compensation", false);
  return makeJacobianTranspose(g);
}

std::unique_ptr<Controller> buildCartesianComputedTorque(GainReader& r) {
  CartesianComputedTorqueGains g;
  g.kp = r.gain("kp", true);
  g.kv = r.gain("kv", true);
  std::string jdot = r.choice("jdot", {"simbody", "finite_difference", "auto_diff"}, "simbody");
  g.jdot = jdot == "simbody" ? JdotSource::Simbody
           : jdot == "finite_difference" ? JdotSource::FiniteDifference
                                         : JdotSource::AutoDiff;
  g.singularity = r.singularity();
  g.postureTrajectory = r.trajectory("posture");
  if (!g.postureTrajectory) g.posture = r.gain("posture", false);
  g.posturekp = r.gain("posture_kp", false);
  g.posturekv = r.gain("posture_kv", false);
  g.orientation = orientationErrorFromName(
      r.choice("orientation_error", {"rotation_vector", "quaternion", "euler_zyx"}, "rotation_vector"));
  g.directions = r.gain("directions", false);
  return makeCartesianComputedTorque(g);
}

std::unique_ptr<Controller> buildZeroTorque(GainReader&) { return std::make_unique<ZeroTorque>(); }

struct Kind {
  Builder build;
  std::vector<const char*> options;
};

const std::map<std::string, Kind>& kinds() {
  static const std::map<std::string, Kind> k = {
      {"alpha_beta", {buildAlphaBeta, {"kp", "kv"}}},
      {"joint_pd", {buildJointPD, {"kp", "kv", "gravity_compensation"}}},
      {"computed_torque", {buildComputedTorque, {"kp", "kv"}}},
      {"joint_space_ik",
       {buildJointSpaceIK, {"kp", "kv", "elbow_up", "acceleration", "ik_iterations", "ik_tolerance", "singularity"}}},
      {"inverse_jacobian",
       {buildInverseJacobian, {"kp", "kv", "joint_damping", "gravity_compensation", "singularity"}}},
      {"jacobian_transpose",
       {buildJacobianTranspose, {"stiffness", "damping", "joint_damping", "gravity_compensation"}}},
      {"cartesian_computed_torque",
       {buildCartesianComputedTorque, {"kp", "kv", "jdot", "singularity", "posture", "posture_kp", "posture_kv",
                                         "orientation_error", "directions"}}},
      {"zero_torque", {buildZeroTorque, {}}},
  };
  return k;
}

/// Builds a controller of `kind` from the option table at index 1 (nil: all defaults) and
/// pushes it. User value 1: the gains used; user value 2: a copy of the options given.
int buildController(lua_State* L, const std::string& kind) {
  const Kind& k = kinds().at(kind);
  if (lua_isnoneornil(L, 1)) {
    lua_settop(L, 0);
    lua_newtable(L);
  }
  Options o(L, 1, 1, k.options);
  lua_newtable(L);
  int gains = lua_gettop(L);
  GainReader reader(L, o, gains);
  auto* c = newUserdata<LuaBuiltinController>(L, kControllerType, 2);
  c->kind = kind;
  c->controller = k.build(reader);
  lua_pushvalue(L, gains);
  lua_setiuservalue(L, -2, 1);
  lua_newtable(L);  // shallow copy of the options, for :with
  lua_pushnil(L);
  while (lua_next(L, 1)) {
    lua_pushvalue(L, -2);
    lua_insert(L, -2);
    lua_rawset(L, -4);
  }
  lua_setiuservalue(L, -2, 2);
  return 1;
}

template <const char* Kind>
int constructor(lua_State* L) {
  return buildController(L, Kind);
}

LuaBuiltinController* selfController(lua_State* L) {
  auto* c = testBuiltinController(L, 1);
  if (!c) typeError(L, 1, "Controller");
  return c;
}

/// ctrl:with{ kp = 400 }: the same controller with some gains changed.
int controllerWith(lua_State* L) {
  LuaBuiltinController* c = selfController(L);
  std::string kind = c->kind;
  if (!lua_istable(L, 2)) typeError(L, 2, "table of gains");
  lua_getiuservalue(L, 1, 2);  // original options
  lua_newtable(L);
  int merged = lua_gettop(L);
  for (int src : {merged - 1, 2}) {
    lua_pushnil(L);
    while (lua_next(L, src)) {
      lua_pushvalue(L, -2);
      lua_insert(L, -2);
      lua_rawset(L, merged);
    }
  }
  lua_replace(L, 1);
  lua_settop(L, 1);
  try {
    return buildController(L, kind);
  } catch (const ArgError& e) {
    throw ArgError(2, e.what());  // the user's argument of the method call
  }
}

int controllerIndex(lua_State* L) {  // upvalue 1: methods
  LuaBuiltinController* c = selfController(L);
  lua_pushvalue(L, 2);
  if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TNIL) return 1;
  lua_pop(L, 1);
  const char* key = lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : "";
  if (!std::strcmp(key, "name")) return lua_pushstring(L, c->controller->name().c_str()), 1;
  if (!std::strcmp(key, "kind")) return lua_pushstring(L, c->kind.c_str()), 1;
  lua_getiuservalue(L, 1, 1);
  if (!std::strcmp(key, "gains")) {
    copyValueOrThrow(L, -1, L);
    return 1;
  }
  lua_pushvalue(L, 2);
  int t = lua_rawget(L, -2);
  if (t == LUA_TTABLE) copyValueOrThrow(L, -1, L);  // nested (singularity): a copy, gains are fixed
  if (t != LUA_TNIL || (lua_type(L, 2) == LUA_TSTRING && std::find_if(kinds().at(c->kind).options.begin(),
                                                                      kinds().at(c->kind).options.end(),
                                                                      [&](const char* o) { return !std::strcmp(o, key); }) !=
                                                             kinds().at(c->kind).options.end()))
    return 1;  // a gain (nil for an optional one not given)
  std::vector<std::string> names(kinds().at(c->kind).options.begin(), kinds().at(c->kind).options.end());
  names.insert(names.end(), {"name", "kind", "gains", "with"});
  std::string hint = closestMatch(key, names);
  throw LuaError(cat("Controller '", c->kind, "' has no field '", key, "'",
                     hint.empty() ? "" : "; did you mean '" + hint + "'?", " (fields: ", joinNames(names), ")"));
}

int controllerNewindex(lua_State* L) {
  throw LuaError(cat("Controller gains are read-only: make a changed copy with ctrl:with{ ",
                     lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : "kp", " = ... }"));
}

int controllerTostring(lua_State* L) {
  LuaBuiltinController* c = selfController(L);
  std::string s = cat("Controller '", c->controller->name(), "' (osclab.", c->kind, ")");
  lua_pushstring(L, s.c_str());
  return 1;
}

char kAlphaBeta[] = "alpha_beta";
char kJointPD[] = "joint_pd";
char kComputedTorque[] = "computed_torque";
char kJointSpaceIK[] = "joint_space_ik";
char kInverseJacobian[] = "inverse_jacobian";
char kJacobianTranspose[] = "jacobian_transpose";
char kCartesianComputedTorque[] = "cartesian_computed_torque";
char kZeroTorque[] = "zero_torque";

}  // namespace

void registerControllers(lua_State* L) {
  newMetatable(L, kControllerType);
  lua_pushcfunction(L, gcUserdata<LuaBuiltinController>), lua_setfield(L, -2, "__gc");
  lua_newtable(L);
  const luaL_Reg methods[] = {{"with", wrap<controllerWith>}, {nullptr, nullptr}};
  setFunctions(L, methods);
  lua_pushcclosure(L, wrap<controllerIndex>, 1), lua_setfield(L, -2, "__index");
  lua_pushcfunction(L, wrap<controllerNewindex>), lua_setfield(L, -2, "__newindex");
  lua_pushcfunction(L, wrap<controllerTostring>), lua_setfield(L, -2, "__tostring");
  lua_pop(L, 1);

  const luaL_Reg fns[] = {{kAlphaBeta, wrap<constructor<kAlphaBeta>>},
                          {kJointPD, wrap<constructor<kJointPD>>},
                          {kComputedTorque, wrap<constructor<kComputedTorque>>},
                          {kJointSpaceIK, wrap<constructor<kJointSpaceIK>>},
                          {kInverseJacobian, wrap<constructor<kInverseJacobian>>},
                          {kJacobianTranspose, wrap<constructor<kJacobianTranspose>>},
                          {kCartesianComputedTorque, wrap<constructor<kCartesianComputedTorque>>},
                          {kZeroTorque, wrap<constructor<kZeroTorque>>},
                          {nullptr, nullptr}};
  setFunctions(L, fns);
}

}  // namespace osclab::lua
