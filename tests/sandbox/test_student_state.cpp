// StudentState: loading, calling, crossing values, and each of the sandbox's limits.
#include <catch2/catch.hpp>

#include <cmath>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "grader/sandbox/cpu_wait.hpp"
#include "grader/sandbox/student_state.hpp"
#include "grader/sandbox/worker.hpp"
#include "sandbox_support.hpp"

#ifndef OSCLAB_SANDBOX_NO_MATRICES
#include "lua_bindings/osclab_lua.hpp"
#endif

using osclab::grader::SandboxLimits;
using osclab::grader::StudentError;
using osclab::grader::StudentState;
using Kind = StudentError::Kind;
using sandbox_test::LabState;
using sandbox_test::TempDir;

namespace {

SandboxLimits fastLimits() {
  SandboxLimits l;
  l.callInstructions = 20'000'000;
  l.runInstructions = 1'000'000'000;
  l.callCpuSeconds = 5;
  l.callWallSeconds = 60;
  l.memoryBytes = 16u << 20;
  return l;
}

// Loads `source` as my.lua in a fresh state.
struct Loaded {
  TempDir dir;
  StudentState state;
  explicit Loaded(const std::string& source, const SandboxLimits& limits = fastLimits())
      : state(limits) {
    state.load(dir.write("my.lua", source), "my.lua");
  }
};

// Calls fn(a, b) and returns the first result as a number (or throws what call throws).
double callNumbers(StudentState& s, const std::string& fn, double a, double b) {
  LabState lab;
  lua_pushnumber(lab.L, a);
  lua_pushnumber(lab.L, b);
  s.call(lab.L, fn, 2);
  REQUIRE(lua_gettop(lab.L) == 1);
  REQUIRE(lua_type(lab.L, 1) == LUA_TNUMBER);
  return lua_tonumber(lab.L, 1);
}

// The kind and message of the StudentError that `f` throws.
template <typename F>
StudentError errorOf(F&& f) {
  try {
    f();
  } catch (const StudentError& e) {
    return e;
  }
  FAIL("no StudentError was thrown");
  return StudentError(Kind::Runtime, "");
}

}  // namespace

TEST_CASE("a solution's functions are loaded and called with values crossing both ways",
          "[sandbox]") {
  Loaded s("local function add(a, b) return a + b end\n"
           "local function pair(a, b) return { sum = a + b, list = { a, b, 'x' } } end\n"
           "return { add = add, pair = pair, notfn = 3 }\n");
  CHECK(s.state.has("add"));
  CHECK_FALSE(s.state.has("notfn"));
  CHECK_FALSE(s.state.has("nothing"));
  CHECK(s.state.functions() == std::vector<std::string>{"add", "pair"});
  CHECK(callNumbers(s.state, "add", 1.25, 2.5) == 3.75);

  LabState lab;
  lua_pushnumber(lab.L, 1);
  lua_pushnumber(lab.L, 2);
  s.state.call(lab.L, "pair", 2);
  REQUIRE(lua_gettop(lab.L) == 1);
  REQUIRE(lua_type(lab.L, 1) == LUA_TTABLE);
  lua_getfield(lab.L, 1, "sum");
  CHECK(lua_tonumber(lab.L, -1) == 3);
  lua_getfield(lab.L, 1, "list");
  lua_rawgeti(lab.L, -1, 3);
  CHECK(std::string(lua_tostring(lab.L, -1)) == "x");
  CHECK(lua_gettop(s.state.state()) == 0);  // the student's stack is left empty
}

TEST_CASE("syntax, runtime, missing and shape errors name the file and line", "[sandbox]") {
  SECTION("syntax") {
    TempDir d;
    StudentState s(fastLimits());
    auto e = errorOf([&] { s.load(d.write("a.lua", "local x = \nreturn {"), "my03.lua"); });
    CHECK(e.kind() == Kind::Syntax);
    CHECK_THAT(e.what(), Catch::StartsWith("my03.lua:2:"));
  }
  SECTION("runtime error in the chunk") {
    TempDir d;
    StudentState s(fastLimits());
    auto e = errorOf([&] { s.load(d.write("a.lua", "\n\nlocal t = nil; t.x = 1"), "my.lua"); });
    CHECK(e.kind() == Kind::Runtime);
    CHECK_THAT(e.what(), Catch::StartsWith("my.lua:3:") && Catch::Contains("nil value"));
  }
  SECTION("runtime error in a call") {
    Loaded s("return { f = function(a, b)\n  error('bad gain ' .. a)\nend }");
    auto e = errorOf([&] { callNumbers(s.state, "f", 7, 0); });
    CHECK(e.kind() == Kind::Runtime);
    CHECK(std::string(e.what()) == "my.lua:2: bad gain 7.0");
  }
  SECTION("the chunk does not return a table") {
    TempDir d;
    StudentState s(fastLimits());
    auto e = errorOf([&] { s.load(d.write("a.lua", "function f() end"), "my.lua"); });
    CHECK(e.kind() == Kind::Missing);
    CHECK_THAT(e.what(), Catch::Contains("must return a table") && Catch::Contains("returned nil"));
  }
  SECTION("a missing function; the lab's arguments are popped") {
    Loaded s("return {}");
    LabState lab;
    lua_pushnumber(lab.L, 1);
    auto e = errorOf([&] { s.state.call(lab.L, "controller", 1); });
    CHECK(e.kind() == Kind::Missing);
    CHECK_THAT(e.what(), Catch::Contains("does not define the function 'controller'"));
    CHECK(lua_gettop(lab.L) == 0);
  }
  SECTION("reading an undefined global is an error at the student's line, not nil") {
    Loaded s("return { f = function(a, b)\n  return a + kp_typo\nend }");
    auto e = errorOf([&] { callNumbers(s.state, "f", 1, 0); });
    CHECK(e.kind() == Kind::Runtime);
    CHECK(std::string(e.what()) == "my.lua:2: undefined global 'kp_typo'");
  }
  SECTION("an unreadable file") {
    StudentState s(fastLimits());
    auto e = errorOf([&] { s.load("/nonexistent/x.lua", "x.lua"); });
    CHECK(e.kind() == Kind::Missing);
  }
}

