// Plots from Lua: osclab.plot, osclab.plot_xy, osclab.plot_3d, osclab.plot_orientation_error,
// osclab.animate, osclab.plot_terminal and the same as Result methods (res:plot{ "q", "q_d", file = "q.png" }), over plot/ (gnuplot). The arm is
// drawn from joint positions computed here: a Model of the run's plant, set to the recorded q at
// each snapshot.
//
// Each returns the path written (the text, for plot_terminal), or nil and the reason when gnuplot
// is missing; the first skipped plot of a state also says so on stderr, once, so a lab run tells
// why its plots are absent and goes on writing its CSVs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>

#include "engine/model.hpp"
#include "engine/orientation.hpp"
#include "lua_bindings/bindings.hpp"
#include "lua_bindings/runtime.hpp"
#include "plot/plot.hpp"

namespace osclab::lua {

namespace {

constexpr int kDefaultSnapshots = 10;
constexpr int kMaxSnapshots = 500;
constexpr int kDefaultFrames = 100;
constexpr int kMaxImageSide = 10000;

/// An option table with positional entries: `t[1..n]` are taken out (they must be strings, the
/// channel names of res:plot{ "q", "q_d" }) and the named entries are checked by Options.
struct PlotOptions {
  std::vector<std::string> positional;
  int copyIdx = 0;  // the table of named entries (a copy), on the stack while the call lasts
};

PlotOptions splitOptions(lua_State* L, int arg, bool positionalAllowed) {
  if (lua_type(L, arg) != LUA_TTABLE) typeError(L, arg, "table of options");
  PlotOptions p;
  const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, arg));
  for (lua_Integer i = 1; i <= n; ++i) {
    int t = lua_rawgeti(L, arg, i);
    if (t != LUA_TSTRING || !positionalAllowed) {
      std::string got = typeName(L, -1);
      lua_pop(L, 1);
      if (!positionalAllowed)
        throw ArgError(arg, cat("unexpected positional value #", i, " (", got,
                                "); give options by name"));
      throw ArgError(arg, cat("positional value #", i, ": channel name (string) expected, got ", got));
    }
    p.positional.push_back(lua_tostring(L, -1));
    lua_pop(L, 1);
  }
  lua_newtable(L);
  p.copyIdx = lua_gettop(L);
  lua_pushnil(L);
  while (lua_next(L, arg)) {
    bool isPositional = false;
    if (lua_type(L, -2) == LUA_TNUMBER && lua_isinteger(L, -2)) {
      lua_Integer k = lua_tointeger(L, -2);
      isPositional = k >= 1 && k <= n;
    }
    if (isPositional) {
      lua_pop(L, 1);
      continue;
    }
    lua_pushvalue(L, -2);
    lua_insert(L, -2);
    lua_rawset(L, p.copyIdx);
  }
  return p;
}

LuaResult* testResult(lua_State* L, int idx) {
  return static_cast<LuaResult*>(testUserdata(L, idx, kResultType));
}

LuaResult& selfResult(lua_State* L) {
  LuaResult* r = testResult(L, 1);
  if (!r) typeError(L, 1, "Result");
  return *r;
}

/// `results`: a Result or a list of them.
std::vector<LuaResult*> resultList(lua_State* L, const Options& o, const char* key) {
  std::vector<LuaResult*> out;
  int t = o.push(key);
  if (t == LUA_TNIL) {
    lua_pop(L, 1);
    o.missing(key, "a list of results of osclab.simulate, e.g. { res1, res2 }");
  }
  if (LuaResult* r = testResult(L, -1)) {
    lua_pop(L, 1);
    return {r};
  }
  if (t != LUA_TTABLE) {
    std::string got = typeName(L, -1);
    lua_pop(L, 1);
    o.fail(key, "a Result or a list of Results expected, got " + got);
  }
  const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, -1));
  for (lua_Integer i = 1; i <= n; ++i) {
    lua_rawgeti(L, -1, i);
    LuaResult* r = testResult(L, -1);
    std::string got = r ? "" : typeName(L, -1);
    lua_pop(L, 1);
    if (!r) {
      lua_pop(L, 1);
      o.fail(key, cat("item ", i, ": Result expected, got ", got));
    }
    out.push_back(r);
  }
  lua_pop(L, 1);
  if (out.empty()) o.fail(key, "the list is empty");
  return out;
}

