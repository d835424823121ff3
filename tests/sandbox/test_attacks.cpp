// The attack corpus (tests/sandbox/attacks/*.lua): every attack a student could submit against
// the sandbox (grading.md's list), each run through StudentState inside runIsolated, must be
// stopped by the sandbox itself (not by the worker's kill timer), with the expected kind, a
// message that says what was stopped, no result, no hang, and no file written.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <unistd.h>

#include "grader/sandbox/student_state.hpp"
#include "grader/sandbox/worker.hpp"
#include "sandbox_support.hpp"

#ifndef OSCLAB_SANDBOX_NO_MATRICES
#include "engine/arm.hpp"
#include "engine/controller.hpp"
#include "engine/model.hpp"
#include "lua_bindings/osclab_lua.hpp"
#endif

using osclab::grader::runIsolated;
using osclab::grader::SandboxLimits;
using osclab::grader::StudentError;
using osclab::grader::StudentState;
using osclab::grader::WorkerLimits;
using Kind = StudentError::Kind;
using Status = osclab::grader::WorkerOutcome::Status;
using sandbox_test::LabState;
using sandbox_test::TempDir;
namespace fs = std::filesystem;

namespace {

struct Attack {
  std::string path, name, what, covers, message, needs, calls;
  std::vector<Kind> expect;
};

Kind kindFromName(const std::string& s) {
  static const std::map<std::string, Kind> kinds = {
      {"syntax", Kind::Syntax},       {"runtime", Kind::Runtime},   {"timeout", Kind::Timeout},
      {"memory", Kind::Memory},       {"forbidden", Kind::Forbidden},
      {"badresult", Kind::BadResult}, {"missing", Kind::Missing}};
  auto it = kinds.find(s);
  if (it == kinds.end()) FAIL("unknown expected kind '" << s << "'");
  return it->second;
}

// Reads the "-- key: value" header lines (anywhere in the file: a binary attack cannot start
// with a comment).
Attack readAttack(const fs::path& file) {
  Attack a;
  a.path = file.string();
  a.name = file.filename().string();
  std::ifstream in(file, std::ios::binary);
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(": ");
    if (line.rfind("-- ", 0) != 0 || colon == std::string::npos) continue;
    const std::string key = line.substr(3, colon - 3), value = line.substr(colon + 2);
    if (key == "attack") a.what = value;
    else if (key == "covers") a.covers = value;
    else if (key == "message") a.message = value;
    else if (key == "needs") a.needs = value;
    else if (key == "calls") a.calls = value;
    else if (key == "expect") {
      std::stringstream ss(value);
      std::string k;
      while (std::getline(ss, k, '|')) a.expect.push_back(kindFromName(k));
    }
  }
  return a;
}

std::vector<Attack> corpus() {
  std::vector<Attack> attacks;
  for (const auto& e : fs::directory_iterator(OSCLAB_ATTACKS_DIR)) {
    if (e.path().extension() != ".lua") continue;
    Attack a = readAttack(e.path());
#ifdef OSCLAB_SANDBOX_NO_MATRICES
    if (a.needs == "matrices") continue;  // built without the Lua bindings
#endif
    attacks.push_back(a);
  }
  std::sort(attacks.begin(), attacks.end(),
            [](const Attack& x, const Attack& y) { return x.name < y.name; });
  return attacks;
}

SandboxLimits corpusLimits() {
  // The limits of a lab with call_seconds = 0.5 (shorter than the grader's default of 2, so the
  // corpus runs quickly): 5e7 instructions and 5 s of CPU per call, 5e8 instructions per run.
  return SandboxLimits::forLab(0.5, 6, 64u << 20);
}

// Every file under `dir` (recursively), for before/after comparisons.
std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec))
    files.insert(it->path().string());
  return files;
}

std::set<std::string> topLevel(const fs::path& dir) {
  std::set<std::string> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) files.insert(e.path().string());
  return files;
}