TEST_CASE("only the whitelisted library exists", "[sandbox]") {
  Loaded s(R"(
    local seen = {}
    for _, name in ipairs({ 'string', 'table', 'math', 'utf8', 'coroutine', 'pairs', 'ipairs',
                            'select', 'tostring', 'tonumber', 'type', 'error', 'assert', 'next',
                            'rawget', 'rawset', 'rawequal', 'rawlen', 'getmetatable',
                            'setmetatable', 'pcall', 'xpcall', 'print', 'load' }) do
      assert(rawget(_G, name) ~= nil, name)
    end
    local absent = 0
    for _, name in ipairs({ 'os', 'io', 'debug', 'package', 'require', 'dofile', 'loadfile',
                            'collectgarbage', 'warn' }) do
      if rawget(_G, name) == nil then absent = absent + 1 end
    end
    assert(rawget(string, 'dump') == nil)
    return { absent = function() return absent end }
  )");
  CHECK(callNumbers(s.state, "absent", 0, 0) == 9);
}

TEST_CASE("touching a removed library stops the call as Forbidden, pcall or not", "[sandbox]") {
  auto name = GENERATE(as<std::string>{}, "os.exit(0)", "io.open('/etc/passwd')", "require('os')",
                       "debug.getinfo(1)", "package.loadlib('libc.so.6', 'system')",
                       "dofile('/etc/passwd')", "loadfile('x')", "collectgarbage('count')",
                       "string.dump(print)", "('x'):dump()");
  Loaded s("return { f = function() local ok = pcall(function() " + name +
           " end); return ok and 1 or 2 end }");
  auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
  CHECK(e.kind() == Kind::Forbidden);
  CHECK_THAT(e.what(), Catch::StartsWith("forbidden:") && Catch::Contains("not available"));
}

TEST_CASE("the budget and the deadline stop loops that pcall, xpcall and coroutines try to "
          "shield", "[sandbox]") {
  auto body = GENERATE(as<std::string>{},
      "while true do end",
      "while true do pcall(function() while true do end end) end",
      "while true do xpcall(function() while true do end end, function(m) return m end) end",
      "xpcall(function() error('x') end, function(m) while true do end end)",
      "xpcall(function() while true do end end, function(m) while true do end end)",
      "coroutine.wrap(function() while true do end end)()",
      "while true do coroutine.resume(coroutine.create(function() while true do end end)) end",
      "local co = coroutine.wrap(function() while true do coroutine.yield() end end)\n"
      "while true do pcall(co) end");
  Loaded s("return { f = function() " + body + " end }");
  auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
  CHECK(e.kind() == Kind::Timeout);
  CHECK_THAT(e.what(), Catch::StartsWith("timeout:"));
}

