// The sandbox for student code (see student_state.hpp and docs/sandbox.md).
//
// One fresh lua_State per StudentState, with
//  - an allocator that refuses (never aborts) beyond SandboxLimits::memoryBytes,
//  - a whitelisted standard library (base minus dofile/loadfile/collectgarbage/warn, string
//    minus dump, table, math, utf8, coroutine) with guards on the C functions that could do
//    unbounded work in one call (patterns, string.rep, table.insert/remove/move/concat/sort),
//  - a count hook enforcing instruction budgets per call and per run, which also count the work
//    C functions do inside one instruction (allocated bytes, vector entries, matrix operations,
//    pattern bounds, __index chain steps: charge()), and a timer on the thread's CPU clock for
//    the per-call CPU-time limit, which acts even inside a C call (the wall clock is only a
//    hang guard far above them). An abort (timeout, memory, refused
//    operation, bad result) is sticky: every later hook call raises it again, and
//    pcall/xpcall/coroutine.resume/coroutine.close rethrow it instead of returning it, so student
//    code cannot catch it,
//  - setmetatable refusing __gc, __close and __mode, and installing a sanitised copy of the
//    student's metatable (without them) as the real one, so that adding them later has no effect
//    (finalizers run with hooks off; ephemeron tables make the collector's atomic phase quadratic),
//  - every metatable of the host's types locked,
//  - a host message handler that never calls __tostring,
//  - only finite numbers, vectors, matrices and plain tables of them crossing back to the lab,
//    their copy charged to the call and bounded by the memory limit,
//  - nothing that differs between two runs of the same code: tostring numbers objects instead
//    of showing addresses, and pairs/next visit keys in an order of the keys alone.
//
// The parts, one file each: sandbox_core.hpp (the limits, the per-state record), budgets.cpp
// (allocator, CPU timer, count hook), library_guards.cpp, determinism.cpp, safe_globals.cpp
// (setupSandbox), matrix_guards.cpp, crossing.cpp; this file is the StudentState class.
#include "grader/sandbox/student_state.hpp"

#include "grader/sandbox/sandbox_core.hpp"

namespace osclab::grader {

const char* StudentError::kindName() const {
  switch (kind_) {
    case Kind::Syntax: return "syntax error";
    case Kind::Runtime: return "runtime error";
    case Kind::Timeout: return "timeout";
    case Kind::Memory: return "memory limit";
    case Kind::Forbidden: return "forbidden";
    case Kind::BadResult: return "bad result";
    case Kind::Missing: return "missing";
    case Kind::Overloaded: return "overloaded";
  }
  return "error";
}

using namespace sandbox;

// ---- StudentState ----------------------------------------------------------------------------

struct StudentState::Impl : Sandbox {};

namespace {
// RAII for "the host is working in the state": no memory limit for its own small pushes, and
// the hook ignores it.
struct HostSection {
  Impl* I;
  explicit HostSection(Impl* impl) : I(impl) { I->unlimited = true; }
  ~HostSection() { I->unlimited = false; }
};

std::string popMessage(lua_State* L) {
  std::size_t len = 0;
  const char* s = lua_tolstring(L, -1, &len);  // the handler made it a string (or LUA_ERRMEM's)
  std::string msg = s ? std::string(s, len) : std::string("(no message)");
  lua_pop(L, 1);
  return msg;
}
}  // namespace

StudentState::StudentState(const SandboxLimits& limits) : impl_(std::make_unique<Impl>()) {
  impl_->limits = limits;
  impl_->memoryText = "memory limit: the solution needs more than " +
                      std::to_string(limits.memoryBytes >> 20) + " MiB (the per-run memory limit)";
  impl_->abortText.reserve(1024);
  impl_->L = lua_newstate(sandboxAlloc, static_cast<Sandbox*>(impl_.get()));
  if (!impl_->L) throw std::runtime_error("cannot create the student's Lua state");
  HostSection host(impl_.get());
#ifndef OSCLAB_SANDBOX_NO_MATRICES
  lua::setWorkMeter(meterBindingWork);
#endif
  try {
    startCpuTimer(impl_.get());
  } catch (...) {
    lua_close(impl_->L);
    impl_->L = nullptr;
    throw;
  }
  lua_sethook(impl_->L, countHook, LUA_MASKCOUNT, kHookInterval);
  lua_pushcfunction(impl_->L, setupSandbox);
  if (lua_pcall(impl_->L, 0, 0, 0) != LUA_OK) {
    std::string msg = popMessage(impl_->L);
    lua_close(impl_->L);
    impl_->L = nullptr;
    throw std::runtime_error("cannot set up the student's Lua state: " + msg);
  }
}

StudentState::~StudentState() {
  if (!impl_) return;
  if (impl_->hasCpuTimer) ::timer_delete(impl_->cpuTimer);  // a tick still pending names no state
  if (impl_->L) {
    impl_->unlimited = true;
    lua_close(impl_->L);  // no student finalizer can exist: __gc/__close are refused
  }
}

lua_State* StudentState::state() { return impl_->L; }

namespace {
// Starts a limited call of student code (`function`, or nullptr to load the file): its counters,
// the hang guard and the hook reset.
void beginCall(Impl* I, const std::string* function) {
  I->function = function;
  I->instructions = 0;
  I->abort = Abort::None;
  I->abortText.clear();
  I->memoryHit = false;
  I->slowIntervals = 0;
  I->cpuAtSlowHook = -1;
  I->callTicks = 0;
  I->cpuOver = 0;
  I->callStart = I->lastHook = wallNow();
  I->waitAtCallStart = 0;
  I->waitNoted = false;
  I->deadline = I->callStart + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(I->limits.callWallSeconds));
  // Back to one hook per kHookInterval instructions if a slow call switched it to every
  // instruction. Otherwise the hook is left alone: its count goes on across calls, so calls
  // shorter than one interval still add up in the run's total.
  if (lua_gethookcount(I->L) != kHookInterval) lua_sethook(I->L, countHook, LUA_MASKCOUNT, kHookInterval);
  I->running = true;
  tCalling = I;  // the CPU timer counts from here
}

// Ends it: its instructions count against the run's budget.
void endCall(Impl* I) {
  tCalling = nullptr;
  I->running = false;
  I->function = nullptr;
  I->runInstructionsUsed += I->instructions;
}
}  // namespace

