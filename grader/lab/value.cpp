// Lua values <-> JSON for outcomes and params (see value.hpp).
#include "grader/lab/value.hpp"

#include <cmath>
#include <stdexcept>

#include "lua_bindings/osclab_lua.hpp"

extern "C" {
#include <lauxlib.h>
}

namespace osclab::grader {

namespace {

constexpr int kMaxDepth = 16;

Json vectorJson(const Vec& v) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(numberJson(v[i]));
  return a;
}

Json matrixJson(const Mat& m) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(numberJson(m(r, c)));
    rows.push_back(std::move(row));
  }
  return rows;
}

const char* luaTypeName(lua_State* L, int idx) {
  if (luaL_getmetafield(L, idx, "__name") == LUA_TSTRING) {
    const char* n = lua_tostring(L, -1);
    lua_pop(L, 1);  // the name stays alive: metatables are anchored by the value
    return n;
  }
  if (lua_type(L, idx) != LUA_TNIL) lua_pop(L, 1);
  return luaL_typename(L, idx);
}

}  // namespace

Json numberJson(double x) {
  if (std::isfinite(x)) return x;
  if (std::isnan(x)) return Json{{"$num", "nan"}};
  return Json{{"$num", x > 0 ? "inf" : "-inf"}};
}

double jsonNumber(const Json& j) {
  if (j.is_number()) return j.get<double>();
  if (j.is_object() && j.contains("$num") && j["$num"].is_string()) {
    const std::string s = j["$num"];
    if (s == "inf") return HUGE_VAL;
    if (s == "-inf") return -HUGE_VAL;
  }
  return std::nan("");
}

Json resultSummary(lua_State* L, int idx) {
  const lua::LuaResult* r = lua::checkResult(L, idx);
  const SimulationResult& s = r->result;
  Json j;
  j["status"] = s.status == RunStatus::Completed ? "completed" : "diverged";
  j["reason"] = s.reason;
  j["end_time"] = numberJson(s.endTime);
  j["final_error"] = numberJson(s.metrics.finalError);
  j["max_error"] = numberJson(s.metrics.maxError);
  j["rms_error"] = numberJson(s.metrics.rmsError);
  j["settling_time"] = numberJson(s.metrics.settlingTime);
  j["overshoot"] = numberJson(s.metrics.overshoot);
  j["peak_torque"] = numberJson(s.metrics.peakTorque);
  j["torque_effort"] = numberJson(s.metrics.torqueEffort);
  j["saturated_samples"] = s.saturatedSamples;
  j["final_q"] = Json{{"$vec", vectorJson(s.finalQ)}};
  j["final_qd"] = Json{{"$vec", vectorJson(s.finalQd)}};
  const Recording& rec = s.recording;
  if (rec.has("x") && rec.rows() > 0) {
    const Channel& x = rec.channel("x");
    Vec last(x.width);
    for (int i = 0; i < x.width; ++i) last[i] = x.data[(rec.rows() - 1) * x.width + i];
    j["final_x"] = Json{{"$vec", vectorJson(last)}};
  }
  j["label"] = r->label;
  Json events = Json::array();
  for (const Event& e : s.events) {
    if (events.size() >= 50) break;  // a summary, not a log
    events.push_back(Json{{"t", numberJson(e.t)}, {"kind", e.kind}, {"detail", e.detail}});
  }
  j["events"] = std::move(events);
  j["$result"] = true;  // lets the runner find the table row's numbers
  return j;
}

namespace {

// What the keys of the table at `idx` are: how many, and whether all are strings, or exactly
// 1..n with n its length (a list). A key of another type is an error naming `path`.
struct TableKeys {
  lua_Integer n = 0, count = 0;
  bool stringKeys = true, listKeys = true;
};

TableKeys tableKeys(lua_State* L, int idx, const std::string& path) {
  TableKeys keys;
  keys.n = static_cast<lua_Integer>(lua_rawlen(L, idx));
  lua_pushnil(L);
  while (lua_next(L, idx)) {
    ++keys.count;
    if (lua_type(L, -2) == LUA_TSTRING) {
      keys.listKeys = false;
    } else if (lua_isinteger(L, -2)) {
      keys.stringKeys = false;
      lua_Integer k = lua_tointeger(L, -2);
      if (k < 1 || k > keys.n) keys.listKeys = false;
    } else {
      lua_pop(L, 2);
      throw std::invalid_argument(path + ": table keys must be strings or 1..n, found a " +
                                  std::string(luaL_typename(L, -1)) + " key");
    }
    lua_pop(L, 1);
  }
  return keys;
}

// The table at `idx` with string keys, as an object; a key starting with '$' is reserved (the
// tags of vectors and matrices).
Json objectJson(lua_State* L, int idx, const std::string& path, int depth) {
  Json o = Json::object();
  lua_pushnil(L);
  while (lua_next(L, idx)) {
    std::string key = lua_tostring(L, -2);
    if (!key.empty() && key[0] == '$') {
      lua_pop(L, 2);
      throw std::invalid_argument(path + ": keys starting with '$' are reserved, found '" + key + "'");
    }
    try {
      o[key] = toJson(L, -1, path + "." + key, depth + 1);
    } catch (...) {
      lua_pop(L, 2);
      throw;
    }
    lua_pop(L, 1);
  }
  return o;
}

// A table: a list when its keys are exactly 1..n; otherwise an object with string keys.
Json tableJson(lua_State* L, int idx, const std::string& path, int depth) {
  const TableKeys keys = tableKeys(L, idx, path);
  if (keys.count == 0) return Json::object();
  if (keys.listKeys && keys.count == keys.n) {
    Json a = Json::array();
    for (lua_Integer i = 1; i <= keys.n; ++i) {
      lua_rawgeti(L, idx, i);
      a.push_back(toJson(L, -1, path + "[" + std::to_string(i) + "]", depth + 1));
      lua_pop(L, 1);
    }
    return a;
  }
  if (!keys.stringKeys) throw std::invalid_argument(path + ": a table mixes string keys and number keys");
  return objectJson(L, idx, path, depth);
}

}  // namespace