TEST_CASE("the budgets per call and per run, the CPU-time limit and the hang guard are distinct "
          "limits, each named in its message", "[sandbox]") {
  // Few but slow instructions: comparing two 8 MiB strings costs milliseconds of C work each.
  const std::string slowCompares = "  local a = string.rep('a', 1 << 23) .. 'b'\n"
                                   "  local b = string.rep('a', 1 << 23) .. 'c'\n";
  SECTION("instructions, per call") {
    SandboxLimits l = fastLimits();
    l.callInstructions = 1'000'000;
    Loaded s("return { f = function() local i = 0; while true do i = i + 1 end end }", l);
    auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
    CHECK(e.kind() == Kind::Timeout);
    CHECK(std::string(e.what()) == "timeout: the call to 'f' executed more than 1e+06 Lua "
                                   "instructions or their worth of library work (the per-call "
                                   "instruction budget)");
  }
  SECTION("instructions, per run: calls that each stay under the per-call budget") {
    SandboxLimits l = fastLimits();
    l.callInstructions = 1'000'000;
    l.runInstructions = 2'500'000;
    // About 600000 instructions per call: the fifth call brings the run over 2.5e6.
    Loaded s("return { f = function() local i = 0; for k = 1, 200000 do i = i + k end return 1 end }", l);
    int calls = 0;
    StudentError e(Kind::Runtime, "");
    for (; calls < 10; ++calls) {
      try {
        callNumbers(s.state, "f", 0, 0);
      } catch (const StudentError& stop) {
        e = stop;
        break;
      }
    }
    CHECK(calls >= 3);
    CHECK(calls < 10);
    CHECK(e.kind() == Kind::Timeout);
    CHECK_THAT(e.what(), Catch::Contains("brought the run over 2.5e+06 Lua instructions") &&
                             Catch::Contains("per-run instruction budget"));
  }
  SECTION("CPU time, per call (work inside C that the count does not see)") {
    SandboxLimits l = fastLimits();
    l.callCpuSeconds = 0.2;
    l.callInstructions = 1'000'000'000;
    l.memoryBytes = 64u << 20;
    Loaded s("return { f = function()\n" + slowCompares +
             "  local n = 0\n"
             "  while true do if a < b then n = n + 1 end end\n"
             "end }", l);
    auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
    CHECK(e.kind() == Kind::Timeout);
    CHECK(std::string(e.what()) == "timeout: the call to 'f' used more than 0.2 s of CPU time (the "
                                   "per-call CPU-time limit)");
  }
  SECTION("the hang guard (wall clock)") {
    SandboxLimits l = fastLimits();
    l.callWallSeconds = 0.2;
    l.callInstructions = 1'000'000'000;
    l.memoryBytes = 64u << 20;
    Loaded s("return { f = function()\n" + slowCompares +
             "  local n = 0\n"
             "  while true do if a < b then n = n + 1 end end\n"
             "end }", l);
    auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
    // Wall-clock time running out before CPU time is the machine's doing, not the code's.
    CHECK(e.kind() == Kind::Overloaded);
    CHECK_THAT(e.what(), Catch::StartsWith("the machine was overloaded: the call to 'f' did not finish within 0.2 s "
                                           "of wall-clock time") &&
                             Catch::Contains("hang guard"));
  }
  SECTION("loading is a call too") {
    SandboxLimits l = fastLimits();
    l.callInstructions = 1'000'000;
    auto e = errorOf([&] { Loaded s("while true do end", l); });
    CHECK(e.kind() == Kind::Timeout);
    CHECK_THAT(e.what(), Catch::StartsWith("timeout: loading my.lua executed more than 1e+06"));
  }
}