SandboxLimits SandboxLimits::forLab(double callSeconds, double runSeconds, std::size_t memoryBytes) {
  SandboxLimits l;
  l.callInstructions = static_cast<std::int64_t>(callSeconds * 1e8);
  l.runInstructions = static_cast<std::int64_t>(callSeconds * 1e9);
  l.callCpuSeconds = 10 * callSeconds;
  (void)runSeconds;  // the run's CPU time is the worker's limit (RLIMIT_CPU)
  l.callWallSeconds = 4 * l.callCpuSeconds;
  l.memoryBytes = memoryBytes;
  return l;
}

namespace {
// The StudentError for a failed run (status from lua_pcall, message popped by the caller).
StudentError classify(Impl* I, int status, const std::string& message) {
  using K = StudentError::Kind;
  switch (I->abort) {
    case Abort::Timeout:
    case Abort::Instructions: return StudentError(K::Timeout, I->abortText);
    case Abort::Memory: return StudentError(K::Memory, I->abortText);
    case Abort::Forbidden: return StudentError(K::Forbidden, I->abortText);
    case Abort::BadResult: return StudentError(K::BadResult, I->abortText);
    case Abort::Overloaded: return StudentError(K::Overloaded, I->abortText);
    case Abort::None: break;
  }
  if (status == LUA_ERRMEM || I->memoryHit) return StudentError(K::Memory, I->memoryText);
  return StudentError(K::Runtime, studentMessage(message));
}
}  // namespace

void StudentState::load(const std::string& path, const std::string& displayName) {
  using K = StudentError::Kind;
  const std::string shown = escapeName(displayName);
  // A regular file only: a symbolic link (to the reference solution, /dev/zero, ...) or a FIFO
  // (which would block the open) is refused.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ELOOP)
      throw StudentError(K::Forbidden, shown + " is a symbolic link; submit the file itself");
    throw StudentError(K::Missing, "cannot read the solution file '" + shown + "'");
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw StudentError(K::Forbidden, shown + " is " + fileTypeName(st.st_mode) + ", not a regular file");
  }
  if (static_cast<std::size_t>(st.st_size) > kMaxSourceBytes) {
    ::close(fd);
    throw StudentError(K::Forbidden, shown + " is larger than 1 MiB; solutions are source "
                                             "files of a few kilobytes");
  }
  const std::string source = readAll(fd, kMaxSourceBytes);  // the file may grow while being read
  ::close(fd);
  loadSource(source, displayName);
}