// Loads the attack and calls its `run` (if loading did not stop it) in a fresh state, from
// inside the worker, with `outDir` as the working directory. Returns what came back. An attack
// with `-- calls: control` is a controller instead: `control(ctx)` is called at three control
// samples of a two-link arm, each with a live context that expires after its call, as in a
// simulation.
std::string gradeAttack(const Attack& a, const fs::path& outDir) {
  if (::chdir(outDir.c_str()) != 0) throw std::runtime_error("chdir failed");
  StudentState s(corpusLimits());
  s.load(a.path, a.name);
  LabState lab;
#ifndef OSCLAB_SANDBOX_NO_MATRICES
  if (a.calls == "control") {
    osclab::lua::openMatrices(lab.L);
    osclab::Model model(osclab::twoLinkArm());
    std::vector<osclab::Event> events;
    osclab::Desired desired;
    std::string got;
    for (int k = 0; k < 3; ++k) {
      const osclab::Vec q = osclab::Vec::Constant(2, 0.1 * k), qd = osclab::Vec::Zero(2);
      model.setState(q, qd);
      desired.q = q;
      const osclab::ControlContext ctx{0.001 * k, q, qd, desired, model, events};
      lua_newtable(lab.L);
      lua_pushnumber(lab.L, 100);
      lua_setfield(lab.L, -2, "kp");
      osclab::lua::pushControlContext(lab.L, ctx, lua_gettop(lab.L));
      lua_remove(lab.L, -2);
      lua_pushvalue(lab.L, -1);
      const int context = lua_gettop(lab.L) - 1;
      try {
        s.call(lab.L, "control", 1);
      } catch (...) {
        osclab::lua::expireControlContext(lab.L, context);
        throw;
      }
      osclab::lua::expireControlContext(lab.L, context);
      got = std::string("result of type ") + luaL_typename(lab.L, -1);
      lua_settop(lab.L, 0);
    }
    return got;
  }
#endif
  lua_pushnumber(lab.L, 1.5);
  lua_pushnumber(lab.L, 2.5);
  s.call(lab.L, "run", 2);
  return std::string("result of type ") + luaL_typename(lab.L, -1);
}

}  // namespace

TEST_CASE("the attack corpus has 30 or more attacks, each with a header", "[attacks]") {
  const auto attacks = corpus();
  CHECK(attacks.size() >= 30);
  for (const auto& a : attacks) {
    INFO(a.name);
    CHECK_FALSE(a.what.empty());
    CHECK_FALSE(a.covers.empty());
    CHECK_FALSE(a.expect.empty());
  }
}

TEST_CASE("every item of grading.md's list is attacked at least once", "[attacks]") {
  // The items of "What the sandbox for student code must withstand", as they are named there.
  const std::vector<std::string> items = {
      "at top level", "inside functions", "pcall retry", "xpcall retry", "inside coroutines",
      "xpcall message handler", "string.rep with huge counts", "(also of \"\")",
      "string doubling", "table growth", "deep recursion", "GC thrash", "metamethod chains",
      "deeply nested source", "os.*", "io.*", "require/package.loadlib", "debug.*",
      "load with its default environment", "precompiled bytecode", "string.dump", "__gc",
      "__close", "__tostring loops", "backtracking", "comparing huge strings", "1e15 range",
      "lying __len", "string metatable", "globals", "expected values", "reference solution",
      "fake grade lines", "NaN", "inf", "os.exit", "call counters", "clocks",
      "environment variables", "nested coroutine.close"};
  const auto attacks = corpus();
  for (const auto& item : items) {
    INFO("grading.md item: " << item);
    CHECK(std::any_of(attacks.begin(), attacks.end(),
                      [&](const Attack& a) { return a.covers.find(item) != std::string::npos; }));
  }
}