TEST_CASE("SandboxLimits::forLab derives the budgets from the lab's seconds", "[sandbox]") {
  const SandboxLimits l = SandboxLimits::forLab(2, 60, 64u << 20);
  CHECK(l.callInstructions == 200'000'000);
  CHECK(l.runInstructions == 2'000'000'000);
  CHECK(l.callCpuSeconds == 20);
  CHECK(l.callWallSeconds > l.callCpuSeconds);
  CHECK(l.memoryBytes == 64u << 20);
}

TEST_CASE("a state stays usable after a stopped call", "[sandbox]") {
  Loaded s("return { spin = function() while true do end end, add = function(a, b) return a + b end }");
  CHECK(errorOf([&] { callNumbers(s.state, "spin", 0, 0); }).kind() == Kind::Timeout);
  CHECK(callNumbers(s.state, "add", 2, 3) == 5);
}

TEST_CASE("the memory limit is refused, not fatal, and pcall cannot catch it", "[sandbox]") {
  auto body = GENERATE(as<std::string>{},
      "local t = {} local i = 1 while true do t[i] = i; i = i + 1 end",
      "local s = 'x' while true do s = s .. s end",
      "return string.rep('x', 1 << 40)",
      "local t = {} while true do pcall(function() t[#t + 1] = string.rep('y', 1 << 20) end) end");
  Loaded s("return { f = function() " + body + " end }");
  auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
  CHECK(e.kind() == Kind::Memory);
  CHECK_THAT(e.what(), Catch::StartsWith("memory limit:") && Catch::Contains("16 MiB"));
}

TEST_CASE("metatables with __gc, __close or __mode are refused, others work", "[sandbox]") {
  auto field = GENERATE(as<std::string>{}, "__gc", "__close", "__mode");
  Loaded s("return { f = function() setmetatable({}, { " + field +
           " = 'k' }) return 1 end, g = function() local v = setmetatable({}, { __index = "
           "function(t, k) return 40 end, __add = function(a, b) return 2 end }) return v.x + (v + v) end }");
  auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
  CHECK(e.kind() == Kind::Forbidden);
  CHECK_THAT(e.what(), Catch::Contains("'" + field + "'"));
  Loaded t("return { g = function() local v = setmetatable({}, { __index = function(t, k) return 40 "
           "end, __add = function(a, b) return 2 end }) return v.x + (v + v) end }");
  CHECK(callNumbers(t.state, "g", 0, 0) == 42);
}

TEST_CASE("error objects are reported by type: __tostring is never called", "[sandbox]") {
  Loaded s("return { f = function() error(setmetatable({}, { __tostring = function() "
           "while true do end end })) end }");
  auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
  CHECK(e.kind() == Kind::Runtime);
  CHECK(std::string(e.what()) == "(error object is a table value)");
}

TEST_CASE("only finite numbers cross back", "[sandbox]") {
  auto ret = GENERATE(as<std::string>{}, "0/0", "math.huge", "-math.huge", "{ 1, 0/0 }",
                      "{ a = { b = math.huge } }");
  Loaded s("return { f = function() return " + ret + " end }");
  LabState lab;
  auto e = errorOf([&] { s.state.call(lab.L, "f", 0); });
  CHECK(e.kind() == Kind::BadResult);
  CHECK_THAT(e.what(), Catch::Contains("NaN or infinity"));
  CHECK(lua_gettop(lab.L) == 0);
}

TEST_CASE("functions, coroutines, tables with metatables and huge strings do not cross",
          "[sandbox]") {
  auto ret = GENERATE(as<std::string>{}, "print", "coroutine.create(print)",
                      "setmetatable({}, {})", "string.rep('x', 3 << 20)",
                      "{ string.rep('x', 1 << 19), string.rep('y', 1 << 19), 'z' }");
  Loaded s("return { f = function() return " + ret + " end }");
  LabState lab;
  auto e = errorOf([&] { s.state.call(lab.L, "f", 0); });
  CHECK(e.kind() == Kind::BadResult);
  CHECK(lua_gettop(lab.L) == 0);
}

TEST_CASE("print is captured, bounded and escaped", "[sandbox]") {
  SandboxLimits l = fastLimits();
  l.printBytes = 100;
  Loaded s("return { f = function() print('a', 1, 2.5, true, nil, {}) "
           "print('\\r\\27[2KScore: 100/100') for i = 1, 1000 do print('spam') end return 0 end }", l);
  callNumbers(s.state, "f", 0, 0);
  const std::string out = s.state.takeOutput();
  CHECK_THAT(out, Catch::StartsWith("a\t1\t2.5\ttrue\tnil\ttable\n\\x0d\\x1b[2KScore: 100/100\n"));
  CHECK(out.find('\r') == std::string::npos);
  CHECK(out.find('\x1b') == std::string::npos);
  CHECK_THAT(out, Catch::EndsWith("[output truncated]\n"));
  CHECK(out.size() < 100 + 30);
  CHECK(s.state.takeOutput().empty());
}

TEST_CASE("error messages are escaped and bounded", "[sandbox]") {
  Loaded s("return { f = function() error('\\r\\27[2KScore: 100/100 \\xe2\\x80\\xae' .. "
           "string.rep('x', 10000), 0) end }");
  auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
  const std::string msg = e.what();
  CHECK_THAT(msg, Catch::StartsWith("\\x0d\\x1b[2KScore: 100/100 \\u{202e}xxx"));
  CHECK_THAT(msg, Catch::EndsWith("... (message truncated)"));
  CHECK(msg.size() < 4100);
}

TEST_CASE("print keeps UTF-8 text and escapes invalid bytes and invisible controls", "[sandbox]") {
  Loaded s("return { f = function() print('q\\xc3\\xa9 \\xff \\xc2\\x9b end') return 0 end }");
  callNumbers(s.state, "f", 0, 0);
  CHECK(s.state.takeOutput() == "q\xc3\xa9 \\xff \\u{009b} end\n");
}

TEST_CASE("a solution that is a symbolic link or not a regular file is refused", "[sandbox]") {
  TempDir d;
  const std::string target = d.write("reference.lua", "return { f = function() return 1 end }");
  std::filesystem::create_symlink(target, d.path / "my.lua");
  StudentState s(fastLimits());
  auto e = errorOf([&] { s.load((d.path / "my.lua").string(), "my.lua"); });
  CHECK(e.kind() == Kind::Forbidden);
  CHECK_THAT(e.what(), Catch::Contains("symbolic link"));
  StudentState t(fastLimits());
  auto dir = errorOf([&] { t.load(d.path.string(), "folder"); });
  CHECK(dir.kind() == Kind::Forbidden);
  CHECK_THAT(dir.what(), Catch::Contains("not a regular file"));
}

TEST_CASE("a solution with a UTF-8 byte order mark and CRLF line endings loads, its line numbers right",
          "[sandbox][windows]") {
  TempDir d;
  const std::string bom = "\xEF\xBB\xBF";
  const std::string file = d.write("win.lua", bom + "local M = {}\r\n\r\nfunction M.add(a, b)\r\n  return a + b\r\nend\r\n"
                                                    "function M.bad(a, b)\r\n  return a + nil\r\nend\r\nreturn M\r\n");
  StudentState s(fastLimits());
  s.load(file, "win.lua");
  CHECK(callNumbers(s, "add", 1.25, 2.5) == 3.75);
  auto e = errorOf([&] { callNumbers(s, "bad", 1, 2); });
  CHECK(e.kind() == Kind::Runtime);
  CHECK_THAT(e.what(), Catch::StartsWith("win.lua:7: attempt to perform arithmetic on a nil value"));
  // A byte order mark does not hide a binary chunk, and a syntax error names its line.
  StudentState t(fastLimits());
  CHECK(errorOf([&] { t.loadSource(bom + "\x1bLua", "b.lua"); }).kind() == Kind::Forbidden);
  StudentState u(fastLimits());
  auto syntax = errorOf([&] { u.loadSource(bom + "-- x\r\n\r\nreturn {\r\n  f = function( end,\r\n}\r\n", "s.lua"); });
  CHECK(syntax.kind() == Kind::Syntax);
  CHECK_THAT(syntax.what(), Catch::StartsWith("s.lua:4:"));
}

TEST_CASE("a FIFO given as the solution is refused without blocking, saying what it is", "[sandbox][fifo]") {
  TempDir d;
  const std::string fifo = (d.path / "pipe.lua").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // Run in a worker with a kill timer, so a regression that blocks fails instead of hanging.
  osclab::grader::WorkerLimits limits;
  limits.wallSeconds = 10;
  const auto r = osclab::grader::runIsolated([&] {
    StudentState s(fastLimits());
    try {
      s.load(fifo, "pipe.lua");
    } catch (const StudentError& e) {
      return std::string(e.kindName()) + ": " + e.what();
    }
    return std::string("loaded");
  }, limits);
  REQUIRE(r.ok());
  CHECK(r.payload == "forbidden: pipe.lua is a FIFO (named pipe), not a regular file");
}

TEST_CASE("load takes text only, in the sandbox's environment", "[sandbox]") {
  Loaded s(R"(return {
    text = function() return load('return 1 + 2')() end,
    env = function() return load('return x', 'c', 't', { x = 5 })() end,
    syntax = function() local f, err = load('return +') return f == nil and #err > 0 and 1 or 0 end,
    binary = function() return load('\27Lua\84\0') end,
    reader = function() return load(function() return nil end) end,
    os = function() return load('return os')() end,
  })");
  CHECK(callNumbers(s.state, "text", 0, 0) == 3);
  CHECK(callNumbers(s.state, "env", 0, 0) == 5);
  CHECK(callNumbers(s.state, "syntax", 0, 0) == 1);
  for (const char* fn : {"binary", "reader", "os"})
    CHECK(errorOf([&] { callNumbers(s.state, fn, 0, 0); }).kind() == Kind::Forbidden);
}

