// Desired motions for Lua: set points, quintic point-to-point, straight lines, circles,
// figure-eights and via points, joint-space or task-space.
#include <cstring>

#include "engine/orientation.hpp"
#include "lua_bindings/bindings.hpp"

namespace osclab::lua {

const TypeInfo kTrajectoryType{"osclab.Trajectory", "Trajectory"};

TrajectoryPtr argTrajectory(lua_State* L, int idx) {
  void* p = testUserdata(L, idx, kTrajectoryType);
  if (!p) typeError(L, idx, "Trajectory");
  return *static_cast<TrajectoryPtr*>(p);
}

namespace {

/// "file:line" where the function at idx is defined ("C function" for one written in C).
std::string definedAt(lua_State* L, int idx) {
  lua_Debug ar;
  lua_pushvalue(L, idx);
  lua_getinfo(L, ">S", &ar);
  if (ar.linedefined < 0) return "a C function";
  return cat(ar.short_src, ":", ar.linedefined);
}

/// A trajectory written in Lua: at(t) calls the function, which returns the position, velocity
/// and acceleration at t (vectors, or tables of dim numbers). Called inside lua_pcall, so a Lua
/// error never crosses the engine's C++ frames; a wrong return throws std::runtime_error naming
/// the function's file:line and t.
class LuaTrajectory final : public Trajectory {
 public:
  LuaTrajectory(lua_State* L, int fn, int dim, TrajectorySpace space, double duration)
      : L_(L), dim_(dim), space_(space), duration_(duration), where_(definedAt(L, fn)) {
    lua_pushvalue(L, fn);
    ref_ = luaL_ref(L, LUA_REGISTRYINDEX);
  }
  ~LuaTrajectory() override { luaL_unref(L_, LUA_REGISTRYINDEX, ref_); }
  int dim() const override { return dim_; }
  TrajectorySpace space() const override { return space_; }
  double duration() const override { return duration_; }
  std::string describe() const override {
    return cat(space_ == TrajectorySpace::Joint ? "joint" : "task", " trajectory written in Lua (", where_, ")");
  }
  /// The thread that calls at() next (the one running osclab.simulate or traj:at).
  void callFrom(lua_State* L) const { L_ = L; }

  TrajectoryPoint at(double t) const override {
    lua_State* L = L_;
    const int top = lua_gettop(L);
    t_ = t;
    lua_pushcfunction(L, callProtected);
    lua_pushlightuserdata(L, const_cast<LuaTrajectory*>(this));
    const int status = lua_pcall(L, 1, 0, 0);
    if (status != LUA_OK) {
      std::string msg = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "(error object is a " + typeName(L, -1) + ")";
      lua_settop(L, top);
      if (msg.rfind(prefix(), 0) == 0) throw std::runtime_error(msg);
      throw std::runtime_error(cat(prefix(), " raised an error at t = ", t, " s: ", msg));
    }
    lua_settop(L, top);
    return point_;
  }

 private:
  std::string prefix() const { return cat("trajectory function (", where_, ")"); }

  /// Runs inside lua_pcall: no C++ object with a destructor is alive where this raises.
  static int callProtected(lua_State* L) {
    auto* self = static_cast<LuaTrajectory*>(lua_touserdata(L, 1));
    const int base = lua_gettop(L);
    lua_rawgeti(L, LUA_REGISTRYINDEX, self->ref_);
    lua_pushnumber(L, self->t_);
    lua_call(L, 1, LUA_MULTRET);
    if (!self->read(L, base)) {
      lua_pushstring(L, self->error_.c_str());
      return lua_error(L);
    }
    return 0;
  }

  /// Reads the function's returns above `base` into point_; false with error_ set if they are wrong.
  bool read(lua_State* L, int base) const {
    static const char* const kWhat[] = {"position", "velocity", "acceleration"};
    const int count = lua_gettop(L) - base;
    const std::string expected = cat("expected 3: position, velocity and acceleration, each a vector of ", dim_);
    if (count != 3) {
      error_ = cat(prefix(), " at t = ", t_, " s returned ", count, count == 1 ? " value" : " values", "; ", expected);
      return false;
    }
    Vec* out[] = {&point_.position, &point_.velocity, &point_.acceleration};
    for (int i = 0; i < 3; ++i) {
      std::string error;
      if (!toVector(L, base + 1 + i, *out[i], error)) {
        error_ = cat(prefix(), " at t = ", t_, " s returned a ", kWhat[i], " that is not a vector (",
                     lua_isnil(L, base + 1 + i) ? "nil" : error, "); ", expected);
        return false;
      }
      if (out[i]->size() != dim_) {
        error_ = cat(prefix(), " at t = ", t_, " s returned a ", kWhat[i], " of ", out[i]->size(), " entries; ",
                     expected, " (the trajectory's dim)");
        return false;
      }
      for (int k = 0; k < dim_; ++k)
        if (!std::isfinite((*out[i])[k])) {
          error_ = cat(prefix(), " at t = ", t_, " s returned a non-finite ", kWhat[i], " (entry ", k + 1, " = ",
                       formatNumber((*out[i])[k]), ")");
          return false;
        }
    }
    return true;
  }