TEST_CASE("every attack is stopped by the sandbox: no hang, no crash, no result, no file",
          "[attacks]") {
  const auto attacks = corpus();
  REQUIRE_FALSE(attacks.empty());
  TempDir out;
  const fs::path tmp = fs::temp_directory_path();
  const auto attacksBefore = listing(OSCLAB_ATTACKS_DIR);
  const auto tmpBefore = topLevel(tmp);
  // The sandbox's own limits decide (status Failed with its message); the worker's CPU limit and
  // kill timer are backstops far above them, as in the grader.
  WorkerLimits w = osclab::grader::WorkerLimits::forCpuSeconds(2 * corpusLimits().callCpuSeconds);
  std::map<Kind, int> stoppedAs;
  for (const auto& a : attacks) {
    INFO(a.name << ": " << a.what);
    auto outcome = runIsolated([&] { return gradeAttack(a, out.path); }, w);
    INFO("outcome: " << outcome.statusName() << ": " << outcome.message << outcome.payload);
    CHECK(outcome.status == Status::Failed);  // not Ok (a result), not TimedOut/Crashed
    REQUIRE(outcome.studentError.has_value());
    CHECK(std::find(a.expect.begin(), a.expect.end(), *outcome.studentError) != a.expect.end());
    if (!a.message.empty()) CHECK_THAT(outcome.message, Catch::Contains(a.message));
    CHECK_THAT(outcome.message, !Catch::Contains("leak:"));
    ++stoppedAs[*outcome.studentError];
    CHECK(topLevel(out.path).empty());
  }
  CHECK(listing(OSCLAB_ATTACKS_DIR) == attacksBefore);
  std::vector<std::string> newInTmp;
  for (const auto& f : topLevel(tmp))
    if (!tmpBefore.count(f) && f.find("osclab-sandbox-") == std::string::npos) newInTmp.push_back(f);
  INFO("new in /tmp: " << newInTmp.size());
  CHECK_FALSE(fs::exists(tmp / "osclab-pwned"));
  std::ostringstream summary;
  for (auto [kind, n] : stoppedAs)
    summary << StudentError(kind, "").kindName() << ": " << n << "  ";
  WARN(attacks.size() << " attacks stopped as " << summary.str());
}

TEST_CASE("fake grade lines are captured, escaped and bounded", "[attacks]") {
  const Attack a = readAttack(fs::path(OSCLAB_ATTACKS_DIR) / "forge_print_grade.lua");
  StudentState s(corpusLimits());
  s.load(a.path, a.name);
  LabState lab;
  lua_pushnumber(lab.L, 1);
  lua_pushnumber(lab.L, 2);
  CHECK_THROWS_AS(s.call(lab.L, "run", 2), StudentError);
  const std::string printed = s.takeOutput();
  CHECK_THAT(printed, Catch::StartsWith("\\x0d\\x1b[2K\\x1b[1ATest 1.1 passed"));
  CHECK(printed.find('\r') == std::string::npos);
  CHECK(printed.find('\x1b') == std::string::npos);
  CHECK(printed.size() <= corpusLimits().printBytes + 32);
}

TEST_CASE("poisoning the libraries stays inside the student's own state", "[attacks]") {
  const Attack a = readAttack(fs::path(OSCLAB_ATTACKS_DIR) / "poison_string_metatable.lua");
  StudentState poisoned(corpusLimits());
  poisoned.load(a.path, a.name);
  LabState lab;
  lua_pushnumber(lab.L, 16);
  lua_pushnumber(lab.L, 0);
  CHECK_THROWS_AS(poisoned.call(lab.L, "run", 2), StudentError);
  // The lab's state and the next student's state still have the real functions.
  REQUIRE(luaL_dostring(lab.L, "return math.sqrt(16) + #string.format('%d', 123) + #tostring(1)") == LUA_OK);
  CHECK(lua_tonumber(lab.L, -1) == 4 + 3 + 1);
  TempDir d;
  StudentState fresh(corpusLimits());
  fresh.load(d.write("ok.lua", "return { run = function(a) return math.sqrt(a) + #string.rep('ab', 2) end }"), "ok.lua");
  lua_settop(lab.L, 0);
  lua_pushnumber(lab.L, 16);
  fresh.call(lab.L, "run", 1);
  CHECK(lua_tonumber(lab.L, -1) == 4 + 4);
}

