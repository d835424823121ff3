// The small helper layer under lua_bindings/wrap_*.cpp: argument checks, option tables, userdata
// types, and the one rule that keeps C++ and Lua's longjmp apart:
//
//   Inside a bound function, errors are C++ exceptions (ArgError, LuaError, std::exception).
//   wrap<F> catches them and raises the Lua error AFTER the catch block, when no C++ object is
//   alive on the frame (LOVE's luax_catchexcept). Bound functions therefore never call the
//   raising lauxlib checks (luaL_check*) and read tables with raw access only.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/types.hpp"

extern "C" {
#include <lauxlib.h>
#include <lua.h>
}

namespace osclab::lua {

/// An error in argument `arg` of the running function: becomes lauxlib's
/// "bad argument #arg to 'fn' (message)", placed at `line` of the calling chunk when that is
/// known (the line of a misspelt field inside a table constructor that spans lines: fieldLine),
/// else at the line of the call, as lauxlib places it.
class ArgError : public std::runtime_error {
 public:
  ArgError(int arg, const std::string& message, int line = 0)
      : std::runtime_error(message), arg(arg), line(line) {}
  int arg;
  int line;
};

/// Raises "chunk:line: bad argument #arg to 'fn' (message)" as luaL_argerror does, but at
/// `line` of the calling chunk rather than at the line of the call.
int argErrorAtLine(lua_State* L, int arg, const char* message, int line);

/// A plain Lua error: raised with the position of the Lua code that called the function.
class LuaError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Notes in L's registry the value at valueIdx that a binding refused, a second refused value
/// (otherIdx: the other operand of a size mismatch) and the function that returned the first
/// (producerIdx), replacing any earlier note (osclab_lua.hpp, pushRefusal). An index of 0 notes
/// nil (an argument that was not given, no producer).
void noteRefusal(lua_State* L, int valueIdx, int producerIdx, int otherIdx = 0);

/// A binary operation refusing its two operands together (`a + b` of different sizes): both are
/// noted (noteRefusal), since either may be the wrong one. Raised like LuaError.
class OperandsRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Work a bound function does that a sandbox's instruction count cannot see (the entries of a
/// vector it reads, a matrix product's multiply-adds), in units of about one fast Lua
/// instruction's time. The student's sandbox installs the meter (grader/sandbox/student_state.cpp) and
/// adds the units to the call's and the run's instruction counts, so a loop of cheap-looking
/// calls that each do much work runs into the same budgets as Lua code. In every other state (a
/// lab's, a test's) the meter does nothing. Never raises: the budgets are checked at the next
/// instruction.
using WorkMeter = void (*)(lua_State* L, double units);
void setWorkMeter(WorkMeter meter);
void chargeWork(lua_State* L, double units);

/// Calls F; a C++ exception it throws becomes a Lua error raised after the catch block. A
/// refused argument (ArgError) is noted (noteRefusal) before the error is raised.
template <int (*F)(lua_State*)>
int wrap(lua_State* L) {
  int kind = 0, arg = 0, line = 0;
  try {
    return F(L);
  } catch (const ArgError& e) {
    kind = 1;
    arg = e.arg;
    line = e.line;
    lua_pushstring(L, e.what());
  } catch (const OperandsRefused& e) {
    kind = 3;
    lua_pushstring(L, e.what());
  } catch (const std::exception& e) {
    kind = 2;
    lua_pushstring(L, e.what());
  } catch (...) {
    kind = 2;
    lua_pushliteral(L, "unknown C++ exception");
  }
  // Here the try block's objects are destroyed: longjmp is safe.
  if (kind == 1) {
    noteRefusal(L, arg > 0 && arg < lua_gettop(L) ? arg : 0, 0);  // the message is on top
    if (line > 0) return argErrorAtLine(L, arg, lua_tostring(L, -1), line);
    return luaL_argerror(L, arg, lua_tostring(L, -1));
  }
  if (kind == 3) noteRefusal(L, 1, 0, 2);
  return luaL_error(L, "%s", lua_tostring(L, -1));
}

// ---- Type names and checks (all throw ArgError) ----------------------------------------------

/// The name lauxlib would print for the value: the metatable's __name, else the basic type.
std::string typeName(lua_State* L, int idx);
[[noreturn]] void typeError(lua_State* L, int idx, const std::string& expected);

double checkNumber(lua_State* L, int idx);
double checkFinite(lua_State* L, int idx, const char* what);
lua_Integer checkInteger(lua_State* L, int idx);
std::string checkString(lua_State* L, int idx);
bool checkBoolean(lua_State* L, int idx);
void checkTable(lua_State* L, int idx);

// ---- Userdata types ---------------------------------------------------------------------------

/// A userdata type: its metatable is stored in the registry under `key` (a string such as
/// "osclab.Arm", so luaL_testudata works too) and carries __name = `name` ("Arm"), which is
/// what type errors print.
struct TypeInfo {
  const char* key;
  const char* name;
};

/// Creates the metatable (once per state), sets __name, and leaves it on the stack.
void newMetatable(lua_State* L, const TypeInfo& type);
/// Pushes the type's metatable (nil if not registered).
void pushMetatable(lua_State* L, const TypeInfo& type);
/// The userdata at idx if its metatable is the type's, else nullptr. Never raises.
void* testUserdata(lua_State* L, int idx, const TypeInfo& type);
/// Like testUserdata, but throws ArgError "Arm expected, got X".
void* checkUserdata(lua_State* L, int idx, const TypeInfo& type);

/// Constructs a T in a new userdata with the type's metatable, which must have __gc = gcUserdata<T>.
template <typename T, typename... Args>
T* newUserdata(lua_State* L, const TypeInfo& type, int userValues, Args&&... args) {
  void* p = lua_newuserdatauv(L, sizeof(T), userValues);
  T* obj = new (p) T(std::forward<Args>(args)...);
  pushMetatable(L, type);
  lua_setmetatable(L, -2);
  return obj;
}

/// The __gc of a type created by newUserdata<T>. It destroys only a userdata whose own metatable
/// has this very function as __gc (so it holds a T), and then removes that metatable: a second
/// call, or any method called on the dead object, finds no T there (a type error, never a use of
/// freed memory). Called on anything else (a vector, a table, a userdata of another type), it
/// does nothing.
template <typename T>
int gcUserdata(lua_State* L) {
  if (lua_type(L, 1) != LUA_TUSERDATA || !lua_getmetatable(L, 1)) return 0;
  lua_pushliteral(L, "__gc");
  lua_rawget(L, -2);
  const bool holdsT = lua_tocfunction(L, -1) == &gcUserdata<T>;
  lua_pop(L, 2);
  if (!holdsT) return 0;
  // Finalizers must not throw; destructors of engine types do not.
  static_cast<T*>(lua_touserdata(L, 1))->~T();
  lua_pushnil(L);
  lua_setmetatable(L, 1);
  return 0;
}

/// Sets the functions of `fns` (wrapped already) into the table at the top of the stack.
void setFunctions(lua_State* L, const luaL_Reg* fns);

// ---- Option tables ---------------------------------------------------------------------------

/// The line of the field `key = ...` in the table constructor that the calling Lua function
/// passes on its current line (`osclab.simulate{` with one field a line), or 0 when it cannot be
/// told: a chunk not read from a file, a table built before the call, a key not written there.
int fieldLine(lua_State* L, const std::string& key);

/// A table of named options, e.g. the argument of osclab.simulate{...}. The constructor rejects
/// unknown keys, listing the valid ones (and the closest match); getters name the option in
/// their errors. Reads are raw (no metamethods): option tables are plain data.
class Options {
 public:
  /// `where` prefixes nested tables' messages: "" for the argument itself, or "option 'noise'".
  Options(lua_State* L, int idx, int arg, std::vector<const char*> valid, std::string where = "");

