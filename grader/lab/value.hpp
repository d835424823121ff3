// Plain values between processes: a Lua value of the lab state (numbers, strings, booleans,
// vectors, matrices, Result summaries, tables of these) as JSON and back. An experiment's
// outcome travels from its worker to the main process this way, and params travel the other way.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

extern "C" {
#include <lua.h>
}

namespace osclab::grader {

using Json = nlohmann::json;

/// The JSON of the Lua value at idx. Vectors become {"$vec": [...]}, matrices {"$mat": [[...]]},
/// NaN and infinities {"$num": "nan" | "inf" | "-inf"}, a Result its summary (see
/// resultSummary), a list table (keys 1..n) an array, other tables objects with string keys.
/// Throws std::invalid_argument naming the path ("outcome.tau: a function cannot ...").
Json toJson(lua_State* L, int idx, const std::string& path = "outcome", int depth = 0);

/// Pushes the Lua value of `j` (the inverse of toJson: vectors and matrices are userdata again).
void pushJson(lua_State* L, const Json& j);

/// A finite or non-finite number as JSON (finite: the number; otherwise {"$num": ...}).
Json numberJson(double x);
/// A number from numberJson's JSON; NaN for anything else.
double jsonNumber(const Json& j);

/// The summary of the osclab.Result userdata at idx (fields in docs/authoring.md "Outcomes").
Json resultSummary(lua_State* L, int idx);

/// JSON text that never throws: invalid UTF-8 (from a student's print, say) is replaced.
std::string dumpJson(const Json& j, int indent = -1);

/// Canonical text of a JSON value (sorted keys, no spaces): equal params give equal keys.
std::string canonical(const Json& j);

}  // namespace osclab::grader
