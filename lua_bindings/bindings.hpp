// What the wrap_*.cpp files share: the userdata types over engine objects and their
// registration functions (each adds its functions to the osclab table at the top of the stack).
#pragma once

#include <memory>

#include "engine/arm.hpp"
#include "engine/controller.hpp"
#include "engine/trajectory.hpp"
#include "lua_bindings/matrix.hpp"
#include "lua_bindings/osclab_lua.hpp"

namespace osclab::lua {

extern const TypeInfo kArmType;         // "osclab.Arm": an ArmDescription
extern const TypeInfo kSpringType;      // "osclab.SpringMassDamper"
extern const TypeInfo kTrajectoryType;  // "osclab.Trajectory"
extern const TypeInfo kControllerType;  // "osclab.Controller": a built-in controller
extern const TypeInfo kContextType;     // "osclab.Context"
extern const TypeInfo kModelType;       // "osclab.Model"
extern const TypeInfo kResultType;      // "osclab.Result"

/// A plant or model description (Arm or SpringMassDamper userdata) at idx; throws ArgError.
const SystemDescription& argSystem(lua_State* L, int idx);
const SystemDescription* testSystem(lua_State* L, int idx);
void pushSystem(lua_State* L, const SystemDescription& d);

TrajectoryPtr argTrajectory(lua_State* L, int idx);
/// A trajectory written in Lua from the table { at, dim, space, duration } at idx (option errors
/// as `where`'s, for argument `arg`), or from the function at idx (t -> position, velocity,
/// acceleration) with the given dim and space.
TrajectoryPtr tableTrajectory(lua_State* L, int idx, int arg, const std::string& where);
TrajectoryPtr functionTrajectory(lua_State* L, int idx, int dim, TrajectorySpace space);
/// A trajectory written in Lua calls its function on L from now on (the thread about to use it).
void callTrajectoryFrom(lua_State* L, const Trajectory& t);

/// A built-in controller userdata: the engine object and the gains it was built from (the
/// normalised option table, kept as the userdata's user value 1).
struct LuaBuiltinController {
  std::string kind;                       // "computed_torque"
  std::unique_ptr<Controller> controller;
};
LuaBuiltinController* testBuiltinController(lua_State* L, int idx);

/// copyValue for bound code: throws LuaError instead of raising (leaves `to` as it was).
void copyValueOrThrow(lua_State* from, int idx, lua_State* to, int maxDepth = 8, int maxItems = 100000);

/// Sets the fields of a context or model userdata: the model queries by name.
/// Pushes the value of query `key` of `model` (computed now) or returns false if `key` is not a
/// query name.
bool pushModelQuery(lua_State* L, const Model& model, const char* key);
/// model:jdot_qd(source) and ctx:jdot_qd(source): Jdot qd of `model` at its state from the source
/// named by argument 2 ("simbody" when absent, "finite_difference", "auto_diff").
int pushJdotQd(lua_State* L, const Model& model);

void registerArms(lua_State* L);
void registerTrajectories(lua_State* L);
void registerControllers(lua_State* L);
void registerContext(lua_State* L);
void registerSimulation(lua_State* L);

/// The Lua controller behind osclab.simulate{ controller = function(ctx) ... end }.
/// Calls the function at every sample inside lua_pcall (no Lua error crosses the engine's C++
/// frames); a Lua error, or a return that is not n finite numbers, throws std::runtime_error
/// naming the function.
class LuaFunctionController final : public Controller {
 public:
  /// The function (or a table { torque = f, name = ..., reset = g }) at idx; gainsIdx: the run's
  /// gains table (0 for none), handed to the function as ctx.gains.
  LuaFunctionController(lua_State* L, int idx, int gainsIdx);
  ~LuaFunctionController() override;
  std::string name() const override { return name_; }
  void reset() override;
  Vec torque(const ControlContext& ctx) override;

 private:
  static int callProtected(lua_State* L);
  lua_State* L_;
  int functionRef_ = LUA_NOREF, resetRef_ = LUA_NOREF, contextRef_ = LUA_NOREF;
  std::string name_;
  // Per-sample data handed to callProtected (no allocation on the sample path).
  const ControlContext* ctx_ = nullptr;
  Vec tau_;
  std::string error_;
};

}  // namespace osclab::lua