Json toJson(lua_State* L, int idx, const std::string& path, int depth) {
  idx = lua_absindex(L, idx);
  if (depth > kMaxDepth)
    throw std::invalid_argument(path + ": nested deeper than " + std::to_string(kMaxDepth) + " levels");
  luaL_checkstack(L, 4, "toJson");
  switch (lua_type(L, idx)) {
    case LUA_TNIL: return nullptr;
    case LUA_TBOOLEAN: return static_cast<bool>(lua_toboolean(L, idx));
    case LUA_TNUMBER:
      if (lua_isinteger(L, idx)) return static_cast<std::int64_t>(lua_tointeger(L, idx));
      return numberJson(lua_tonumber(L, idx));
    case LUA_TSTRING: {
      std::size_t n = 0;
      const char* s = lua_tolstring(L, idx, &n);
      return std::string(s, n);
    }
    case LUA_TUSERDATA: {
      if (lua::isVector(L, idx)) return Json{{"$vec", vectorJson(lua::checkVector(L, idx))}};
      if (lua::isMatrix(L, idx)) return Json{{"$mat", matrixJson(lua::checkMatrix(L, idx))}};
      if (luaL_testudata(L, idx, "osclab.Result")) return resultSummary(L, idx);
      throw std::invalid_argument(path + ": a " + luaTypeName(L, idx) +
                                  " cannot be part of an outcome (numbers, strings, booleans, "
                                  "vectors, matrices, Results and tables of these can)");
    }
    case LUA_TTABLE: return tableJson(L, idx, path, depth);
    default:
      throw std::invalid_argument(path + ": a " + std::string(luaL_typename(L, idx)) +
                                  " cannot be part of an outcome (numbers, strings, booleans, "
                                  "vectors, matrices, Results and tables of these can)");
  }
}

void pushJson(lua_State* L, const Json& j) {
  luaL_checkstack(L, 4, "pushJson");
  switch (j.type()) {
    case Json::value_t::null: lua_pushnil(L); return;
    case Json::value_t::boolean: lua_pushboolean(L, j.get<bool>()); return;
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned: lua_pushinteger(L, j.get<lua_Integer>()); return;
    case Json::value_t::number_float: lua_pushnumber(L, j.get<double>()); return;
    case Json::value_t::string: lua_pushstring(L, j.get_ref<const std::string&>().c_str()); return;
    case Json::value_t::array: {
      lua_createtable(L, static_cast<int>(j.size()), 0);
      lua_Integer i = 0;
      for (const Json& e : j) {
        pushJson(L, e);
        lua_rawseti(L, -2, ++i);
      }
      return;
    }
    case Json::value_t::object: {
      if (j.contains("$num")) { lua_pushnumber(L, jsonNumber(j)); return; }
      if (j.contains("$vec")) {
        const Json& a = j["$vec"];
        Vec v(static_cast<Eigen::Index>(a.size()));
        for (std::size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = jsonNumber(a[i]);
        lua::pushVector(L, v);
        return;
      }
      if (j.contains("$mat")) {
        const Json& rows = j["$mat"];
        const std::size_t r = rows.size(), c = r ? rows[0].size() : 0;
        Mat m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
        for (std::size_t i = 0; i < r; ++i)
          for (std::size_t k = 0; k < c; ++k)
            m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = jsonNumber(rows[i][k]);
        lua::pushMatrix(L, m);
        return;
      }
      lua_createtable(L, 0, static_cast<int>(j.size()));
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (it.key() == "$result") continue;
        pushJson(L, it.value());
        lua_setfield(L, -2, it.key().c_str());
      }
      return;
    }
    default: lua_pushnil(L); return;
  }
}

std::string dumpJson(const Json& j, int indent) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

std::string canonical(const Json& j) { return dumpJson(j); }

}  // namespace osclab::grader