  mutable lua_State* L_;
  int ref_ = LUA_NOREF, dim_;
  TrajectorySpace space_;
  double duration_;
  std::string where_;
  // Per-call data handed to callProtected.
  mutable double t_ = 0;
  mutable TrajectoryPoint point_;
  mutable std::string error_;
};

int pushTrajectory(lua_State* L, TrajectoryPtr t) {
  newUserdata<TrajectoryPtr>(L, kTrajectoryType, 0, std::move(t));
  return 1;
}

TrajectorySpace spaceOption(const Options& o, const char* fallback) {
  return o.choice("space", {"joint", "task"}, fallback) == "joint" ? TrajectorySpace::Joint : TrajectorySpace::Task;
}

/// set_point{ q = ... } (joint), set_point{ x = ... } (task), or set_point{ target = ..., space = ... }.
int setPointFn(lua_State* L) {
  Options o(L, 1, 1, {"q", "x", "target", "space"});
  int given = o.has("q") + o.has("x") + o.has("target");
  if (given != 1)
    throw ArgError(1, cat("give exactly one of 'q' (joint set point), 'x' (task set point) or 'target' (with "
                          "'space'), got ", given));
  if (o.has("q")) {
    if (o.has("space")) o.fail("space", "not used with 'q' (a joint set point)");
    return pushTrajectory(L, setPoint(TrajectorySpace::Joint, o.vector("q")));
  }
  if (o.has("x")) {
    if (o.has("space")) o.fail("space", "not used with 'x' (a task set point)");
    return pushTrajectory(L, setPoint(TrajectorySpace::Task, o.vector("x")));
  }
  return pushTrajectory(L, setPoint(spaceOption(o, "joint"), o.vector("target")));
}

/// Minimum-jerk point to point: p = p0 + (p1 - p0) s, s = 10 tau^3 - 15 tau^4 + 6 tau^5.
int quinticFn(lua_State* L) {
  Options o(L, 1, 1, {"from", "to", "duration", "start_time", "space"});
  return pushTrajectory(L, quintic(spaceOption(o, "joint"), o.vector("from"), o.vector("to"), o.number("duration"),
                                   o.number("start_time", 0.0)));
}

/// straight_line{ from, to, duration, start_time, timing = "quintic" | "constant_speed" |
/// "trapezoidal", blend (fraction of the duration spent accelerating, trapezoidal) or
/// acceleration (during the blends, trapezoidal) }.
int straightLineFn(lua_State* L) {
  Options o(L, 1, 1, {"from", "to", "duration", "start_time", "timing", "blend", "acceleration"});
  const Vec from = o.vector("from"), to = o.vector("to");
  const double duration = o.number("duration");
  LineTiming timing;
  const std::string kind = o.choice("timing", {"quintic", "constant_speed", "trapezoidal"}, "quintic");
  if (kind != "trapezoidal")
    for (const char* key : {"blend", "acceleration"})
      if (o.has(key)) o.fail(key, "only for timing = \"trapezoidal\", not \"" + kind + "\"");
  if (kind == "constant_speed") timing.kind = LineTiming::Kind::ConstantSpeed;
  if (kind == "trapezoidal") {
    timing.kind = LineTiming::Kind::Trapezoidal;
    if (o.has("blend") && o.has("acceleration")) o.fail("acceleration", "give 'blend' or 'acceleration', not both");
    if (o.has("blend")) {
      timing.blend = o.number("blend");
      if (!(timing.blend > 0 && timing.blend <= 0.5))
        o.fail("blend", "the fraction of the duration spent accelerating must be in (0, 0.5], got " +
                            formatNumber(timing.blend));
    }
    if (o.has("acceleration") && from.size() == to.size() && duration > 0) {
      const double a = o.positive("acceleration", 1);
      try {
        timing.blend = trapezoidalBlend((to - from).norm(), duration, a);
      } catch (const std::invalid_argument& e) {
        o.fail("acceleration", std::string(e.what()).substr(std::strlen("straightLine: 'acceleration' ")));
      }
    }
  }
  return pushTrajectory(L, straightLine(from, to, duration, o.number("start_time", 0.0), timing));
}

/// A 3x3 rotation matrix argument.
Mat3 argRotation(lua_State* L, int idx) {
  const Mat R = argMatrix(L, idx);
  if (R.rows() != 3 || R.cols() != 3) throw ArgError(idx, cat("3x3 rotation matrix expected, got ", R.rows(), "x", R.cols()));
  return R;
}

Mat3 rotationOption(lua_State* L, const Options& o, const char* key) {
  if (!o.has(key)) o.missing(key, "a 3x3 rotation matrix");
  o.push(key);
  Mat R;
  std::string error;
  const bool ok = toMatrix(L, -1, R, error);
  lua_pop(L, 1);
  if (!ok) o.fail(key, error);
  if (R.rows() != 3 || R.cols() != 3) o.fail(key, cat("expected a 3x3 rotation matrix, got ", R.rows(), "x", R.cols()));
  return R;
}

/// pose_trajectory{ path, from, to, duration, start_time }: path for the position, slerp for the orientation.
int poseTrajectoryFn(lua_State* L) {
  Options o(L, 1, 1, {"path", "from", "to", "duration", "start_time"});
  if (!o.has("path")) o.missing("path", "a 3-D task-space Trajectory (straight_line, circle, ...)");
  o.push("path");
  void* p = testUserdata(L, -1, kTrajectoryType);
  if (!p) {
    const std::string got = typeName(L, -1);
    lua_pop(L, 1);
    o.fail("path", "Trajectory expected, got " + got);
  }
  TrajectoryPtr path = *static_cast<TrajectoryPtr*>(p);
  lua_pop(L, 1);
  return pushTrajectory(L, poseTrajectory(path, rotationOption(L, o, "from"), rotationOption(L, o, "to"),
                                          o.number("duration"), o.number("start_time", 0.0)));
}

/// osclab.orientation_error(R_d, R [, kind]): rotation_vector (default), quaternion or euler_zyx.
int orientationErrorFn(lua_State* L) {
  const Mat3 Rd = argRotation(L, 1), R = argRotation(L, 2);
  OrientationError kind = OrientationError::RotationVector;
  if (!lua_isnoneornil(L, 3)) {
    try {
      kind = orientationErrorFromName(checkString(L, 3));
    } catch (const std::invalid_argument& e) {
      throw ArgError(3, e.what());
    }
  }
  pushVector(L, orientationError(kind, Rd, R));
  return 1;
}

int logMapFn(lua_State* L) { return pushVector(L, logMap(argRotation(L, 1))), 1; }
int expMapFn(lua_State* L) {
  const Vec v = argVector(L, 1);
  if (v.size() != 3) throw ArgError(1, cat("3-vector expected, got ", v.size(), " entries"));
  return pushMatrix(L, expMap(v)), 1;
}
int eulerZyxFn(lua_State* L) { return pushVector(L, eulerZyx(argRotation(L, 1))), 1; }
int slerpFn(lua_State* L) {
  return pushMatrix(L, slerp(argRotation(L, 1), argRotation(L, 2), checkFinite(L, 3, "s"))), 1;
}

Vec centreOption(const Options& o) {
  if (o.has("centre") && o.has("center")) o.fail("center", "give 'centre' or 'center', not both");
  return o.has("center") ? o.vector("center") : o.vector("centre");
}

int circleFn(lua_State* L) {
  Options o(L, 1, 1, {"centre", "center", "radius", "period", "phase"});
  return pushTrajectory(L, circle(centreOption(o), o.number("radius"), o.number("period"), o.number("phase", 0.0)));
}

/// x = cx + a sin(w t), y = cy + b sin(2 w t) / 2, w = 2 pi / period.
int figureEightFn(lua_State* L) {
  Options o(L, 1, 1, {"centre", "center", "width", "height", "period"});
  return pushTrajectory(L, figureEight(centreOption(o), o.number("width"), o.number("height"), o.number("period")));
}

int viaPointsFn(lua_State* L) {
  Options o(L, 1, 1, {"points", "times", "space"});
  if (o.push("points") != LUA_TTABLE) {
    lua_pop(L, 1);
    o.missing("points", "a list of vectors");
  }
  int idx = lua_gettop(L);
  std::vector<Vec> points;
  for (lua_Integer i = 1; i <= static_cast<lua_Integer>(lua_rawlen(L, idx)); ++i) {
    lua_rawgeti(L, idx, i);
    Vec p;
    std::string error;
    if (!toVector(L, -1, p, error)) o.fail("points", cat("point ", i, ": ", error));
    points.push_back(p);
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
  Vec times = o.vector("times");
  return pushTrajectory(L, viaPoints(spaceOption(o, "joint"), points,
                                     std::vector<double>(times.data(), times.data() + times.size())));
}

const Trajectory& selfTrajectory(lua_State* L) {
  void* p = testUserdata(L, 1, kTrajectoryType);
  if (!p) typeError(L, 1, "Trajectory");
  return **static_cast<TrajectoryPtr*>(p);
}

/// traj:at(t) -> position, velocity, acceleration
int trajectoryAt(lua_State* L) {
  const Trajectory& t = selfTrajectory(L);
  callTrajectoryFrom(L, t);
  TrajectoryPoint p = t.at(checkFinite(L, 2, "t"));
  pushVector(L, p.position);
  pushVector(L, p.velocity);
  pushVector(L, p.acceleration);
  return 3;
}

int trajectoryIndex(lua_State* L) {  // upvalue 1: methods
  const Trajectory& t = selfTrajectory(L);
  lua_pushvalue(L, 2);
  if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TNIL) return 1;
  lua_pop(L, 1);
  const char* key = lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : "";
  if (!std::strcmp(key, "dim")) return lua_pushinteger(L, t.dim()), 1;
  if (!std::strcmp(key, "duration")) return lua_pushnumber(L, t.duration()), 1;
  if (!std::strcmp(key, "space")) return lua_pushstring(L, t.space() == TrajectorySpace::Joint ? "joint" : "task"), 1;
  if (!std::strcmp(key, "description")) return lua_pushstring(L, t.describe().c_str()), 1;
  throw LuaError(cat("Trajectory has no field '", key, "' (fields: dim, duration, space, description; method: at)"));
}

int trajectoryTostring(lua_State* L) {
  std::string s = "Trajectory: " + selfTrajectory(L).describe();
  lua_pushstring(L, s.c_str());
  return 1;
}

int trajectoryNewindex(lua_State* L) { throw LuaError(typeName(L, 1) + " is immutable"); }

/// osclab.trajectory{ at = function(t) return p, v, a end, dim = ..., space = "joint" | "task", duration = ... }
int trajectoryFn(lua_State* L) { return pushTrajectory(L, tableTrajectory(L, 1, 1, "")); }

}  // namespace

TrajectoryPtr tableTrajectory(lua_State* L, int idx, int arg, const std::string& where) {
  Options o(L, idx, arg, {"at", "dim", "space", "duration"}, where);
  if (o.push("at") != LUA_TFUNCTION) {
    const std::string got = typeName(L, -1);
    lua_pop(L, 1);
    o.fail("at", "function(t) returning position, velocity, acceleration expected, got " + got);
  }
  const int fn = lua_gettop(L);
  if (!o.has("dim")) o.missing("dim", "the number of coordinates: joints for a joint trajectory, task coordinates for a task one");
  const int dim = o.integer("dim", 0);
  if (dim < 1 || dim > 1000) o.fail("dim", cat("must be from 1 to 1000, got ", dim));
  const TrajectorySpace space = spaceOption(o, "joint");
  const double duration = o.nonNegative("duration", 0.0);
  TrajectoryPtr t = std::make_shared<LuaTrajectory>(L, fn, dim, space, duration);
  lua_pop(L, 1);
  return t;
}

TrajectoryPtr functionTrajectory(lua_State* L, int idx, int dim, TrajectorySpace space) {
  return std::make_shared<LuaTrajectory>(L, lua_absindex(L, idx), dim, space, 0.0);
}

void callTrajectoryFrom(lua_State* L, const Trajectory& t) {
  if (const auto* lt = dynamic_cast<const LuaTrajectory*>(&t)) lt->callFrom(L);
}

void registerTrajectories(lua_State* L) {
  newMetatable(L, kTrajectoryType);
  lua_pushcfunction(L, gcUserdata<TrajectoryPtr>), lua_setfield(L, -2, "__gc");
  lua_newtable(L);
  const luaL_Reg methods[] = {{"at", wrap<trajectoryAt>}, {nullptr, nullptr}};
  setFunctions(L, methods);
  lua_pushcclosure(L, wrap<trajectoryIndex>, 1), lua_setfield(L, -2, "__index");
  lua_pushcfunction(L, wrap<trajectoryNewindex>), lua_setfield(L, -2, "__newindex");
  lua_pushcfunction(L, wrap<trajectoryTostring>), lua_setfield(L, -2, "__tostring");
  lua_pop(L, 1);

  const luaL_Reg fns[] = {{"set_point", wrap<setPointFn>},       {"quintic", wrap<quinticFn>},
                          {"straight_line", wrap<straightLineFn>}, {"circle", wrap<circleFn>},
                          {"figure_eight", wrap<figureEightFn>},   {"via_points", wrap<viaPointsFn>},
                          {"pose_trajectory", wrap<poseTrajectoryFn>}, {"trajectory", wrap<trajectoryFn>},
                          {"orientation_error", wrap<orientationErrorFn>}, {"log_map", wrap<logMapFn>},
                          {"exp_map", wrap<expMapFn>},             {"euler_zyx", wrap<eulerZyxFn>},
                          {"slerp", wrap<slerpFn>},
                          {nullptr, nullptr}};
  setFunctions(L, fns);
}

}  // namespace osclab::lua