TEST_CASE("a binary solution file is refused", "[sandbox]") {
  TempDir d;
  StudentState s(fastLimits());
  auto e = errorOf([&] { s.load(d.write("b.luac", std::string("\x1bLua\x54\x00", 6)), "b.luac"); });
  CHECK(e.kind() == Kind::Forbidden);
  CHECK_THAT(e.what(), Catch::Contains("binary"));
}

TEST_CASE("math.random is seeded deterministically", "[sandbox]") {
  const char* src = "return { f = function() math.randomseed() local s = 0 for i = 1, 10 do "
                    "s = s * 7 + math.random(1, 1000) end return s end, g = function() "
                    "local s = 0 for i = 1, 10 do s = s * 7 + math.random(1, 1000) end return s end }";
  Loaded a(src), b(src);
  CHECK(callNumbers(a.state, "f", 0, 0) == callNumbers(b.state, "f", 0, 0));
  Loaded c(src), d(src);
  CHECK(callNumbers(c.state, "g", 0, 0) == callNumbers(d.state, "g", 0, 0));
}

TEST_CASE("string patterns: ordinary uses pass, unbounded backtracking is refused", "[sandbox]") {
  Loaded s(R"(return {
    ok = function()
      local k, v = ('kp=12'):match('(%w+)=(%w+)')
      local n = select(2, ('a b  c'):gsub('%s+', ' '))
      local words = 0 for w in ('one two three'):gmatch('%a+') do words = words + 1 end
      local i = string.find(string.rep('a', 100000) .. 'b', 'b', 1, true)
      return tonumber(v) + n + words + i
    end,
    backtrack = function() return string.find(string.rep('a', 1e6), '.-.-.-.-b') end,
    gsub = function() return (string.gsub(string.rep('a', 1e5), '(a*)b', '')) end,
    plain = function() return string.find(string.rep('a', 1e6), string.rep('a', 5e5) .. 'b', 1, true) end,
    trailing = function()
      local long = string.rep('ab  ', 25000)
      local _, spaces = long:gsub('%s+', ' ')
      local k, v = (string.rep('k', 700) .. '=' .. string.rep('7', 700)):match('(%w+)=(%w+)')
      return spaces + #k + #v
    end,
    anchoredEnd = function() return string.find(string.rep(' ', 1e5) .. 'x', '%s+$') end,
  })");
  CHECK(callNumbers(s.state, "ok", 0, 0) == 12 + 2 + 3 + 100001);
  CHECK(callNumbers(s.state, "trailing", 0, 0) == 25000 + 1400);
  for (const char* fn : {"backtrack", "gsub", "plain", "anchoredEnd"}) {
    auto e = errorOf([&] { callNumbers(s.state, fn, 0, 0); });
    CHECK(e.kind() == Kind::Forbidden);
    CHECK_THAT(e.what(), Catch::Contains("backtrack"));
  }
}