/// A string or a list of strings.
std::vector<std::string> stringList(lua_State* L, const Options& o, const char* key) {
  std::vector<std::string> out;
  int t = o.push(key);
  if (t == LUA_TNIL) {
    lua_pop(L, 1);
    return out;
  }
  if (t == LUA_TSTRING) {
    out.push_back(lua_tostring(L, -1));
    lua_pop(L, 1);
    return out;
  }
  if (t != LUA_TTABLE) {
    std::string got = typeName(L, -1);
    lua_pop(L, 1);
    o.fail(key, "a string or a list of strings expected, got " + got);
  }
  const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, -1));
  for (lua_Integer i = 1; i <= n; ++i) {
    if (lua_rawgeti(L, -1, i) != LUA_TSTRING) {
      std::string got = typeName(L, -1);
      lua_pop(L, 2);
      o.fail(key, cat("item ", i, ": string expected, got ", got));
    }
    out.push_back(lua_tostring(L, -1));
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
  return out;
}

/// An integer >= 1 or a list of them.
std::vector<int> componentList(lua_State* L, const Options& o, const char* key) {
  std::vector<int> out;
  int t = o.push(key);
  lua_pop(L, 1);
  if (t == LUA_TNIL) return out;
  if (t == LUA_TNUMBER) {
    int c = o.integer(key, 0);
    if (c < 1) o.fail(key, cat("components are 1-based, got ", c));
    return {c};
  }
  Vec v = o.vector(key);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (v(i) != std::floor(v(i)) || v(i) < 1 || v(i) > 1e6)
      o.fail(key, cat("item ", i + 1, ": a component number >= 1 expected, got ", formatNumber(v(i))));
    out.push_back(static_cast<int>(v(i)));
  }
  return out;
}