void StudentState::loadSource(const std::string& text, const std::string& name) {
  using K = StudentError::Kind;
  Impl* I = impl_.get();
  lua_State* L = I->L;
  const std::string displayName = escapeName(name);
  if (text.size() > kMaxSourceBytes)
    throw StudentError(K::Forbidden, displayName + " is larger than 1 MiB; solutions are source "
                                                   "files of a few kilobytes");
  // A UTF-8 byte order mark (Windows editors write one) is not Lua: skipped, as luaL_loadfile
  // does. CRLF line endings need nothing: Lua's lexer counts "\r\n" as one line.
  const std::string_view source = std::string_view(text).substr(text.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0);
  if (!source.empty() && source[0] == LUA_SIGNATURE[0])
    throw StudentError(K::Forbidden, displayName + " is a precompiled (binary) chunk; submit the "
                                                   "Lua source text");
  I->displayName = displayName;
  lua_settop(L, 0);
  {
    HostSection host(I);
    lua_pushcfunction(L, hostMessageHandler);
  }
  const std::string chunkname = "@" + displayName;
  int status = luaL_loadbufferx(L, source.data(), source.size(), chunkname.c_str(), "t");
  if (status != LUA_OK) {
    std::string msg = popMessage(L);
    lua_settop(L, 0);
    // Errors without a position (the parser's "C stack overflow") still name the file.
    if (msg.rfind(displayName + ":", 0) != 0) msg = displayName + ": " + msg;
    throw StudentError(status == LUA_ERRMEM ? K::Memory : K::Syntax, studentMessage(msg));
  }
  beginCall(I, nullptr);
  status = lua_pcall(L, 0, 1, 1);
  endCall(I);
  HostSection host(I);
  if (status != LUA_OK) {
    std::string msg = popMessage(L);
    lua_settop(L, 0);
    throw classify(I, status, msg);
  }
  if (lua_type(L, -1) != LUA_TTABLE) {
    std::string got = luaL_typename(L, -1);
    lua_settop(L, 0);
    throw StudentError(K::Missing, displayName + " must return a table of its functions (for "
                                                 "example `return { controller = controller }`), "
                                                 "but it returned " + got);
  }
  if (I->solutionRef != LUA_NOREF) luaL_unref(L, LUA_REGISTRYINDEX, I->solutionRef);
  I->solutionRef = luaL_ref(L, LUA_REGISTRYINDEX);
  lua_settop(L, 0);
}

namespace {
// A function, or a table whose metatable has __call (a controller written as a callable object).
// Raw reads only: nothing of the student's runs here.
bool isCallable(lua_State* L, int idx) {
  if (lua_type(L, idx) == LUA_TFUNCTION) return true;
  if (lua_type(L, idx) != LUA_TTABLE || !lua_getmetatable(L, idx)) return false;
  lua_pushliteral(L, "__call");
  const int t = lua_rawget(L, -2);
  lua_pop(L, 2);
  return t == LUA_TFUNCTION;
}
}  // namespace

bool StudentState::has(const std::string& function) const {
  Impl* I = impl_.get();
  if (I->solutionRef == LUA_NOREF) return false;
  HostSection host(I);
  lua_rawgeti(I->L, LUA_REGISTRYINDEX, I->solutionRef);
  lua_pushlstring(I->L, function.data(), function.size());
  lua_rawget(I->L, -2);
  const bool found = isCallable(I->L, -1);
  lua_pop(I->L, 2);
  return found;
}

std::string StudentState::definedAt(const std::string& function) const {
  Impl* I = impl_.get();
  if (I->solutionRef == LUA_NOREF) return "";
  HostSection host(I);
  lua_State* L = I->L;
  lua_rawgeti(L, LUA_REGISTRYINDEX, I->solutionRef);
  lua_pushlstring(L, function.data(), function.size());
  lua_rawget(L, -2);
  std::string where;
  if (lua_type(L, -1) == LUA_TFUNCTION && !lua_iscfunction(L, -1)) {
    lua_Debug ar;
    lua_pushvalue(L, -1);
    if (lua_getinfo(L, ">S", &ar) && ar.linedefined > 0)
      where = I->displayName + ":" + std::to_string(ar.linedefined);
  }
  lua_pop(L, 2);
  return where;
}