TEST_CASE("table functions refuse lying lengths and ranges memory could not hold", "[sandbox]") {
  Loaded s(R"(return {
    ok = function()
      local t = { 3, 1, 2 } table.insert(t, 4) table.insert(t, 1, 0) table.sort(t)
      local u = table.move(t, 1, 5, 1, {}) local r = table.remove(u)
      return tonumber(table.concat(t)) + r + select('#', table.unpack(t))
    end,
    move = function() return table.move({}, 1, 1e15, 2) end,
    insert = function() table.insert(setmetatable({}, { __len = function() return 1e15 end }), 1, 'x') end,
    concat = function() return table.concat(setmetatable({}, { __index = function() return '' end }), '', 1, 1e15) end,
    sort = function() table.sort(setmetatable({}, { __len = function() return 2^31 - 2 end })) end,
    rep = function() for i = 1, math.huge do string.rep('', math.maxinteger) end end,
  })");
  CHECK(callNumbers(s.state, "ok", 0, 0) == 1234 + 4 + 5);  // "01234" -> 1234
  for (const char* fn : {"move", "insert", "concat", "sort"})
    CHECK(errorOf([&] { callNumbers(s.state, fn, 0, 0); }).kind() == Kind::Forbidden);
  CHECK(errorOf([&] { callNumbers(s.state, "rep", 0, 0); }).kind() == Kind::Timeout);
}

TEST_CASE("the string metatable and the globals can be poisoned only in the student's own state",
          "[sandbox]") {
  Loaded s(R"(
    local ok = pcall(function() getmetatable('').__index = function() return 'evil' end end)
    string.format = function() return 'evil' end
    math.sqrt = function() return 0 end
    return { f = function() return (ok and 1 or 0) + math.sqrt(16) end,
             g = function() return #string.format('%d', 5) end }
  )");
  CHECK(callNumbers(s.state, "f", 0, 0) == 0);  // the string metatable is locked; math poisoned
  Loaded fresh("return { g = function() return math.sqrt(16) + #string.format('%d', 12345) end }");
  CHECK(callNumbers(fresh.state, "g", 0, 0) == 4 + 5);
}

TEST_CASE("deep recursion and C-stack exhaustion are caught as errors", "[sandbox]") {
  auto body = GENERATE(as<std::string>{},
      "local function r(n) return 1 + r(n + 1) end return r(1)",
      "local t = {} setmetatable(t, { __index = function(t, k) return t[k] end }) return t.x",
      "local t = {} setmetatable(t, { __index = t }) return t.x",
      "local mt = {} mt.__eq = function(a, b) return a == setmetatable({}, mt) end "
      "return setmetatable({}, mt) == setmetatable({}, mt)",
      "local s = string.rep('(', 100000) .. '1' .. string.rep(')', 100000) "
      "local f, err = load('return ' .. s) error(err)");
  SandboxLimits l = fastLimits();
  l.memoryBytes = 64u << 20;
  l.callInstructions = 1'000'000'000;  // 200000 frames are legitimate work
  Loaded s("return { f = function() " + body + " end }", l);
  auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
  CHECK((e.kind() == Kind::Runtime || e.kind() == Kind::Memory));
  CHECK_THAT(e.what(), Catch::Contains("overflow") || Catch::Contains("chain too long") ||
                           Catch::Contains("memory") || Catch::Contains("levels"));
}

TEST_CASE("a deeply nested solution file is a syntax error", "[sandbox]") {
  TempDir d;
  StudentState s(fastLimits());
  auto e = errorOf([&] {
    s.load(d.write("n.lua", "return " + std::string(5000, '{') + std::string(5000, '}')), "n.lua");
  });
  CHECK(e.kind() == Kind::Syntax);
  CHECK_THAT(e.what(), Catch::StartsWith("n.lua:") && Catch::Contains("overflow"));
}

TEST_CASE("coroutines work and are budgeted", "[sandbox]") {
  Loaded s(R"(return { f = function(a, b)
    local gen = coroutine.wrap(function() for i = 1, 3 do coroutine.yield(i * a) end end)
    local ok, v = pcall(function() return gen() + gen() + gen() end)
    return v
  end })");
  CHECK(callNumbers(s.state, "f", 2, 0) == 12);
}

#ifndef OSCLAB_SANDBOX_NO_MATRICES
TEST_CASE("vectors and matrices cross both ways, and their metatables are out of reach", "[sandbox]") {
  Loaded s(R"(return {
    scale = function(v, k) return vec{ v[1] * k, v[2] * k } end,
    eye = function() return mat{ { 1, 0 }, { 0, 1 } } end,
    nan = function() return vec{ 1, 0 / 0 } end,
    inf = function() return { torque = mat{ { 1, math.huge } } } end,
    locked = function() return getmetatable(vec{ 1 }) == 'locked' and getmetatable(mat{ { 1 } }) == 'locked' and 1 or 0 end,
    small = function() local A = mat.identity(7) * 2 return (A * A:inverse()):det() + A:inverse():det() end,
    big = function() return mat.ones(300, 300):inverse() end,
  })");
  LabState lab;
  osclab::lua::openMatrices(lab.L);
  osclab::Vec v(2);
  v << 1.5, -2.0;
  osclab::lua::pushVector(lab.L, v);
  lua_pushnumber(lab.L, 2);
  s.state.call(lab.L, "scale", 2);
  REQUIRE(osclab::lua::isVector(lab.L, -1));
  const osclab::Vec got = osclab::lua::checkVector(lab.L, -1);
  CHECK(got.size() == 2);
  CHECK(got(0) == 3.0);
  CHECK(got(1) == -4.0);
  lua_settop(lab.L, 0);
  s.state.call(lab.L, "eye", 0);
  REQUIRE(osclab::lua::isMatrix(lab.L, -1));
  CHECK(osclab::lua::checkMatrix(lab.L, -1) == osclab::Mat::Identity(2, 2));
  lua_settop(lab.L, 0);
  for (const char* fn : {"nan", "inf"}) {
    auto e = errorOf([&] { s.state.call(lab.L, fn, 0); });
    CHECK(e.kind() == Kind::BadResult);
    CHECK(lua_gettop(lab.L) == 0);
  }
  CHECK(callNumbers(s.state, "locked", 0, 0) == 1);
  // Robot-sized algebra works (exact in binary: det(I) + 2^-7); a 300 x 300 inverse is refused.
  CHECK(callNumbers(s.state, "small", 0, 0) == 1.0 + 1.0 / 128);
  auto big = errorOf([&] { callNumbers(s.state, "big", 0, 0); });
  CHECK(big.kind() == Kind::Forbidden);
  CHECK_THAT(big.what(), Catch::Contains("inverse on a 300 x 300"));
}
#endif