/// `reference = { t = ..., y = ..., label = ... }` (or a list of them): a curve given by values.
/// t is a vector of abscissae; y a vector (one component) or a matrix with one row per t and one
/// column per component (the shape of a recorded channel such as res.e).
std::vector<plot::ReferenceCurve> referenceCurves(lua_State* L, const Options& o) {
  std::vector<plot::ReferenceCurve> out;
  int t = o.push("reference");
  if (t == LUA_TNIL) {
    lua_pop(L, 1);
    return out;
  }
  if (t != LUA_TTABLE) {
    const std::string got = typeName(L, -1);
    lua_pop(L, 1);
    o.fail("reference", "a table { t = ..., y = ..., label = ... } or a list of them expected, got " + got);
  }
  const int list = lua_gettop(L);
  lua_getfield(L, list, "t");
  const bool single = !lua_isnil(L, -1);
  lua_pop(L, 1);
  const lua_Integer n = single ? 1 : static_cast<lua_Integer>(lua_rawlen(L, list));
  if (n == 0) o.fail("reference", "a table { t = ..., y = ..., label = ... } or a list of them expected, got an empty table");
  for (lua_Integer i = 1; i <= n; ++i) {
    if (single) lua_pushvalue(L, list);
    else lua_rawgeti(L, list, i);
    const std::string where = single ? "option 'reference'" : cat("option 'reference' item ", i);
    if (lua_type(L, -1) != LUA_TTABLE) throw ArgError(o.arg(), where + ": a table { t = ..., y = ..., label = ... } expected, got " + typeName(L, -1));
    Options r(L, -1, o.arg(), {"t", "y", "label"}, where);
    plot::ReferenceCurve curve;
    curve.label = r.string("label", "reference");
    const Vec tv = r.vector("t");
    curve.t.assign(tv.data(), tv.data() + tv.size());
    if (!r.has("y")) r.missing("y", "a vector, or a matrix with one row per t and one column per component");
    r.push("y");
    // A vector (or a plain list of numbers) is one component; a matrix, one column per component.
    Mat y;
    std::string error;
    Vec column;
    bool listOfNumbers = false;
    if (lua_type(L, -1) == LUA_TTABLE) {
      listOfNumbers = lua_rawgeti(L, -1, 1) == LUA_TNUMBER;
      lua_pop(L, 1);
    }
    bool ok = false;
    if (testVector(L, -1) || listOfNumbers) {
      ok = toVector(L, -1, column, error);
      y = column;
    } else {
      ok = toMatrix(L, -1, y, error);
    }
    lua_pop(L, 1);
    if (!ok) r.fail("y", error);
    if (y.rows() != tv.size())
      r.fail("y", cat(y.rows(), " rows for ", tv.size(), " values of t (one row per t, one column per component)"));
    if (!tv.allFinite() || !y.allFinite()) r.fail(tv.allFinite() ? "y" : "t", "values must be finite");
    for (Eigen::Index c = 0; c < y.cols(); ++c) {
      curve.y.emplace_back(static_cast<std::size_t>(y.rows()));
      for (Eigen::Index k = 0; k < y.rows(); ++k) curve.y.back()[static_cast<std::size_t>(k)] = y(k, c);
    }
    out.push_back(std::move(curve));
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
  return out;
}

/// `target` (one point: a vector or table of 2 or 3 numbers) and `targets` (a list of them).
std::vector<Vec3> targetList(lua_State* L, const Options& o) {
  std::vector<Vec3> out;
  if (o.has("target")) out.push_back(o.vec3("target", Vec3::Zero()));
  int t = o.push("targets");
  if (t == LUA_TNIL) {
    lua_pop(L, 1);
    return out;
  }
  if (t != LUA_TTABLE) {
    std::string got = typeName(L, -1);
    lua_pop(L, 1);
    o.fail("targets", "a list of points expected, got " + got);
  }
  const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, -1));
  for (lua_Integer i = 1; i <= n; ++i) {
    lua_rawgeti(L, -1, i);
    Vec v;
    std::string error;
    bool ok = toVector(L, -1, v, error);
    lua_pop(L, 1);
    if (!ok || (v.size() != 2 && v.size() != 3) || !v.allFinite()) {
      lua_pop(L, 1);
      o.fail("targets", cat("item ", i, ": a point of 2 or 3 finite numbers expected",
                            ok ? cat(", got ", v.size(), " numbers") : ": " + error));
    }
    out.push_back(v.size() == 2 ? Vec3(v(0), v(1), 0) : Vec3(v(0), v(1), v(2)));
  }
  lua_pop(L, 1);
  return out;
}

/// The output: `file` (resolved against the lab's output folder) and `size` = { width, height }.
plot::Output fileOutput(lua_State* L, const Options& o, const char* expected) {
  std::string file = o.string("file", "");
  if (file.empty()) o.missing("file", expected);
  int width = 0, height = 0;
  if (o.has("size")) {
    Vec s = o.vector("size");
    if (s.size() != 2 || !(s(0) >= 1 && s(0) <= kMaxImageSide && s(1) >= 1 && s(1) <= kMaxImageSide) ||
        s(0) != std::floor(s(0)) || s(1) != std::floor(s(1)))
      o.fail("size", cat("{ width, height } in pixels (whole numbers from 1 to ", kMaxImageSide,
                         ") expected, got ", formatVector(s)));
    width = static_cast<int>(s(0));
    height = static_cast<int>(s(1));
  }
  return plot::Output::toFile(outputPath(L, file), width, height);
}

/// Legends: the results' labels, made unique ("pd", "pd #2") so overlays stay readable.
std::vector<plot::Run> runsOf(const std::vector<LuaResult*>& results) {
  std::vector<plot::Run> runs;
  std::map<std::string, int> seen;
  for (LuaResult* r : results) {
    int k = ++seen[r->label];
    runs.push_back({k == 1 ? r->label : cat(r->label, " #", k), &r->result.recording});
  }
  return runs;
}