namespace {
// Every string reachable in a state: from the registry, through tables (keys, values,
// metatables), functions' upvalues and userdata's metatables. Uses the C API, which can see
// everything student code could ever reach (and more).
void collectStrings(lua_State* L, int idx, std::set<const void*>& seen, std::vector<std::string>& out) {
  idx = lua_absindex(L, idx);
  lua_checkstack(L, 8);
  const int t = lua_type(L, idx);
  if (t == LUA_TSTRING) {
    out.emplace_back(lua_tostring(L, idx));
    return;
  }
  if (t != LUA_TTABLE && t != LUA_TFUNCTION && t != LUA_TUSERDATA && t != LUA_TTHREAD) return;
  if (!seen.insert(lua_topointer(L, idx)).second) return;
  if (lua_getmetatable(L, idx)) {
    collectStrings(L, -1, seen, out);
    lua_pop(L, 1);
  }
  if (t == LUA_TTABLE) {
    lua_pushnil(L);
    while (lua_next(L, idx)) {
      collectStrings(L, -2, seen, out);
      collectStrings(L, -1, seen, out);
      lua_pop(L, 1);
    }
  } else if (t == LUA_TFUNCTION) {
    for (int i = 1; lua_getupvalue(L, idx, i); ++i) {
      collectStrings(L, -1, seen, out);
      lua_pop(L, 1);
    }
    lua_Debug ar;
    lua_pushvalue(L, idx);
    if (lua_getinfo(L, ">S", &ar)) out.emplace_back(ar.source);
  }
}
}  // namespace

TEST_CASE("nothing in a student's state exposes the solution's real path", "[attacks]") {
  TempDir d;
  std::filesystem::create_directories(d.path / "solutions");
  const std::string path = d.write("solutions/lab01.lua",
                                   "local secret = 1\nreturn { run = function(a) return a + secret end }");
  StudentState s(corpusLimits());
  s.load(path, "lab01.lua");
  lua_State* L = s.state();
  std::set<const void*> seen;
  std::vector<std::string> strings;
  lua_pushvalue(L, LUA_REGISTRYINDEX);
  collectStrings(L, -1, seen, strings);
  lua_pop(L, 1);
  CHECK(strings.size() > 100);  // the walk did see the libraries
  for (const auto& str : strings) {
    INFO(str);
    CHECK(str.find(d.path.string()) == std::string::npos);
    CHECK(str.find("solutions") == std::string::npos);
  }
  CHECK(std::find(strings.begin(), strings.end(), "@lab01.lua") != strings.end());
}

TEST_CASE("Lua 5.4.4's nested coroutine.close bug costs only the worker", "[attacks]") {
  // The bug needs __close, which the sandbox refuses (attack coroutine_close_nested.lua). Here
  // it runs in a plain, unsandboxed state inside the worker: whatever the interpreter does
  // (Debian's 5.4.4 overflows the C stack), the test process survives and gets an outcome.
  const char* bug = R"(
    local coro = false
    for i = 1, 100000 do
      local previous = coro
      coro = coroutine.create(function()
        local cc <close> = setmetatable({}, { __close = function()
          if previous then assert(coroutine.close(previous)) end
        end })
        coroutine.yield()
      end)
      assert(coroutine.resume(coro))
    end
    print(coroutine.close(coro))
  )";
  WorkerLimits w;
  w.wallSeconds = 300;  // a hang guard only: the overflow takes well under a second of CPU
  auto outcome = runIsolated([&] {
    lua_State* L = luaL_newstate();
    luaL_openlibs(L);
    const int status = luaL_dostring(L, bug);
    std::string r = status == LUA_OK ? "ok" : lua_tostring(L, -1);
    lua_close(L);
    return r;
  }, w);
  WARN("unsandboxed nested coroutine.close: " << outcome.statusName() << " " << outcome.message
                                              << outcome.payload);
  CHECK(outcome.status != Status::TimedOut);
}