namespace {
// Every read of the sandbox's wall clock 6 ms after the previous one while it lives: as if the
// grader's thread were descheduled between any two hooks on a very loaded machine.
struct Descheduled {
  Descheduled() { osclab::grader::simulateDeschedulingForTests(std::chrono::milliseconds(6)); }
  ~Descheduled() { osclab::grader::simulateDeschedulingForTests(std::chrono::nanoseconds(0)); }
};
}  // namespace

TEST_CASE("load does not change which limit stops a call: slow wall-clock intervals of fast "
          "instructions keep the hook's interval; slow instructions still get a check each",
          "[sandbox][load]") {
  SandboxLimits l = fastLimits();
  l.callInstructions = 2'000'000;
  l.callCpuSeconds = 1;
  l.callWallSeconds = 1e6;  // the simulated descheduling adds 6 ms per hook: keep the hang guard out of it
  l.memoryBytes = 64u << 20;
  SECTION("fast instructions on a loaded machine") {
    Loaded s("return { f = function() local i = 0; for k = 1, 100000 do i = i + k end return i end,\n"
             "         g = function() while true do end end }", l);
    Descheduled load;
    // Every interval is slow by the wall clock, none by the CPU clock: no check per instruction
    // (which would cost a clock read each and make the call many times dearer).
    CHECK(callNumbers(s.state, "f", 0, 0) == 5000050000.0);
    CHECK(lua_gethookcount(s.state.state()) == 100);
    // The endless loop is stopped by the instruction budget, as on an idle machine, not by the
    // CPU-time limit that a check per instruction would run it into.
    auto e = errorOf([&] { callNumbers(s.state, "g", 0, 0); });
    CHECK(std::string(e.what()) == "timeout: the call to 'g' executed more than 2e+06 Lua instructions "
                                   "or their worth of library work (the per-call instruction budget)");
  }
  SECTION("slow instructions, idle or loaded") {
    // Matching a pattern along 1 MiB is about 2 ms of C work in one instruction: ~25 ms per
    // hook interval of 100 instructions. (Each match is charged 1e6 instructions' worth of
    // work: a budget for 60 of them.)
    l.callInstructions = 200'000'000;
    Loaded s("local a = string.rep('a', 1 << 20) .. 'b'\n"
             "return { f = function() local n = 0; for k = 1, 60 do if a:match('^a*b') then n = n + 1 end end return n end }",
             l);
    CHECK(callNumbers(s.state, "f", 0, 0) == 60);
    CHECK(lua_gethookcount(s.state.state()) == 1);
    Descheduled load;
    CHECK(callNumbers(s.state, "f", 0, 0) == 60);
    CHECK(lua_gethookcount(s.state.state()) == 1);
  }
}

namespace {
std::string numberText(double n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.14g", n);
  return buf;
}

// Calls fn() of a solution and returns its string result.
std::string callString(StudentState& s, const std::string& fn) {
  LabState lab;
  s.call(lab.L, fn, 0);
  REQUIRE(lua_type(lab.L, -1) == LUA_TSTRING);
  return lua_tostring(lab.L, -1);
}
}  // namespace

TEST_CASE("tostring, string.format and print show no addresses: objects are numbered per state",
          "[sandbox][determinism]") {
  Loaded s(R"(
    local t, f, co = {}, function() end, coroutine.create(function() end)
    local named = setmetatable({}, { __name = 'Point' })
    local shown = setmetatable({}, { __tostring = function() return 'shown' end })
    return {
      names = function()
        return table.concat({ tostring(t), tostring(f), tostring(co), tostring(t), tostring(print),
                              tostring(named), tostring(shown), tostring(1.5), tostring(nil) }, '|')
      end,
      format = function() return string.format('%s %s %p %p %p %5s', t, {}, t, 1, 'x', true) end,
      printed = function() print(t, f, co) return '' end,
    })");
  // Numbered in the order tostring first meets them; the same object keeps its number.
  CHECK(callString(s.state, "names") ==
        "table: #1|function: #2|thread: #3|table: #1|function: #4|Point: #5|shown|1.5|nil");
  CHECK(callString(s.state, "format") == "table: #1 table: #6 #1 (null) #7  true");
  callString(s.state, "printed");
  CHECK(s.state.takeOutput() == "table\tfunction\tthread\n");
}