/// The arm's joint positions at recorded rows: the run's plant as a Model, set to the recorded q;
/// the ground origin first.
plot::ArmSnapshots armAt(const LuaResult& r, const std::vector<int>& rows, std::vector<plot::Frame>* toolFrames = nullptr) {
  plot::ArmSnapshots s;
  if (!std::holds_alternative<ArmDescription>(r.plant)) return s;  // nothing to draw
  const Recording& rec = r.result.recording;
  if (!rec.has("q")) return s;
  const Channel& q = rec.channel("q");
  Model model(r.plant);
  if (q.width != model.dof()) return s;
  const Vec zero = Vec::Zero(model.dof());
  for (int row : rows) {
    Vec qRow = Eigen::Map<const Vec>(q.data.data() + static_cast<size_t>(row) * q.width, q.width);
    if (!qRow.allFinite()) continue;  // a diverged run's last samples
    model.setState(qRow, zero);
    s.rows.push_back(row);
    s.joints.push_back(model.jointPositions());
    // The base is the ground origin; a first joint above it (the Panda's at 0.333 m) stands on
    // the base's column, drawn as the first link.
    if (s.joints.back().front().norm() > 1e-9) s.joints.back().insert(s.joints.back().begin(), Vec3::Zero());
    if (toolFrames) toolFrames->push_back({model.endEffectorPosition(), model.endEffectorOrientation()});
  }
  return s;
}

int rowsOf(const LuaResult& r) { return r.result.recording.rows(); }

/// Pushes the Lua return values of a plot: path (or text), or nil and the reason when skipped.
int pushOutcome(lua_State* L, const plot::PlotResult& res, bool text) {
  static const char kNoticeKey = 0;  // registry flag: the skip notice was printed in this state
  if (!res.written()) {
    if (lua_rawgetp(L, LUA_REGISTRYINDEX, &kNoticeKey) == LUA_TNIL) {
      std::fprintf(stderr, "osclab: plots %s; the run goes on and writes its CSVs\n", res.reason.c_str());
      std::fflush(stderr);
      lua_pushboolean(L, 1);
      lua_rawsetp(L, LUA_REGISTRYINDEX, &kNoticeKey);
    }
    lua_pop(L, 1);
    lua_pushnil(L);
    lua_pushstring(L, res.reason.c_str());
    return 2;
  }
  const std::string& s = text ? res.text : res.path;
  lua_pushlstring(L, s.data(), s.size());
  return 1;
}

// ---- Time series ---------------------------------------------------------------------------

