// The Lua 5.4 API over the engine: the contract between lua_bindings/ (which implements it) and
// the command, lab runner and grader (app/, grader/), which use it. Only this header and
// lua_bindings/*.cpp include the engine's Lua-facing glue; no engine header includes Lua.
#pragma once

#include <functional>
#include <string>

#include "engine/controller.hpp"
#include "engine/simulation.hpp"
#include "engine/types.hpp"

extern "C" {
#include <lua.h>
}

namespace osclab::lua {

/// Opens the whole API in a lab script's state: sets global `osclab` (arms, trajectories,
/// controllers, simulate, plots, vec/mat) and returns 1 (the table) like a luaopen_ function.
int openOsclab(lua_State* L);

/// Opens only the vector and matrix types in a state (student states get nothing else):
/// global constructors `vec{...}`, `mat{{...},...}`, and the metatables. Returns 0.
int openMatrices(lua_State* L);

/// Pushes osclab.labkit, the lab-side helper library (lua_bindings/labkit.lua; lab and scratch
/// scripts only, never a student's state), loaded as the chunk "=[osclab]". Throws
/// std::logic_error if the embedded source does not load.
void pushLabkit(lua_State* L);

// ---- Crossing values between states: only numbers, vectors and matrices ----------------------
void pushVector(lua_State* L, const Vec& v);
void pushMatrix(lua_State* L, const Mat& m);
bool isVector(lua_State* L, int idx);
bool isMatrix(lua_State* L, int idx);
/// Vector from a vector userdata, an n x 1 matrix, or a Lua table of numbers; raises a Lua error
/// "bad argument #idx to 'fn' (vector expected, got X)" otherwise.
Vec checkVector(lua_State* L, int idx);
Mat checkMatrix(lua_State* L, int idx);

/// Pushes the per-sample context `ctx` that Lua controllers receive: a userdata whose fields are
/// t, q, qd, q_d, qd_d, qdd_d, x_d, xd_d, xdd_d, gains (a plain table copy of `gains` at stack
/// index gainsIdx in THIS state, or nil if gainsIdx == 0) and the model's queries at (q, qd):
/// M, Cqd, g, J, Jdqd, x, xdot, Lambda, manipulability, condition, dof. Queries are computed on
/// first access. The userdata is valid only while the controller call lasts: any later access
/// raises "context used after its control sample".
void pushControlContext(lua_State* L, const ControlContext& ctx, int gainsIdx);
/// The ControlContext behind a context userdata at idx, or nullptr if idx is not a live context.
const ControlContext* toControlContext(lua_State* L, int idx);
/// Ends the life of the context userdata at idx (the simulation calls this after each sample).
void expireControlContext(lua_State* L, int idx);

/// Names the function at idx for messages about it ("controller 'inverse_jacobian (my04.lua:15)'
/// returned ..."): a C closure standing for a student's function has no Lua source to name it by.
/// Kept in a weak table in the registry.
void nameFunction(lua_State* L, int idx, const std::string& name);

/// Copies a plain value (nil, boolean, number, string, vector, matrix, or a table of these, up to
/// `maxDepth` levels and `maxItems` entries in all) from one state to another. Functions,
/// userdata other than vectors and matrices, and tables with metatables are refused with a Lua
/// error raised in `from`. Contexts are copied as new contexts over the same ControlContext.
void copyValue(lua_State* from, int idx, lua_State* to, int maxDepth = 8, int maxItems = 100000);

// ---- Whose value a binding refused ------------------------------------------------------------

/// A bound function that refuses an argument ("bad argument #2 to ..."), a vector or matrix
/// operation refusing its two operands (a size mismatch in `a + b`, `A * v`), or a Lua controller
/// whose returned torques are not a vector of the plant's size notes the refused values -- and
/// for torques the function that returned them -- in the state's registry before raising. The
/// grader asks whose values they were by identity (grader/lab/runner.cpp: a value the solution
/// returned is the solution's mistake), never by the error's text. pushRefusal pushes the
/// refused value, the other refused operand and the function of the latest note (nil where
/// there is none); clearRefusal forgets it (the lab caught the error, or a new run starts).
void pushRefusal(lua_State* L);
void clearRefusal(lua_State* L);

// ---- Results and plots (the plot functions live in wrap_plot.cpp over plot/) ---------------

/// What osclab.simulate returns to Lua: the run, what was simulated, and a label for legends.
struct LuaResult {
  SimulationResult result;
  SystemDescription plant;
  std::string label;       // controller name unless the script gave `label = ...`
};
/// Pushes a new result userdata (metatable "osclab.Result") owning `r`.
void pushResult(lua_State* L, LuaResult&& r);
/// The result at idx, or a Lua error "bad argument #idx (Result expected, got X)".
LuaResult* checkResult(lua_State* L, int idx);

/// Called with every run osclab.simulate completes in this process, just before the Result
/// goes back to Lua: the lab report's capture (grader/lab/runner.cpp keeps a decimated copy). What
/// the observer throws is swallowed: watching a run never changes it. Empty: none (default).
using SimulationObserver = std::function<void(const LuaResult&)>;
void setSimulationObserver(SimulationObserver observer);

/// Adds the plotting functions (osclab.plot, osclab.plot_xy, osclab.animate, ...) to the table
/// at the top of the stack. Implemented in wrap_plot.cpp; openOsclab calls it.
void openPlots(lua_State* L);

/// The folder that relative output paths (plots, CSVs) resolve against: out/<lab id>/ by
/// default, or the command's --out. Stored in the state's registry; created on first write.
void setOutputDirectory(lua_State* L, const std::string& dir);
std::string outputDirectory(lua_State* L);
/// Resolves a user-given output file name against outputDirectory() and creates its folder.
std::string outputPath(lua_State* L, const std::string& name);

}  // namespace osclab::lua