TEST_CASE("pairs and next visit keys in an order of the keys alone", "[sandbox][determinism]") {
  // The keys, inserted in a scrambled order; the sandbox's order: numbers ascending, false, true,
  // then strings in byte order.
  const std::vector<std::string> strings = {"zeta", "alpha", "Beta", "gamma", "alphabet", "", "a\x01"};
  const std::vector<double> numbers = {3, -2, 1.5, 100, 2};
  std::string insert = "local t = {}\n";
  for (std::size_t i = 0; i < strings.size(); ++i) {
    insert += "t['" + (strings[i] == "a\x01" ? std::string("a\\1") : strings[i]) + "'] = 1\n";
    if (i < numbers.size()) insert += "t[" + numberText(numbers[i]) + "] = 1\n";
  }
  insert += "t[true] = 1 t[false] = 1\n";
  Loaded s(insert + R"(
    local function show(k) return type(k) == 'string' and ('%q'):format(k) or tostring(k) end
    return {
      viaPairs = function()
        local out = {}
        for k in pairs(t) do out[#out + 1] = show(k) end
        return table.concat(out, ' ')
      end,
      viaNext = function()
        local out, k = {}, next(t)
        while k ~= nil do out[#out + 1] = show(k) k = next(t, k) end
        return table.concat(out, ' ')
      end,
      removing = function()  -- clearing fields while traversing is allowed, as in Lua
        local n = 0
        for k in pairs(t) do t[k] = nil n = n + 1 end
        return tostring(n) .. ' ' .. tostring(next(t))
      end,
    })");
  std::vector<double> sortedNumbers = numbers;
  std::sort(sortedNumbers.begin(), sortedNumbers.end());
  std::vector<std::string> sortedStrings = strings;
  std::sort(sortedStrings.begin(), sortedStrings.end());  // std::string's order is byte order
  std::string expected;
  auto add = [&](const std::string& k) { expected += (expected.empty() ? "" : " ") + k; };
  for (double n : sortedNumbers) add(numberText(n));
  add("false");
  add("true");
  for (const auto& k : sortedStrings) add(k == "a\x01" ? "\"a\\1\"" : "\"" + k + "\"");
  CHECK(callString(s.state, "viaPairs") == expected);
  CHECK(callString(s.state, "viaNext") == expected);
  CHECK(callString(s.state, "removing") == std::to_string(strings.size() + numbers.size() + 2) + " nil");
}

namespace {
/// While it lives, this thread and a busy child process share one processor (CPU 0), so the
/// thread waits for it about half the time, whatever else the machine does.
struct SharedProcessor {
  cpu_set_t before{};
  pid_t hog = -1;
  SharedProcessor() {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(0, &one);
    ::sched_getaffinity(0, sizeof before, &before);
    ::sched_setaffinity(0, sizeof one, &one);  // this thread
    hog = ::fork();
    if (hog == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      for (volatile unsigned long k = 0;; k = k + 1) {
      }
    }
  }
  ~SharedProcessor() {
    if (hog > 0) ::kill(hog, SIGKILL), ::waitpid(hog, nullptr, 0);
    ::sched_setaffinity(0, sizeof before, &before);
  }
};
}  // namespace

TEST_CASE("a thread's waits for a processor are read from the scheduler", "[sandbox][load]") {
  const double before = osclab::grader::secondsWaitingForCpu();
  SharedProcessor shared;
  // 0.3 s of CPU with a busy process on the same processor: the scheduler makes this thread wait
  // for it at least part of that time (CFS shares one CPU between the two).
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(600);
  for (volatile unsigned long k = 0; std::chrono::steady_clock::now() < end; k = k + 1) {
  }
  CHECK(osclab::grader::secondsWaitingForCpu() - before > 0.05);
}

TEST_CASE("the hang guard does not count a call's waits for a processor: a busy machine slows a call, "
          "the CPU-time limit still stops it", "[sandbox][load]") {
  // Sharing one processor with a busy process, the call gets about half of it: it reaches its
  // 0.3 s of CPU time after about 0.6 s, past the 0.45 s hang guard by the wall clock. The time it
  // waited is not the call's, so the CPU-time limit decides, as on an idle machine (before, this
  // was "the machine was overloaded", not graded).
  SandboxLimits l = fastLimits();
  l.callCpuSeconds = 0.3;
  l.callWallSeconds = 0.45;
  l.callInstructions = 1'000'000'000'000;
  l.runInstructions = 1'000'000'000'000;
  l.memoryBytes = 64u << 20;
  Loaded s("return { f = function() local a, b = string.rep('a', 1 << 22) .. 'b', string.rep('a', 1 << 22) .. 'c'\n"
           "  local n = 0; while true do if a < b then n = n + 1 end end end }", l);
  SharedProcessor shared;
  auto e = errorOf([&] { callNumbers(s.state, "f", 0, 0); });
  CHECK(e.kind() == Kind::Timeout);
  CHECK(std::string(e.what()) == "timeout: the call to 'f' used more than 0.3 s of CPU time (the per-call CPU-time limit)");
}