/// osclab.plot{ results = {...}, channels = {...}, file = ... } and res:plot{ "q", ... }, and the
/// terminal variants. selfArg: 1 for the method form (the Result is argument 1), else 0.
int timeSeries(lua_State* L, int selfArg, bool terminal) {
  const int arg = selfArg + 1;
  PlotOptions p = splitOptions(L, arg, true);
  std::vector<const char*> keys = {"channel", "channels", "components", "x", "title", "log_y", "reference"};
  if (!selfArg) keys.push_back("results");
  if (terminal) {
    keys.insert(keys.end(), {"width", "height", "print"});
  } else {
    keys.insert(keys.end(), {"file", "size"});
  }
  Options o(L, p.copyIdx, arg, keys);

  std::vector<LuaResult*> results = selfArg ? std::vector<LuaResult*>{&selfResult(L)} : resultList(L, o, "results");
  plot::TimeSeriesSpec spec;
  spec.channels = p.positional;
  for (const auto& c : stringList(L, o, "channel")) spec.channels.push_back(c);
  for (const auto& c : stringList(L, o, "channels")) spec.channels.push_back(c);
  if (spec.channels.empty())
    throw ArgError(arg, cat("no channels to plot: name them, e.g. ",
                            selfArg ? "res:plot{ \"q\", \"q_d\", file = \"q.png\" }"
                                    : "osclab.plot{ results = { a, b }, channel = \"q\", file = \"q.png\" }"));
  spec.components = componentList(L, o, "components");
  spec.x = o.string("x", "t");
  spec.title = o.string("title", "");
  spec.logY = o.boolean("log_y", false);
  spec.references = referenceCurves(L, o);
  std::vector<plot::Run> runs = runsOf(results);
  spec.runs = runs;

  if (terminal) {
    int width = o.integer("width", 0), height = o.integer("height", 0);
    if (width < 0 || width > 1000) o.fail("width", cat("columns from 1 to 1000 expected, got ", width));
    if (height < 0 || height > 1000) o.fail("height", cat("lines from 1 to 1000 expected, got ", height));
    bool print = o.boolean("print", true);
    plot::PlotResult res = plot::plotTimeSeries(spec, plot::Output::toTerminal(width, height));
    if (res.written() && print) {
      std::fwrite(res.text.data(), 1, res.text.size(), stdout);
      std::fflush(stdout);
    }
    return pushOutcome(L, res, true);
  }
  plot::Output out = fileOutput(L, o, "a file name ending in .png, .svg or .pdf");
  return pushOutcome(L, plot::plotTimeSeries(spec, out), false);
}

int plotFn(lua_State* L) { return timeSeries(L, 0, false); }
int plotMethod(lua_State* L) { return timeSeries(L, 1, false); }
int plotTerminalFn(lua_State* L) { return timeSeries(L, 0, true); }
int plotTerminalMethod(lua_State* L) { return timeSeries(L, 1, true); }

// ---- 3-D picture ---------------------------------------------------------------------------

/// Whether a run's arm moves in space (task "position" or "pose"): drawn in 3-D, not in a plane.
bool isSpatial(const LuaResult& r) {
  const auto* arm = std::get_if<ArmDescription>(&r.plant);
  return arm && arm->task != TaskSpace::Planar;
}

/// A rotation matrix from the value at `idx`: a 3x3 matrix (orthonormal, det +1 to 1e-6).
bool toRotation(lua_State* L, int idx, Mat3& R, std::string& error) {
  Mat m;
  if (!toMatrix(L, idx, m, error)) return false;
  if (m.rows() != 3 || m.cols() != 3) {
    error = cat("a 3x3 rotation matrix expected, got ", m.rows(), "x", m.cols());
    return false;
  }
  R = m;
  if (!R.allFinite() || (R.transpose() * R - Mat3::Identity()).norm() > 1e-6 || R.determinant() < 0) {
    error = "a rotation matrix expected (R^T R = I, det R = +1), got one that is not";
    return false;
  }
  return true;
}

/// One target or frame at the top of the stack: a point { x, y, z }, a pose vector
/// { x, y, z, rx, ry, rz } (position, rotation vector as in x_d), or a table { p = ..., R = ... }.
/// Returns "" or what was wrong.
std::string readPlace(lua_State* L, std::optional<Vec3>& point, std::optional<plot::Frame>& frame) {
  if (lua_type(L, -1) == LUA_TTABLE) {
    const int pType = lua_getfield(L, -1, "p");
    lua_pop(L, 1);
    if (pType != LUA_TNIL) {
      plot::Frame f;
      std::string error;
      lua_getfield(L, -1, "p");
      Vec p;
      bool ok = toVector(L, -1, p, error);
      lua_pop(L, 1);
      if (!ok || p.size() != 3 || !p.allFinite()) return ok ? cat("p: 3 finite numbers expected, got ", p.size()) : "p: " + error;
      f.p = p;
      if (lua_getfield(L, -1, "R") != LUA_TNIL) {
        ok = toRotation(L, -1, f.R, error);
        lua_pop(L, 1);
        if (!ok) return "R: " + error;
        frame = f;
      } else {
        lua_pop(L, 1);
      }
      point = f.p;
      return "";
    }
  }
  Vec v;
  std::string error;
  if (!toVector(L, -1, v, error)) return "a point { x, y, z }, a pose { x, y, z, rx, ry, rz } or { p = ..., R = ... } expected: " + error;
  if (!v.allFinite()) return "the numbers must be finite";
  if (v.size() == 2 || v.size() == 3) {
    point = Vec3(v(0), v(1), v.size() == 3 ? v(2) : 0.0);
    return "";
  }
  if (v.size() == 6) {
    point = v.head<3>();
    frame = plot::Frame{v.head<3>(), expMap(v.tail<3>())};
    return "";
  }
  return cat("a point of 3 numbers or a pose of 6 (position, rotation vector) expected, got ", v.size(), " numbers");
}