std::vector<std::string> StudentState::functions() const {
  Impl* I = impl_.get();
  std::vector<std::string> names;
  if (I->solutionRef == LUA_NOREF) return names;
  HostSection host(I);
  lua_State* L = I->L;
  lua_rawgeti(L, LUA_REGISTRYINDEX, I->solutionRef);
  lua_pushnil(L);
  while (lua_next(L, -2)) {
    if (lua_type(L, -2) == LUA_TSTRING && isCallable(L, -1)) {
      std::size_t len = 0;
      const char* s = lua_tolstring(L, -2, &len);
      names.emplace_back(s, len);
    }
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

// Pushes [1] the host message handler and [2] the solution's `function`, then the arguments,
// copied from the lab's state under a pcall there (copy errors raise in `from`).
void pushCallee(Impl* I, lua_State* from, const std::string& function, int nargs) {
  lua_State* L = I->L;
  HostSection host(I);
  lua_pushcfunction(L, hostMessageHandler);                      // 1
  lua_rawgeti(L, LUA_REGISTRYINDEX, I->solutionRef);
  lua_pushlstring(L, function.data(), function.size());
  lua_rawget(L, -2);
  lua_remove(L, -2);                                              // 2: the function
  if (!lua_checkstack(from, 3)) {
    lua_pop(from, nargs);
    throw std::runtime_error("StudentState::call: the lab's Lua stack is full");
  }
  lua_pushcfunction(from, importArgs);
  lua_insert(from, -(nargs + 1));
  lua_pushlightuserdata(from, L);
  lua_insert(from, -(nargs + 1));
  if (lua_pcall(from, nargs + 1, 0, 0) != LUA_OK) {
    std::string msg = popMessage(from);
    lua_settop(L, 0);
    throw std::invalid_argument("arguments for the solution's '" + function + "' cannot be passed: " + msg);
  }
}

// [1] handler, [2] result. Back to the lab: finite numbers and plain values only. Still inside
// the call: copying the result is the call's work, charged to its budgets (exportResult). Ends
// the call.
void returnResult(Impl* I, lua_State* from, const std::string& function) {
  lua_State* L = I->L;
  const int fromTop = lua_gettop(from);
  lua_pushcfunction(L, exportResult);
  lua_pushlightuserdata(L, from);
  lua_pushvalue(L, 2);
  const int status = lua_pcall(L, 2, 0, 0);
  endCall(I);
  HostSection host(I);
  if (status != LUA_OK) {
    std::string msg = popMessage(L);
    lua_settop(L, 0);
    lua_settop(from, fromTop);
    if (I->abort != Abort::None) throw classify(I, status, msg);
    throw StudentError(StudentError::Kind::BadResult, "bad result from '" + function + "': " + msg);
  }
  lua_settop(L, 0);
}

}  // namespace

void StudentState::call(lua_State* from, const std::string& function, int nargs) {
  Impl* I = impl_.get();
  lua_State* L = I->L;
  if (!has(function)) {
    lua_pop(from, nargs);
    throw StudentError(StudentError::Kind::Missing,
                       (I->displayName.empty() ? std::string("the solution") : I->displayName) +
                           " does not define the function '" + function + "'");
  }
  lua_settop(L, 0);
  pushCallee(I, from, function, nargs);
  const int given = lua_gettop(L) - 2;
  beginCall(I, &function);
  const int status = lua_pcall(L, given, 1, 1);
  if (status != LUA_OK) {
    endCall(I);
    HostSection host(I);
    std::string msg = popMessage(L);
    lua_settop(L, 0);
    throw classify(I, status, msg);
  }
  returnResult(I, from, function);
}

std::string StudentState::takeOutput() {
  std::string out;
  out.swap(impl_->output);
  impl_->outputTruncated = false;
  return out;
}

void stopProcessOnRunawayCalls() { gStopProcessOnRunaway.store(true); }

void simulateDeschedulingForTests(std::chrono::nanoseconds perClockRead) {
  gDeschedulingNs.store(perClockRead.count(), std::memory_order_relaxed);
}

}  // namespace osclab::grader