  int arg() const { return arg_; }
  int index() const { return idx_; }
  /// True if the key is present and not nil.
  bool has(const char* key) const;
  /// Pushes the value (possibly nil) and returns its Lua type.
  int push(const char* key) const;

  double number(const char* key) const;                 // required
  double number(const char* key, double fallback) const;
  double positive(const char* key, double fallback) const;  // > 0 and finite
  double nonNegative(const char* key, double fallback) const;  // >= 0 and finite
  int integer(const char* key, int fallback) const;
  bool boolean(const char* key, bool fallback) const;
  std::string string(const char* key, const std::string& fallback) const;
  /// One of `choices`; the message lists them.
  std::string choice(const char* key, const std::vector<const char*>& choices,
                     const std::string& fallback) const;
  Vec vector(const char* key) const;                    // required: vector, n x 1 matrix or table
  Vec vector(const char* key, const Vec& fallback) const;
  /// A vector, or a number broadcast to a vector of size 1 (engine gains broadcast size 1).
  Vec gain(const char* key, const Vec& fallback) const;
  Vec3 vec3(const char* key, const Vec3& fallback) const;

  /// Throws ArgError("<where>option 'key': message").
  [[noreturn]] void fail(const char* key, const std::string& message) const;
  [[noreturn]] void missing(const char* key, const std::string& expected) const;

  /// "option 'key'" or "option 'noise': field 'key'", for nested messages.
  std::string describe(const char* key) const;

 private:
  lua_State* L_;
  int idx_, arg_;
  std::string where_;
};

/// The closest of `candidates` to `word` (edit distance <= 2), or "".
std::string closestMatch(const std::string& word, const std::vector<std::string>& candidates);
/// "a, b, c".
std::string joinNames(const std::vector<std::string>& names);

// ---- Numbers as users read them --------------------------------------------------------------

/// %.6g, with "inf", "-inf", "nan".
std::string formatNumber(double x);
/// "(1, 2.5, -3)".
std::string formatVector(const Vec& v);

}  // namespace osclab::lua