/// `target`, `targets` (points or poses) and `frames` (poses drawn as triads only).
void placesOf(lua_State* L, const Options& o, std::vector<Vec3>& points, std::vector<plot::Frame>& frames) {
  auto one = [&](const char* key, bool asFrame, lua_Integer item) {
    std::optional<Vec3> point;
    std::optional<plot::Frame> frame;
    std::string error = readPlace(L, point, frame);
    if (error.empty() && asFrame && !frame) error = "a pose { x, y, z, rx, ry, rz } or { p = ..., R = ... } expected, got a point";
    if (!error.empty()) {
      lua_pop(L, item ? 2 : 1);
      o.fail(key, item ? cat("item ", item, ": ", error) : error);
    }
    if (point && !asFrame) points.push_back(*point);
    if (frame) frames.push_back(*frame);
  };
  if (o.push("target") != LUA_TNIL) one("target", false, 0);
  lua_pop(L, 1);
  for (const char* key : {"targets", "frames"}) {
    int t = o.push(key);
    if (t == LUA_TNIL) {
      lua_pop(L, 1);
      continue;
    }
    if (t != LUA_TTABLE) {
      std::string got = typeName(L, -1);
      lua_pop(L, 1);
      o.fail(key, "a list of points or poses expected, got " + got);
    }
    const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, -1));
    for (lua_Integer i = 1; i <= n; ++i) {
      lua_rawgeti(L, -1, i);
      one(key, std::strcmp(key, "frames") == 0, i);
      lua_pop(L, 1);
    }
    lua_pop(L, 1);
  }
}

/// `desired`: a channel name, or false to leave the desired path out.
std::string desiredOption(lua_State* L, const Options& o) {
  if (o.push("desired") == LUA_TBOOLEAN) {
    bool on = lua_toboolean(L, -1);
    lua_pop(L, 1);
    if (on) o.fail("desired", "a channel name or false expected, got true");
    return "";
  }
  lua_pop(L, 1);
  return o.string("desired", "x_d");
}

int snapshotsOption(const Options& o) {
  int snapshots = o.integer("snapshots", kDefaultSnapshots);
  if (snapshots < 0 || snapshots > kMaxSnapshots)
    o.fail("snapshots", cat("a number of arm drawings from 0 to ", kMaxSnapshots, " expected, got ", snapshots));
  return snapshots;
}

/// The 3-D picture from options already checked against `o`'s keys (plot_3d's, or plot_xy's
/// for a spatial arm).
int picture3D(lua_State* L, const Options& o, const std::vector<LuaResult*>& results) {
  const int snapshots = snapshotsOption(o);
  plot::Plot3DSpec spec;
  placesOf(L, o, spec.targets, spec.frames);
  spec.path = o.string("path", "x");
  spec.desired = desiredOption(L, o);
  spec.title = o.string("title", "");
  if (o.has("desired_frames")) spec.desiredFrames = o.boolean("desired_frames", true);
  if (o.has("triad_length")) spec.triadLength = o.positive("triad_length", 0.1);
  // The end effector's frame: at the last snapshot (default), at every one, or none; for arms
  // whose task is a pose (a position task leaves the orientation free).
  std::string tool = "last";
  if (o.push("tool_frames") == LUA_TBOOLEAN) {
    bool on = lua_toboolean(L, -1);
    lua_pop(L, 1);
    if (on) o.fail("tool_frames", "\"last\", \"all\" or false expected, got true");
    tool = "none";
  } else {
    lua_pop(L, 1);
    tool = o.choice("tool_frames", {"last", "all"}, "last");
  }
  plot::Output out = fileOutput(L, o, "a file name ending in .png, .svg or .pdf");
  std::vector<plot::Run> runs = runsOf(results);
  for (size_t i = 0; i < results.size(); ++i) {
    const auto* arm = std::get_if<ArmDescription>(&results[i]->plant);
    std::vector<plot::Frame> tools;
    spec.runs.push_back({runs[i], armAt(*results[i], plot::snapshotRows(rowsOf(*results[i]), snapshots), &tools)});
    if (!arm || arm->task != TaskSpace::Pose || tools.empty() || tool == "none") continue;
    if (tool == "last") tools.erase(tools.begin(), tools.end() - 1);
    spec.toolFrames.insert(spec.toolFrames.end(), tools.begin(), tools.end());
  }
  return pushOutcome(L, plot::plot3D(spec, out), false);
}

int plot3DCall(lua_State* L, int selfArg) {
  const int arg = selfArg + 1;
  PlotOptions p = splitOptions(L, arg, false);
  std::vector<const char*> keys = {"snapshots", "target", "targets", "frames", "desired_frames", "tool_frames",
                                   "triad_length", "path", "desired", "title", "file", "size"};
  if (!selfArg) keys.push_back("results");
  Options o(L, p.copyIdx, arg, keys);
  std::vector<LuaResult*> results = selfArg ? std::vector<LuaResult*>{&selfResult(L)} : resultList(L, o, "results");
  return picture3D(L, o, results);
}

int plot3DFn(lua_State* L) { return plot3DCall(L, 0); }
int plot3DMethod(lua_State* L) { return plot3DCall(L, 1); }

// ---- Orientation error -----------------------------------------------------------------------

int orientationErrorCall(lua_State* L, int selfArg) {
  const int arg = selfArg + 1;
  PlotOptions p = splitOptions(L, arg, false);
  std::vector<const char*> keys = {"channel", "title", "file", "size"};
  if (!selfArg) keys.push_back("results");
  Options o(L, p.copyIdx, arg, keys);
  std::vector<LuaResult*> results = selfArg ? std::vector<LuaResult*>{&selfResult(L)} : resultList(L, o, "results");
  plot::OrientationErrorSpec spec;
  spec.runs = runsOf(results);
  spec.channel = o.string("channel", "e");
  spec.title = o.string("title", "");
  plot::Output out = fileOutput(L, o, "a file name ending in .png, .svg or .pdf");
  return pushOutcome(L, plot::plotOrientationError(spec, out), false);
}

int orientationErrorFn(lua_State* L) { return orientationErrorCall(L, 0); }
int orientationErrorMethod(lua_State* L) { return orientationErrorCall(L, 1); }

// ---- XY stroboscope ------------------------------------------------------------------------

int xyPlot(lua_State* L, int selfArg) {
  const int arg = selfArg + 1;
  PlotOptions p = splitOptions(L, arg, false);
  std::vector<const char*> keys = {"snapshots", "target", "targets", "path", "desired", "title", "file", "size"};
  if (!selfArg) keys.push_back("results");
  Options o(L, p.copyIdx, arg, keys);

  std::vector<LuaResult*> results = selfArg ? std::vector<LuaResult*>{&selfResult(L)} : resultList(L, o, "results");
  // A plane view of an arm that moves in space would mislead: it gets the 3-D picture.
  if (std::any_of(results.begin(), results.end(), [](const LuaResult* r) { return isSpatial(*r); }))
    return picture3D(L, o, results);
  int snapshots = snapshotsOption(o);
  plot::XYSpec spec;
  spec.targets = targetList(L, o);
  spec.path = o.string("path", "x");
  spec.desired = desiredOption(L, o);  // false leaves the desired path out
  spec.title = o.string("title", "");
  plot::Output out = fileOutput(L, o, "a file name ending in .png, .svg or .pdf");

  std::vector<plot::Run> runs = runsOf(results);
  for (size_t i = 0; i < results.size(); ++i)
    spec.runs.push_back({runs[i], armAt(*results[i], plot::snapshotRows(rowsOf(*results[i]), snapshots))});
  return pushOutcome(L, plot::plotXY(spec, out), false);
}

int plotXYFn(lua_State* L) { return xyPlot(L, 0); }
int plotXYMethod(lua_State* L) { return xyPlot(L, 1); }

// ---- Animation -----------------------------------------------------------------------------

int animation(lua_State* L, int selfArg) {
  const int arg = selfArg + 1;
  PlotOptions p = splitOptions(L, arg, false);
  std::vector<const char*> keys = {"frames", "target", "targets", "path", "title", "file", "size"};
  if (!selfArg) keys.push_back("result");
  Options o(L, p.copyIdx, arg, keys);

  LuaResult* result = nullptr;
  if (selfArg) {
    result = &selfResult(L);
  } else {
    if (o.push("result") == LUA_TNIL) {
      lua_pop(L, 1);
      o.missing("result", "the Result of osclab.simulate to animate");
    }
    result = testResult(L, -1);
    std::string got = result ? "" : typeName(L, -1);
    lua_pop(L, 1);
    if (!result) o.fail("result", "Result expected, got " + got);
  }
  int frames = o.integer("frames", kDefaultFrames);
  if (frames < 2 || frames > plot::kMaxAnimationFrames)
    o.fail("frames", cat("a number of frames from 2 to ", plot::kMaxAnimationFrames, " expected, got ", frames));
  if (!std::holds_alternative<ArmDescription>(result->plant))
    throw ArgError(arg, cat("only arms can be animated; this run's plant is '", name(result->plant), "'"));
  plot::AnimationSpec spec;
  spec.targets = targetList(L, o);
  spec.path = o.string("path", "x");
  spec.title = o.string("title", "");
  plot::Output out = fileOutput(L, o, "a file name ending in .gif");
  spec.run = runsOf({result}).front();
  spec.frames = armAt(*result, plot::snapshotRows(rowsOf(*result), frames));
  return pushOutcome(L, plot::animateArm(spec, out), false);
}

int animateFn(lua_State* L) { return animation(L, 0); }
int animateMethod(lua_State* L) { return animation(L, 1); }

}  // namespace

void openPlots(lua_State* L) {
  const luaL_Reg fns[] = {{"plot", wrap<plotFn>},
                          {"plot_xy", wrap<plotXYFn>},
                          {"plot_3d", wrap<plot3DFn>},
                          {"plot_orientation_error", wrap<orientationErrorFn>},
                          {"animate", wrap<animateFn>},
                          {"plot_terminal", wrap<plotTerminalFn>},
                          {nullptr, nullptr}};
  setFunctions(L, fns);
  // The Result methods: its metatable's "methods" table (wrap_simulation.cpp) is what
  // res:name looks names up in.
  pushMetatable(L, kResultType);
  if (lua_istable(L, -1)) {
    if (lua_getfield(L, -1, "methods") == LUA_TTABLE) {
      const luaL_Reg methods[] = {{"plot", wrap<plotMethod>},
                                  {"plot_xy", wrap<plotXYMethod>},
                                  {"plot_3d", wrap<plot3DMethod>},
                                  {"plot_orientation_error", wrap<orientationErrorMethod>},
                                  {"animate", wrap<animateMethod>},
                                  {"plot_terminal", wrap<plotTerminalMethod>},
                                  {nullptr, nullptr}};
      setFunctions(L, methods);
    }
    lua_pop(L, 1);  // methods
  }
  lua_pop(L, 1);  // the metatable
}

}  // namespace osclab::lua
