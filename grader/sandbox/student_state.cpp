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
#include "grader/sandbox/student_state.hpp"

#include "grader/sandbox/cpu_wait.hpp"

#include "grader/sandbox/untrusted.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cerrno>
#include <csignal>
#include <fcntl.h>
#include <mutex>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>
#include <sstream>
#include <utility>

extern "C" {
#include <lauxlib.h>
#include <lualib.h>
}

#ifndef OSCLAB_SANDBOX_NO_MATRICES
#include "lua_bindings/matrix.hpp"
#include "lua_bindings/osclab_lua.hpp"
#endif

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

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kHookInterval = 100;           // VM instructions between hook calls (see below)
constexpr auto kSlowInterval = std::chrono::milliseconds(5);
// The hang guard does not count a call's waits for a processor (cpu_wait.hpp): their baseline is
// read once a call has run this long (shorter calls never pay for the read), and the guard is
// moved at most guardStretchSeconds allows, so a machine that never runs the call still ends it.
constexpr auto kWaitBaselineAfter = std::chrono::milliseconds(50);
// The per-call CPU-time limit is counted by a timer on the thread's CPU clock: a signal every
// kCpuTickNs of CPU time the thread uses (see onCpuTick).
constexpr long kCpuTickNs = 10'000'000;
// A call still running this long after its CPU-time limit (no Lua instruction, no charged work
// and no allocation in between: a C function looping without end) ends the worker process.
constexpr double kHardStopGraceSeconds = 1;
// Units of work charged to the instruction budgets for what C code does (docs/sandbox.md): one
// unit is about the time of one fast Lua instruction.
constexpr std::size_t kBytesPerUnit = 16;     // bytes allocated (and so copied or filled)
constexpr double kMatrixOpsPerUnit = 4;      // a product's or a decomposition's operations
constexpr double kPatternStepsPerUnit = 4;   // a pattern's worst-case matcher steps (its bound)
constexpr double kUnitsPerChainStep = 4;     // a table visited by an __index/__newindex walk (~40 ns)
constexpr double kMaxPatternSteps = 5e7;     // matcher steps a pattern call may need at worst
constexpr std::size_t kMaxSourceBytes = 1u << 20;  // solution files and load() chunks
constexpr int kMaxCopyDepth = 8;
constexpr int kMaxCopyItems = 100000;

enum class Abort { None, Timeout, Instructions, Memory, Forbidden, BadResult, Overloaded };

// Tests only (simulateDeschedulingForTests): every read of the sandbox's wall clock is this much
// later than the one before, as if the thread were descheduled between any two reads.
std::atomic<std::int64_t> gDeschedulingNs{0}, gSkewNs{0};

// The wall clock of the hang guard and the hook's intervals.
Clock::time_point wallNow() {
  const std::int64_t step = gDeschedulingNs.load(std::memory_order_relaxed);
  if (step == 0) return Clock::now();
  return Clock::now() + std::chrono::nanoseconds(gSkewNs.fetch_add(step, std::memory_order_relaxed) + step);
}

// The CPU time this thread has used, in seconds (a system call: read every kCpuCheckInterval).
double threadCpuSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Everything the sandbox's C functions need, reached from any thread of the state through the
// allocator's user data (lua_getallocf).
struct Sandbox {
  SandboxLimits limits;
  lua_State* L = nullptr;
  int solutionRef = LUA_NOREF;
  std::string displayName;

  // Allocator accounting.
  std::size_t used = 0;
  bool unlimited = false;    // while the host copies trusted arguments in
  bool memoryHit = false;

  // Per-call limits (a "call" is also the load of the file).
  bool running = false;
  const std::string* function = nullptr;  // the function called, or nullptr while loading
  // Executed in this call, plus the work of C functions charged as instructions (charge()).
  std::int64_t instructions = 0;
  // Per-call CPU time, counted by the state's CPU timer (onCpuTick): ticks of kCpuTickNs of the
  // thread's CPU time during this call, and whether they exceed the per-call limit.
  volatile std::sig_atomic_t callTicks = 0;
  volatile std::sig_atomic_t cpuOver = 0;
  int cpuLimitTicks = 0, hardStopTicks = 0;
  int serial = 0;            // tells this state's timer signals from other states'
  timer_t cpuTimer{};
  bool hasCpuTimer = false;
  Clock::time_point callStart{}, deadline{};  // deadline: the hang guard
  // The thread's wait for a processor when the call began, estimated once it has run
  // kWaitBaselineAfter (-1: not yet; see noteWaitBaseline).
  double waitAtCallStart = -1;
  Clock::time_point lastHook{};
  int slowIntervals = 0;     // consecutive hook intervals slower than kSlowInterval
  double cpuAtSlowHook = -1; // the thread's CPU clock at the hook that ended the last slow interval
  std::int64_t runInstructionsUsed = 0;  // by the calls that ended (the run's total)
  Abort abort = Abort::None;
  std::string abortText;     // capacity reserved up front: the allocator may set it
  std::string memoryText;    // the memory-limit message, built once

  lua_Integer objectsNumbered = 0;  // by tostring (objectId)
  std::string output;        // captured print
  bool outputTruncated = false;

  /// Marks the current run as stopped (first reason wins) and returns the message to raise.
  const char* stop(Abort why, const std::string& text) {
    if (abort == Abort::None) {
      abort = why;
      abortText = text;
    }
    return abortText.c_str();
  }
};

using Impl = Sandbox;

Impl* implOf(lua_State* L) {
  void* ud = nullptr;
  lua_getallocf(L, &ud);
  return static_cast<Impl*>(ud);
}

// Raises the run's abort (no C++ object with a destructor may be alive in the caller's frame).
[[noreturn]] void raiseAbort(lua_State* L, Impl* I) {
  lua_pushstring(L, I->abortText.c_str());
  lua_error(L);
  std::abort();  // unreachable: lua_error does not return
}

// Records why the run stops; the caller then raises with raiseAbort in a later statement, so no
// temporary std::string is alive across the longjmp.
void markStop(lua_State* L, Abort why, const std::string& text) { implOf(L)->stop(why, text); }

std::string limitText(Impl* I, const char* limit, const std::string& amount);
std::string secondsText(double s);

// The message of the per-call CPU-time limit; recorded as the call's stop.
void stopForCpuTime(Impl* I) {
  I->stop(Abort::Timeout, limitText(I, "the per-call CPU-time limit",
                                    "used more than " + secondsText(I->limits.callCpuSeconds) +
                                        " of CPU time"));
}

// ---- Allocator: exact accounting, refusal beyond the limit, allocation charged as work -------
// During a call every byte allocated is charged to the instruction budgets (kBytesPerUnit per
// unit): whatever a C function copies or builds (string.rep, table.concat, gsub's result, a
// vector's result, a table's growth) is allocated first. After the per-call CPU-time limit every
// allocation is refused, which unwinds even a C function that loops (and allocates) without
// returning to a Lua instruction.
void* sandboxAlloc(void* ud, void* ptr, std::size_t osize, std::size_t nsize) {
  Impl* I = static_cast<Impl*>(ud);
  const std::size_t old = ptr ? osize : 0;  // for ptr == NULL, osize is a type tag
  if (nsize == 0) {
    std::free(ptr);
    I->used -= old;
    return nullptr;
  }
  if (nsize > old && !I->unlimited) {
    if (I->used - old + nsize > I->limits.memoryBytes) {
      I->memoryHit = true;
      if (I->running) I->stop(Abort::Memory, I->memoryText);  // within capacity: no allocation here
      return nullptr;  // Lua runs an emergency collection, then raises "not enough memory"
    }
    if (I->running) {
      if (I->cpuOver) {
        stopForCpuTime(I);
        return nullptr;
      }
      I->instructions += static_cast<std::int64_t>((nsize - old) / kBytesPerUnit);
    }
  }
  void* p = std::realloc(ptr, nsize);
  if (p) I->used = I->used - old + nsize;
  return p;
}

// lua::chargeWork's meter: the bindings' work (vector entries read, ...) in the student's state
// counts like instructions. Other states (the lab's) have another allocator and are not charged.
void meterBindingWork(lua_State* L, double units) {
  void* ud = nullptr;
  if (lua_getallocf(L, &ud) != sandboxAlloc) return;
  Impl* I = static_cast<Impl*>(ud);
  if (I->running && !I->unlimited) I->instructions += static_cast<std::int64_t>(std::min(units, 1e15));
}

// ---- The per-call CPU timer ------------------------------------------------------------------
// Each state has a POSIX timer on the CPU clock of the thread that made it: every kCpuTickNs of
// that thread's CPU time it signals the thread (SIGEV_THREAD_ID). The handler counts the tick
// for the call running on this thread (tCalling) and, past the per-call limit, sets cpuOver,
// which the hook, the charged C functions and the allocator act on. That bounds a call's CPU
// time whether or not Lua instructions run, without reading the CPU clock (a system call of a
// few microseconds) on a controller's per-sample path. CPU time, not wall time: load does not
// make a call use more of it. A call that goes on kHardStopGraceSeconds beyond the limit
// without reaching any of those checks (a C function looping without allocating) ends the
// process if it is a worker (stopProcessOnRunawayCalls): SIGXCPU, which the grader reports as
// the student's timeout; a process that is not a worker is left alone.
thread_local Impl* tCalling = nullptr;
std::atomic<bool> gStopProcessOnRunaway{false};
std::atomic<int> gNextSerial{1};

int cpuTickSignal() { return SIGRTMIN + 4; }

void onCpuTick(int, siginfo_t* info, void*) {
  Impl* I = tCalling;
  if (!I || info->si_code != SI_TIMER || info->si_value.sival_int != I->serial) return;
  const int ticks = I->callTicks + 1 + std::max(0, info->si_overrun);
  I->callTicks = ticks;
  if (ticks > I->cpuLimitTicks) I->cpuOver = 1;
  if (ticks > I->hardStopTicks && gStopProcessOnRunaway.load(std::memory_order_relaxed)) {
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    ::sigaction(SIGXCPU, &dfl, nullptr);
    ::raise(SIGXCPU);  // async-signal-safe; SIGXCPU is not blocked here
  }
}

void installCpuTickHandler() {
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction sa {};
    sa.sa_sigaction = onCpuTick;
    sa.sa_flags = SA_SIGINFO | SA_RESTART;
    sigemptyset(&sa.sa_mask);
    ::sigaction(cpuTickSignal(), &sa, nullptr);
  });
}

// Starts the state's CPU timer (see above); throws if the system refuses one.
void startCpuTimer(Impl* I) {
  installCpuTickHandler();
  I->serial = gNextSerial.fetch_add(1);
  const double tick = 1e-9 * static_cast<double>(kCpuTickNs);
  I->cpuLimitTicks = static_cast<int>(std::ceil(I->limits.callCpuSeconds / tick));
  I->hardStopTicks = I->cpuLimitTicks + static_cast<int>(std::ceil(kHardStopGraceSeconds / tick));
  sigevent ev{};
  ev.sigev_notify = SIGEV_THREAD_ID;
  ev.sigev_signo = cpuTickSignal();
  ev.sigev_value.sival_int = I->serial;
#ifdef sigev_notify_thread_id
  ev.sigev_notify_thread_id = static_cast<pid_t>(::syscall(SYS_gettid));
#else
  ev._sigev_un._tid = static_cast<pid_t>(::syscall(SYS_gettid));
#endif
  if (::timer_create(CLOCK_THREAD_CPUTIME_ID, &ev, &I->cpuTimer) != 0)
    throw std::runtime_error(std::string("cannot create the sandbox's CPU timer: ") + std::strerror(errno));
  I->hasCpuTimer = true;
  itimerspec period{};
  period.it_interval.tv_nsec = period.it_value.tv_nsec = kCpuTickNs;
  ::timer_settime(I->cpuTimer, 0, &period, nullptr);
}

// ---- Count hook: instruction budgets, CPU-time limits, hang guard -----------------------------
// Every kHookInterval instructions. The budgets (per call, per run) count instructions (and the
// C work charged as instructions) and so do not depend on the machine or its load; the CPU-time
// limit bounds what the count cannot see (the CPU timer's flag, cpuOver); the wall-clock
// deadline is only a hang guard.
// Some instructions are slow (comparing or concatenating strings of megabytes: a few ms each at
// the 64 MiB limit), so a limit can be overshot by at most one interval of them; a thread whose
// intervals keep being that slow (two in a row over kSlowInterval of wall time, the second also
// of CPU time) is switched to a check per instruction. The CPU clock confirms it because on a
// loaded machine a thread descheduled between two hooks sees slow wall-clock intervals of fast
// instructions: switching then made every instruction dearer, and a call just under the
// instruction budget ran into the CPU-time limit instead (the grade's reason depended on load).
// The switch happens at most once per call: lua_sethook walks the whole call stack, so it must
// not be called often.
// Coroutines inherit the hook from the thread that creates them (lua_newthread copies it).
std::string limitText(Impl* I, const char* limit, const std::string& amount) {
  const std::string what = I->function ? "the call to '" + *I->function + "'" : "loading " + I->displayName;
  return "timeout: " + what + " " + amount + " (" + limit + ")";
}

std::string count(std::int64_t n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", static_cast<double>(n));
  return buf;
}

std::string secondsText(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g s", s);
  return buf;
}

void countHook(lua_State* L, lua_Debug*);

// Switches the hook to every instruction after two slow intervals in a row, the second slow in
// CPU time too (see above). The CPU clock is read only at the end of a wall-slow interval.
void watchForSlowInstructions(lua_State* L, Impl* I, Clock::time_point now) {
  if (now - I->lastHook <= kSlowInterval) {
    I->slowIntervals = 0;
    return;
  }
  const double cpu = threadCpuSeconds();
  const bool cpuSlow = I->slowIntervals > 0 && I->cpuAtSlowHook >= 0 &&
                       cpu - I->cpuAtSlowHook > std::chrono::duration<double>(kSlowInterval).count();
  I->cpuAtSlowHook = cpu;
  I->slowIntervals = I->slowIntervals == 0 || cpuSlow ? I->slowIntervals + 1 : 1;
  if (I->slowIntervals >= 2) {
    I->slowIntervals = 0;
    lua_sethook(L, countHook, LUA_MASKCOUNT, 1);
  }
}

// Raises if the call has been stopped or is over a budget or its CPU-time limit.
void checkBudgets(lua_State* L, Impl* I) {
  if (I->abort != Abort::None) raiseAbort(L, I);
  if (I->instructions > I->limits.callInstructions) {
    I->stop(Abort::Instructions,
            limitText(I, "the per-call instruction budget",
                      "executed more than " + count(I->limits.callInstructions) +
                          " Lua instructions or their worth of library work"));
    raiseAbort(L, I);
  }
  if (I->runInstructionsUsed + I->instructions > I->limits.runInstructions) {
    I->stop(Abort::Instructions,
            limitText(I, "the per-run instruction budget: all calls of this run together",
                      "brought the run over " + count(I->limits.runInstructions) +
                          " Lua instructions or their worth of library work"));
    raiseAbort(L, I);
  }
  if (I->cpuOver) {
    stopForCpuTime(I);
    raiseAbort(L, I);
  }
}

// Charges `units` of work done (or about to be done) by a C function to the call's count, and
// raises at once if that brings it over a budget.
void charge(lua_State* L, double units) {
  Impl* I = implOf(L);
  if (!I->running || I->unlimited) return;
  I->instructions += static_cast<std::int64_t>(std::min(std::max(units, 0.0), 1e15));
  checkBudgets(L, I);
}

// The thread's wait for a processor when the call began: its wait now, less the time since then
// that it did not run (the call's CPU ticks say how long it ran, to 10 ms). Read once per call,
// once it has lasted kWaitBaselineAfter, so that short calls never pay for the system call.
void noteWaitBaseline(Impl* I, Clock::time_point now) {
  const double sinceStart = std::chrono::duration<double>(now - I->callStart).count();
  const double ran = static_cast<double>(I->callTicks) * kCpuTickNs * 1e-9;
  I->waitAtCallStart = secondsWaitingForCpu() - std::max(0.0, sinceStart - ran);
}

// The hang guard's deadline has passed: moves it by the time the thread has spent waiting for
// a processor since the call began (cpu_wait.hpp: guardStretchSeconds),
// and says whether that put the deadline ahead again. Read only when a deadline passes.
bool guardMovedByWaiting(Impl* I) {
  if (I->waitAtCallStart < 0) return false;
  const double stretch = guardStretchSeconds(secondsWaitingForCpu() - I->waitAtCallStart, I->limits.callWallSeconds);
  const auto moved = I->callStart + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(I->limits.callWallSeconds + stretch));
  if (moved <= wallNow()) return false;
  I->deadline = moved;
  return true;
}

void countHook(lua_State* L, lua_Debug*) {
  Impl* I = implOf(L);
  if (!I->running) return;
  const int interval = lua_gethookcount(L);
  I->instructions += interval;
  checkBudgets(L, I);
  const auto now = wallNow();
  if (I->waitAtCallStart < 0 && now - I->callStart > kWaitBaselineAfter) noteWaitBaseline(I, now);
  if (now > I->deadline && !guardMovedByWaiting(I)) {
    // The CPU-time limit has not stopped the call (the CPU timer counts every 10 ms of it), and
    // the thread was neither running nor waiting for a processor for callWallSeconds: the
    // machine, not the code, stalled.
    I->stop(Abort::Overloaded, "the machine was overloaded: " + (I->function ? "the call to '" + *I->function + "'" : "loading " + I->displayName) +
                                   " did not finish within " + secondsText(I->limits.callWallSeconds) +
                                   " of wall-clock time (not counting its waits for a processor), though it had not used its " +
                                   secondsText(I->limits.callCpuSeconds) + " of CPU time (the hang guard)");
    raiseAbort(L, I);
  }
  if (interval > 1) watchForSlowInstructions(L, I, now);
  I->lastHook = now;
}

// Called by wrappers after any C function that can return control to student code: an abort
// caught by a student's pcall is raised again.
void rethrowIfStopped(lua_State* L) {
  Impl* I = implOf(L);
  if (I->abort != Abort::None) raiseAbort(L, I);
}

// The guards below call the library's original function (upvalue 1, placed at index 1 with the
// arguments above it). An error it raises would name no position (its caller is the guard, a C
// function), so a string error without an abort gets the student's file and line, as if the
// student had called the original directly.
int callOriginalWithPosition(lua_State* L, int nargs, int nresults) {
  if (lua_pcall(L, nargs, nresults, 0) == LUA_OK) return lua_gettop(L);
  if (implOf(L)->abort == Abort::None && lua_type(L, -1) == LUA_TSTRING) {
    luaL_where(L, 1);
    lua_insert(L, -2);
    lua_concat(L, 2);
  }
  return lua_error(L);
}

// ---- Host message handler: never calls __tostring or __name -----------------------------------
int hostMessageHandler(lua_State* L) {
  Impl* I = implOf(L);
  if (I->abort != Abort::None) {
    lua_pushstring(L, I->abortText.c_str());
    return 1;
  }
  switch (lua_type(L, 1)) {
    case LUA_TSTRING: lua_settop(L, 1); return 1;
    case LUA_TNUMBER: lua_pushstring(L, lua_tostring(L, 1)); return 1;
    default:
      lua_pushfstring(L, "(error object is a %s value)", lua_typename(L, lua_type(L, 1)));
      return 1;
  }
}

// ---- Wrappers that keep aborts uncatchable ----------------------------------------------------
int resultsFromBase(lua_State* L, int /*status*/, lua_KContext base) {
  rethrowIfStopped(L);
  return lua_gettop(L) - static_cast<int>(base);
}

// pcall, coroutine.resume, coroutine.close: call the original (upvalue 1) with all arguments,
// yieldable, then rethrow an abort it may have caught.
int callOriginalThenRethrow(lua_State* L) {
  const int n = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_callk(L, n, LUA_MULTRET, 0, resultsFromBase);
  return resultsFromBase(L, LUA_OK, 0);
}

// The student's xpcall handler runs through this guard: after an abort it is not called at all
// (hooks are off while an error raised by the hook is being handled, so a looping handler would
// otherwise never be stopped).
int guardedMessageHandler(lua_State* L) {
  Impl* I = implOf(L);
  if (I->abort != Abort::None) {
    lua_pushstring(L, I->abortText.c_str());
    return 1;
  }
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, 1);
  return 1;
}

int sandboxXpcall(lua_State* L) {
  luaL_checktype(L, 2, LUA_TFUNCTION);  // as Lua's own xpcall
  lua_pushvalue(L, 2);
  lua_pushcclosure(L, guardedMessageHandler, 1);
  lua_replace(L, 2);
  return callOriginalThenRethrow(L);
}

// ---- setmetatable: no finalizers, no to-be-closed values, no weak tables ----------------------
// Lua reads a metatable's fields when it needs them: __close when a to-be-closed variable is
// closed, __mode at every collection, __gc's presence once at setmetatable. So refusing them at
// setmetatable time is not enough: a student could add them to the metatable afterwards. The
// sandbox's setmetatable therefore installs, as the real metatable, a SANITISED COPY of the
// student's: the events Lua reads (kCopiedEvents) without __gc, __close and __mode, and
// __metatable = the student's table, so getmetatable(t) still returns what the student passed
// and later edits to it are harmless. Student code never sees a copy (getmetatable returns its
// __metatable; metamethods receive the objects, not metatables).
// Each student metatable has one copy (a weak-keyed table in the registry maps it to its copy),
// refreshed from it at every setmetatable with it; so metamethods added to a class after some of
// its objects were made take effect at the next setmetatable with that class. Methods looked up
// through `__index = Class` are always current: __index is the class table itself.
constexpr const char* kCopiedEvents[] = {
    "__index", "__newindex", "__call", "__len", "__eq", "__lt", "__le", "__unm", "__add", "__sub",
    "__mul", "__div", "__mod", "__pow", "__idiv", "__band", "__bor", "__bxor", "__shl", "__shr",
    "__bnot", "__concat", "__tostring", "__name", "__pairs"};
const char kCopiesKey = 0;    // registry[&kCopiesKey]: student metatable -> its copy (weak keys)
const char kOriginalKey = 0;  // copy[&kOriginalKey]: the student metatable it mirrors

// The metatable at idx (a student's table) is refused if it has __gc, __close or __mode, or a
// __call that is not a function: Lua follows a __call that is a callable table inside the
// interpreter, re-inserting the callee every time, so `setmetatable(t, { __call = t })` makes
// `t()` loop for minutes in C with no hook to stop it. Raw reads, like the collector's own.
void refuseFinalizers(lua_State* L, int idx) {
  for (const char* field : {"__gc", "__close", "__mode"}) {
    lua_pushstring(L, field);
    const bool present = lua_rawget(L, idx) != LUA_TNIL;
    lua_pop(L, 1);
    if (present) {
      markStop(L, Abort::Forbidden,
               std::string("forbidden: setmetatable with a '") + field +
                   "' field is refused in the sandbox (finalizers, to-be-closed values and weak "
                   "tables are not allowed)");
      raiseAbort(L, implOf(L));
    }
  }
  lua_pushliteral(L, "__call");
  const int call = lua_rawget(L, idx);
  lua_pop(L, 1);
  if (call != LUA_TNIL && call != LUA_TFUNCTION) {
    markStop(L, Abort::Forbidden,
             "forbidden: setmetatable with a '__call' that is not a function is refused in the "
             "sandbox (a chain of callable tables loops inside the interpreter)");
    raiseAbort(L, implOf(L));
  }
}

// ---- __index and __newindex chains, walked with every step charged ---------------------------
// Lua follows an __index (or __newindex) that is a table inside the interpreter, up to 2000
// tables per access, with no hook in between: one instruction, or one lookup by a C function
// (gsub's replacement table, table.concat), could walk 2000 tables, uncounted. So a sanitised
// copy's __index/__newindex is never the student's table itself but a C closure over it that
// walks the chain as Lua would (raw lookups, the next table's __index), charging
// kUnitsPerChainStep per table visited. Methods of a class (`Class.__index = Class`) are found in one step.
constexpr int kMaxTagLoop = 2000;  // Lua's own limit (MAXTAGLOOP) on a chain's length

int indexThrough(lua_State* L);
int newindexThrough(lua_State* L);

// If the value on top of the stack is one of the walkers, replaces it by the table it stands
// for. Returns the type of what is then on top.
int unwrapWalker(lua_State* L, lua_CFunction walker) {
  if (lua_tocfunction(L, -1) == walker && lua_getupvalue(L, -1, 1)) lua_replace(L, -2);
  return lua_type(L, -1);
}

// Pushes cur[key] (cur at stack index -1 is popped) as Lua's own lookup would find it.
void indexCharged(lua_State* L, int key) {
  for (int step = 0; step < kMaxTagLoop; ++step) {
    charge(L, kUnitsPerChainStep);
    if (lua_type(L, -1) != LUA_TTABLE) {  // a string's or userdata's __index: Lua's, bounded
      lua_pushvalue(L, key);
      lua_gettable(L, -2);
      lua_remove(L, -2);
      return;
    }
    lua_pushvalue(L, key);
    if (lua_rawget(L, -2) != LUA_TNIL || !lua_getmetatable(L, -2)) {
      lua_remove(L, -2);
      return;
    }
    lua_pushliteral(L, "__index");
    lua_rawget(L, -2);  // [cur, nil, mt, tm]
    const int tm = unwrapWalker(L, indexThrough);
    lua_replace(L, -3);
    lua_pop(L, 1);  // [cur, tm]
    if (tm == LUA_TNIL) {
      lua_remove(L, -2);
      return;
    }
    if (tm == LUA_TFUNCTION) {
      lua_insert(L, -2);
      lua_pushvalue(L, key);
      lua_call(L, 2, 1);  // the student's function (counted by the hook) or the host's
      return;
    }
    lua_remove(L, -2);  // cur = tm
  }
  luaL_error(L, "'__index' chain too long; possibly a loop");
}

// Stores cur[key] = value (cur at -1 is popped) as Lua's own assignment would.
void newindexCharged(lua_State* L, int key, int value) {
  for (int step = 0; step < kMaxTagLoop; ++step) {
    charge(L, kUnitsPerChainStep);
    if (lua_type(L, -1) != LUA_TTABLE) {
      lua_pushvalue(L, key);
      lua_pushvalue(L, value);
      lua_settable(L, -3);
      lua_pop(L, 1);
      return;
    }
    lua_pushvalue(L, key);
    const bool present = lua_rawget(L, -2) != LUA_TNIL;
    lua_pop(L, 1);
    int tm = LUA_TNIL;
    if (!present && lua_getmetatable(L, -1)) {
      lua_pushliteral(L, "__newindex");
      lua_rawget(L, -2);
      tm = unwrapWalker(L, newindexThrough);
      lua_remove(L, -2);  // [cur, tm]
      if (tm == LUA_TNIL) lua_pop(L, 1);
    }
    if (tm == LUA_TNIL) {
      lua_pushvalue(L, key);
      lua_pushvalue(L, value);
      lua_rawset(L, -3);
      lua_pop(L, 1);
      return;
    }
    if (tm == LUA_TFUNCTION) {
      lua_insert(L, -2);
      lua_pushvalue(L, key);
      lua_pushvalue(L, value);
      lua_call(L, 3, 0);
      return;
    }
    lua_remove(L, -2);  // cur = tm
  }
  luaL_error(L, "'__newindex' chain too long; possibly a loop");
}

// The sanitised copy's __index(t, key): the lookup continues in the student's __index table
// (upvalue 1).
int indexThrough(lua_State* L) {
  lua_settop(L, 2);
  lua_pushvalue(L, lua_upvalueindex(1));
  indexCharged(L, 2);
  return 1;
}

// The sanitised copy's __newindex(t, key, value): the assignment goes on into the student's
// __newindex table (upvalue 1).
int newindexThrough(lua_State* L) {
  lua_settop(L, 3);
  lua_pushvalue(L, lua_upvalueindex(1));
  newindexCharged(L, 2, 3);
  return 0;
}

// Pushes the sanitised copy of the student metatable at idx, refreshed from it.
void pushSanitisedCopy(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  lua_rawgetp(L, LUA_REGISTRYINDEX, &kCopiesKey);
  const int copies = lua_gettop(L);
  lua_pushvalue(L, idx);
  if (lua_rawget(L, copies) != LUA_TTABLE) {
    lua_pop(L, 1);
    lua_createtable(L, 0, 4);
    lua_pushvalue(L, idx);
    lua_rawsetp(L, -2, &kOriginalKey);
    lua_pushvalue(L, idx);
    lua_pushvalue(L, -2);
    lua_rawset(L, copies);
  }
  const int copy = lua_gettop(L);
  for (const char* event : kCopiedEvents) {
    lua_pushstring(L, event);
    lua_pushvalue(L, -1);
    const int type = lua_rawget(L, idx);
    // A __call changed to a non-function since it was checked is left out (see refuseFinalizers).
    if (type != LUA_TFUNCTION && std::strcmp(event, "__call") == 0) {
      lua_pop(L, 1);
      lua_pushnil(L);
    }
    // A table in __index or __newindex is walked by a charging closure (see indexThrough).
    const bool index = std::strcmp(event, "__index") == 0;
    if (type == LUA_TTABLE && (index || std::strcmp(event, "__newindex") == 0))
      lua_pushcclosure(L, index ? indexThrough : newindexThrough, 1);
    lua_rawset(L, copy);
  }
  lua_pushliteral(L, "__metatable");
  if (lua_rawget(L, idx) == LUA_TNIL) {  // not protected by the student: getmetatable gives mt
    lua_pop(L, 1);
    lua_pushvalue(L, idx);
  }
  lua_setfield(L, copy, "__metatable");
  lua_remove(L, copies);
}

// True if the table at idx has a metatable that Lua's setmetatable would refuse to replace: one
// the student protected with __metatable, or one of the host's (all locked).
bool protectedMetatable(lua_State* L, int idx) {
  if (!lua_getmetatable(L, idx)) return false;
  bool result;
  if (lua_rawgetp(L, -1, &kOriginalKey) != LUA_TNIL) {  // a copy: protected if the student said so
    lua_getfield(L, -2, "__metatable");
    result = !lua_rawequal(L, -1, -2);
    lua_pop(L, 1);
  } else {
    lua_pushliteral(L, "__metatable");
    result = lua_rawget(L, -3) != LUA_TNIL;
    lua_pop(L, 1);
  }
  lua_pop(L, 2);
  return result;
}

int sandboxSetmetatable(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);
  const int t = lua_type(L, 2);
  luaL_argexpected(L, t == LUA_TNIL || t == LUA_TTABLE, 2, "nil or table");
  if (protectedMetatable(L, 1)) return luaL_error(L, "cannot change a protected metatable");
  lua_settop(L, 2);
  if (t == LUA_TTABLE) {
    refuseFinalizers(L, 2);
    pushSanitisedCopy(L, 2);
    lua_replace(L, 2);
  }
  lua_setmetatable(L, 1);
  return 1;
}

// ---- print: captured, bounded, escaped ---------------------------------------------------------
// (escapeText, the one escaper for student text: grader/sandbox/untrusted.hpp)
// A student's error message as shown: escaped, and at most kMaxMessageBytes.
constexpr std::size_t kMaxMessageBytes = 4000;
std::string studentMessage(const std::string& msg) {
  std::string out = escapeText(std::string_view(msg).substr(0, kMaxMessageBytes));
  if (msg.size() > kMaxMessageBytes) out += "... (message truncated)";
  return out;
}

void appendEscaped(Impl* I, const char* s, std::size_t n) {
  if (I->outputTruncated) return;
  const std::size_t room = I->limits.printBytes - std::min(I->output.size(), I->limits.printBytes);
  const std::string text = escapeText(std::string_view(s, std::min(n, room)));
  I->output.append(text, 0, std::min(text.size(), room));
  if (n > room || text.size() > room) {
    I->output += "\n[output truncated]\n";
    I->outputTruncated = true;
  }
}

// print(...) like Lua's, into the captured output. Vectors and matrices print as tostring shows
// them (vec{ 1, 2 }, bounded by the API's own formatting); other values than strings, numbers,
// booleans and nil print as their type name (no __tostring or __name of the student's is called).
int sandboxPrint(lua_State* L) {
  Impl* I = implOf(L);
  const int n = lua_gettop(L);
  for (int i = 1; i <= n; ++i) {
    if (i > 1) appendEscaped(I, "\t", 1);
    std::size_t len = 0;
    const char* s = nullptr;
    switch (lua_type(L, i)) {
      case LUA_TSTRING: s = lua_tolstring(L, i, &len); break;
      case LUA_TNUMBER:
        lua_pushvalue(L, i);
        s = lua_tolstring(L, -1, &len);  // converts the copy, not the argument
        break;
      case LUA_TBOOLEAN: s = lua_toboolean(L, i) ? "true" : "false"; len = std::strlen(s); break;
      case LUA_TUSERDATA:
        if (lua::testVector(L, i) || lua::testMatrix(L, i)) {
          s = luaL_tolstring(L, i, &len);  // the API's __tostring (host metatables are locked)
          break;
        }
        [[fallthrough]];
      default: s = lua_typename(L, lua_type(L, i)); len = std::strlen(s); break;
    }
    appendEscaped(I, s, len);
    lua_settop(L, n);  // the converted copy, if any
  }
  appendEscaped(I, "\n", 1);
  return 0;
}

// ---- load: text only, bounded size ----------------------------------------------------------
int sandboxLoad(lua_State* L) {
  if (lua_type(L, 1) != LUA_TSTRING) {
    markStop(L, Abort::Forbidden,
             "forbidden: load accepts only source text (a string) in the sandbox");
    raiseAbort(L, implOf(L));
  }
  std::size_t len = 0;
  const char* s = lua_tolstring(L, 1, &len);
  if (len > 0 && s[0] == LUA_SIGNATURE[0]) {
    markStop(L, Abort::Forbidden, "forbidden: precompiled (binary) chunks are refused; only "
                                  "source text can be loaded");
    raiseAbort(L, implOf(L));
  }
  if (len > kMaxSourceBytes) {
    markStop(L, Abort::Forbidden, "forbidden: load of a chunk larger than 1 MiB");
    raiseAbort(L, implOf(L));
  }
  const char* chunkname = luaL_optstring(L, 2, "=(load)");
  const bool hasEnv = !lua_isnone(L, 4);
  if (luaL_loadbufferx(L, s, len, chunkname, "t") != LUA_OK) {
    rethrowIfStopped(L);  // e.g. the memory limit reached while parsing
    lua_pushnil(L);
    lua_insert(L, -2);
    return 2;  // nil, message: like load
  }
  if (hasEnv) {
    lua_pushvalue(L, 4);
    if (!lua_setupvalue(L, -2, 1)) lua_pop(L, 1);
  }
  return 1;
}

// ---- Patterns: refuse what can backtrack beyond kMaxPatternSteps ------------------------------
// Lua's matcher backtracks: for each start position (1 if anchored by '^', else n+1), every
// single-character item quantified by '*', '+' or '-' can take n+1 lengths, '?' two, and each
// '%b' or back-reference '%1'..'%9' scans up to n characters; each combination costs at most the
// pattern's length m. So worst-case steps <= starts * (n+1)^(q+r) * 2^o * m. One refinement
// keeps common patterns usable: a quantified item that ends the pattern (only ')' after it)
// never backtracks (once reached, the match succeeds), so it adds at most n+1 steps in all
// instead of a factor. A plain find (or a pattern without specials) is memchr + memcmp:
// (n+1) * m. Calls whose bound exceeds kMaxPatternSteps (5e7, ~0.1 s) are refused. Examples:
// '%s+' or '(%w+)' over any string passes (2(n+1) * m); '(%w+)=(%w+)' passes up to ~2 kB
// (n^2 * 11); '.-.-.-.-b' over 1e6 bytes is refused (1e30).
std::size_t skipSet(const char* p, std::size_t plen, std::size_t i) {
  std::size_t j = i + 1;
  if (j < plen && p[j] == '^') ++j;
  do {  // the first character of a set is literal, even ']'
    if (j >= plen) return plen;
    j += (p[j] == '%') ? 2 : 1;
  } while (j < plen && p[j] != ']');
  return j + 1;
}

double patternWorstCaseSteps(const char* p, std::size_t plen, std::size_t n, bool plain,
                             bool canAnchor) {
  const double N = static_cast<double>(n) + 1;
  const double m = static_cast<double>(std::max<std::size_t>(plen, 1));
  if (plain) return N * m;
  const bool anchored = canAnchor && plen > 0 && p[0] == '^';
  int q = 0, o = 0, r = 0;
  int lastQuantifier = 0;       // 'q' or 'o' if the last item seen was quantified, else 0
  std::size_t lastItemEnd = 0;  // where the last item (with its quantifier) ends
  std::size_t i = anchored ? 1 : 0;
  while (i < plen) {
    const char c = p[i];
    std::size_t end;
    if (c == '(' || c == ')') { ++i; continue; }
    if (c == '%') {
      if (i + 1 >= plen) break;  // malformed: the matcher itself raises
      const char d = p[i + 1];
      if (d == 'b') { ++r; i += 4; lastQuantifier = 0; continue; }
      if (d == 'f') {
        i += 2;
        if (i < plen && p[i] == '[') i = skipSet(p, plen, i);
        lastQuantifier = 0;
        continue;
      }
      if (d >= '0' && d <= '9') { ++r; i += 2; lastQuantifier = 0; continue; }
      end = i + 2;
    } else if (c == '[') {
      end = skipSet(p, plen, i);
    } else {
      end = i + 1;
    }
    lastQuantifier = 0;
    if (end < plen) {
      const char k = p[end];
      if (k == '*' || k == '+' || k == '-') { ++q; ++end; lastQuantifier = 'q'; }
      else if (k == '?') { ++o; ++end; lastQuantifier = 'o'; }
    }
    i = lastItemEnd = end;
  }
  double trailing = 0;
  if (lastQuantifier != 0 &&
      std::all_of(p + std::min(lastItemEnd, plen), p + plen, [](char c) { return c == ')'; })) {
    (lastQuantifier == 'q' ? q : o) -= 1;
    trailing = N;
  }
  return (anchored ? 1.0 : N) * std::pow(N, q + r) * std::pow(2.0, o) * m + trailing;
}

enum PatternFn { kFind = 0, kMatch = 1, kGmatch = 2, kGsub = 3 };
const char* const kPatternFnNames[] = {"string.find", "string.match", "string.gmatch",
                                       "string.gsub"};

void markPatternRefused(lua_State* L, int fn, const char* p, std::size_t plen, std::size_t n,
                        double steps) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.2g steps (limit %.2g)", steps, kMaxPatternSteps);
  const std::string shown = escapeText(std::string_view(p, std::min<std::size_t>(plen, 40)));
  markStop(L, Abort::Forbidden,
           std::string("forbidden: ") + kPatternFnNames[fn] + " with pattern '" + shown +
               (plen > 40 ? "...'" : "'") + " over a " + std::to_string(n) +
               "-byte string could backtrack up to " + buf +
               "; the sandbox refuses patterns that can backtrack without bound");
}

// gsub's replacement table, looked up as a function would be called: the first capture (or the
// whole match) is the key, and the lookup follows __index with every step charged (Lua's own
// table lookup inside gsub would walk a chain of 2000 tables per match, uncounted).
int gsubTableLookup(lua_State* L) {
  lua_settop(L, 1);
  lua_pushvalue(L, lua_upvalueindex(1));
  indexCharged(L, 1);
  return 1;
}

int sandboxPattern(lua_State* L) {
  const int fn = static_cast<int>(lua_tointeger(L, lua_upvalueindex(2)));
  std::size_t n = 0, plen = 0;
  luaL_checklstring(L, 1, &n);
  const char* p = luaL_checklstring(L, 2, &plen);
  const bool plain = fn == kFind && lua_toboolean(L, 4);
  const double steps = patternWorstCaseSteps(p, plen, n, plain, fn != kGmatch);
  if (steps > kMaxPatternSteps) {
    markPatternRefused(L, fn, p, plen, n, steps);
    raiseAbort(L, implOf(L));
  }
  charge(L, steps / kPatternStepsPerUnit);  // the bound, not the steps taken: what it may cost
  if (fn == kGsub && lua_type(L, 3) == LUA_TTABLE) {
    lua_pushvalue(L, 3);
    lua_pushcclosure(L, gsubTableLookup, 1);
    lua_replace(L, 3);
  }
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  callOriginalWithPosition(L, nargs, LUA_MULTRET);  // gsub's replacement function: hooked Lua
  rethrowIfStopped(L);
  return lua_gettop(L);
}

// string.rep: Lua's own loop runs n times even when it copies nothing (rep of "").
int sandboxRep(lua_State* L) {
  std::size_t l = 0, lsep = 0;
  luaL_checklstring(L, 1, &l);
  const lua_Integer n = luaL_checkinteger(L, 2);
  luaL_optlstring(L, 3, "", &lsep);
  if (n <= 0 || l + lsep == 0) {
    lua_pushliteral(L, "");
    return 1;
  }
  const double total = static_cast<double>(l) * static_cast<double>(n) +
                        static_cast<double>(lsep) * static_cast<double>(n - 1);
  Impl* I = implOf(L);
  if (total > static_cast<double>(I->limits.memoryBytes)) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.3g", total);
    markStop(L, Abort::Memory, std::string("memory limit: string.rep would build a string of ") +
                                   buf + " bytes; the limit is " +
                                   std::to_string(I->limits.memoryBytes >> 20) + " MiB");
    raiseAbort(L, I);
  }
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  callOriginalWithPosition(L, nargs, 1);
  return 1;
}

// ---- table library: no lying lengths, no ranges beyond what memory could hold ------------------
enum TableFn { kInsert = 0, kRemove, kMove, kConcat, kSort, kUnpack };
const char* const kTableFnNames[] = {"table.insert", "table.remove", "table.move",
                                     "table.concat", "table.sort",   "table.unpack"};

// These functions loop in C over a length (#t, or a range) and read and write every entry with
// lua_geti/lua_seti, which call __index/__newindex for absent keys. The loop is bounded only if
//  - the length cannot lie: no __len (without it #t is the raw border, at most the table's size,
//    which the memory limit bounds), and
//  - each access is bounded or counted: __index and __newindex are absent, Lua functions (their
//    instructions are counted, the hook runs inside them), or tables that obey the same rule, at
//    most kMaxIndexChain deep. A C function there (e.g. __index = table.unpack) would run a
//    second unbounded C loop per access with no hook in between; a long chain of tables costs up
//    to 2000 lookups per access, again without a hook.
// Objects of a class (`setmetatable(obj, Class)` with Class.__index = Class) pass.
constexpr int kMaxIndexChain = 8;

enum class TableAccess { Bounded, LyingLength, UncountedAccess };

TableAccess tableAccess(lua_State* L, int idx, int depth = 0) {
  if (!lua_getmetatable(L, idx)) return TableAccess::Bounded;
  const int mt = lua_gettop(L);
  TableAccess result = TableAccess::Bounded;
  lua_pushliteral(L, "__len");
  if (depth == 0 && lua_rawget(L, mt) != LUA_TNIL) result = TableAccess::LyingLength;
  lua_settop(L, mt);
  for (const char* field : {"__index", "__newindex"}) {
    if (result != TableAccess::Bounded) break;
    lua_pushstring(L, field);
    lua_rawget(L, mt);
    switch (unwrapWalker(L, field[2] == 'i' ? indexThrough : newindexThrough)) {
      case LUA_TNIL: break;
      case LUA_TFUNCTION:
        if (lua_iscfunction(L, -1)) result = TableAccess::UncountedAccess;
        break;
      case LUA_TTABLE:
        result = depth + 1 >= kMaxIndexChain || !lua_checkstack(L, 4)
                     ? TableAccess::UncountedAccess
                     : tableAccess(L, -1, depth + 1) == TableAccess::Bounded ? TableAccess::Bounded
                                                                             : TableAccess::UncountedAccess;
        break;
      default: result = TableAccess::UncountedAccess;  // a value Lua would call: __call, C code
    }
    lua_settop(L, mt);
  }
  lua_settop(L, mt - 1);
  return result;
}

int sandboxTable(lua_State* L) {
  const int fn = static_cast<int>(lua_tointeger(L, lua_upvalueindex(2)));
  Impl* I = implOf(L);
  const double maxRange = static_cast<double>(I->limits.memoryBytes / 16);  // one TValue each
  luaL_checktype(L, 1, LUA_TTABLE);
  TableAccess access = tableAccess(L, 1);
  if (access == TableAccess::Bounded && fn == kMove && lua_type(L, 5) == LUA_TTABLE)
    access = tableAccess(L, 5);
  if (access != TableAccess::Bounded) {
    markStop(L, Abort::Forbidden,
             std::string("forbidden: ") + kTableFnNames[fn] +
                 (access == TableAccess::LyingLength
                      ? " on a table with a __len metamethod (its length could lie and make one "
                        "call run without bound)"
                      : " on a table whose __index or __newindex is a C function or a chain of "
                        "more than 8 tables (each access could run without bound)"));
    raiseAbort(L, I);
  }
  double range = 0;
  if (fn == kMove) {
    const lua_Integer f = luaL_checkinteger(L, 2), e = luaL_checkinteger(L, 3);
    range = static_cast<double>(e) - static_cast<double>(f) + 1;
  } else if (fn == kConcat || fn == kUnpack) {
    const int first = fn == kConcat ? 3 : 2;
    const lua_Integer i = luaL_optinteger(L, first, 1);
    const lua_Integer j = luaL_optinteger(L, first + 1, static_cast<lua_Integer>(lua_rawlen(L, 1)));
    range = static_cast<double>(j) - static_cast<double>(i) + 1;
  }
  if (range > maxRange) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.3g", range);
    markStop(L, Abort::Forbidden, std::string("forbidden: ") + kTableFnNames[fn] + " over " + buf +
                                      " entries, more than the memory limit could hold");
    raiseAbort(L, I);
  }
  // The work: one unit per entry moved, read or written (insert and remove shift up to #t
  // entries, sort compares about n log2 n pairs); lookups through __index tables are charged
  // again by the walkers.
  if (fn == kInsert || fn == kRemove || fn == kSort) {
    const double len = static_cast<double>(lua_rawlen(L, 1));
    range = fn == kSort && len > 1 ? len * std::ceil(std::log2(len)) : len;
  }
  charge(L, range);
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  callOriginalWithPosition(L, nargs, LUA_MULTRET);  // sort's comparator is Lua code: hooked
  rethrowIfStopped(L);
  return lua_gettop(L);
}

// ---- Determinism: no addresses, and an iteration order of the keys alone ----------------------
// Lua shows addresses (tostring({}) is "table: 0x55d1c3a0"), and they differ from one grading
// to the next (ASLR, the heap's history), so a solution could branch on them. The sandbox's
// tostring names objects by a per-state counter instead ("table: #12", numbered in the order
// tostring first meets them), and string.format's %s and %p go through it.
const char kObjectIdsKey = 0;  // registry[&kObjectIdsKey]: object -> its number (weak keys)

// Pushes the number of the object at idx, giving it the next one if it has none.
lua_Integer objectId(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  lua_rawgetp(L, LUA_REGISTRYINDEX, &kObjectIdsKey);
  lua_pushvalue(L, idx);
  lua_Integer id = 0;
  if (lua_rawget(L, -2) == LUA_TNUMBER) {
    id = lua_tointeger(L, -1);
  } else {
    id = ++implOf(L)->objectsNumbered;
    lua_pushvalue(L, idx);
    lua_pushinteger(L, id);
    lua_rawset(L, -4);
  }
  lua_pop(L, 2);
  return id;
}

// Converts the value at idx as tostring does, with a number for an address; pushes the string.
const char* toStringNoAddress(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  const int type = lua_type(L, idx);
  if (type == LUA_TNIL || type == LUA_TBOOLEAN || type == LUA_TNUMBER || type == LUA_TSTRING ||
      luaL_getmetafield(L, idx, "__tostring") != LUA_TNIL) {
    if (type != LUA_TNIL && type != LUA_TBOOLEAN && type != LUA_TNUMBER && type != LUA_TSTRING)
      lua_pop(L, 1);  // the __tostring luaL_getmetafield pushed
    return luaL_tolstring(L, idx, nullptr);  // no address in any of these
  }
  const lua_Integer id = objectId(L, idx);
  const int name = luaL_getmetafield(L, idx, "__name");
  if (name == LUA_TSTRING) {
    lua_pushfstring(L, "%s: #%I", lua_tostring(L, -1), static_cast<LUAI_UACINT>(id));
    lua_remove(L, -2);
  } else {
    if (name != LUA_TNIL) lua_pop(L, 1);
    lua_pushfstring(L, "%s: #%I", luaL_typename(L, idx), static_cast<LUAI_UACINT>(id));
  }
  return lua_tostring(L, -1);
}

int sandboxTostring(lua_State* L) {
  luaL_checkany(L, 1);
  lua_settop(L, 1);
  toStringNoAddress(L, 1);
  return 1;
}

// string.format: a %s of a value that is not a string or number is converted by the sandbox's
// tostring first, and %p (Lua 5.4's pointer) shows the value's number ("#12", or "(null)" for
// values that are not objects, as Lua prints).
int sandboxFormat(lua_State* L) {
  std::size_t flen = 0;
  const char* f = luaL_checklstring(L, 1, &flen);
  const int nargs = lua_gettop(L);
  bool pointers = false;
  int arg = 1;
  for (std::size_t i = 0; i < flen; ++i) {
    if (f[i] != '%') continue;
    if (++i < flen && f[i] == '%') continue;
    while (i < flen && std::strchr("-+ #0123456789.", f[i])) ++i;  // flags, width, precision
    if (i >= flen || ++arg > nargs) break;                         // the original raises
    const int type = lua_type(L, arg);
    if (f[i] == 'p') {
      pointers = true;
      if (type == LUA_TNIL || type == LUA_TBOOLEAN || type == LUA_TNUMBER) lua_pushliteral(L, "(null)");
      else lua_pushfstring(L, "#%I", static_cast<LUAI_UACINT>(objectId(L, arg)));
      lua_replace(L, arg);
    } else if (f[i] == 's' && type != LUA_TSTRING && type != LUA_TNUMBER) {
      toStringNoAddress(L, arg);
      lua_replace(L, arg);
    }
  }
  if (pointers) {  // %p becomes %s over the strings put in the arguments' places
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    for (std::size_t i = 0; i < flen; ++i) {
      luaL_addchar(&b, f[i]);
      if (f[i] != '%' || i + 1 >= flen) continue;
      luaL_addchar(&b, f[++i]);
      if (f[i] == '%') continue;
      while (i + 1 < flen && std::strchr("-+ #0123456789.", f[i])) luaL_addchar(&b, f[++i]);
      if (f[i] == 'p') {
        luaL_buffsub(&b, 1);
        luaL_addchar(&b, 's');
      }
    }
    luaL_pushresult(&b);
    lua_replace(L, 1);
  }
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  return callOriginalWithPosition(L, nargs, 1);
}

// Lua's next visits a table's hash part in slot order, and a key's slot depends on its hash: for
// strings on a seed Lua makes per state from the time and addresses (luai_makeseed; Debian's
// liblua5.4 offers no way to set it), for tables, functions and userdata on their address. So
// pairs over string keys could run in another order at the next grading. The sandbox's next and
// pairs visit the keys in an order of the keys alone: numbers ascending, then false and true,
// then strings in byte order, then every other key (tables, functions, userdata, coroutines) in
// Lua's own order, which can still differ between runs (docs/sandbox.md).
struct KeyRank {
  int rank;             // 0 number, 1 boolean, 2 string, 3 other
  bool isInteger;
  lua_Integer integer;
  double number;        // also false = 0, true = 1
  const char* bytes;    // a string key's bytes (the key table keeps it alive while sorting)
  std::size_t length;
  lua_Integer raw;      // its place in Lua's own order: the tie-break among "other" keys
};

bool keyBefore(const KeyRank& a, const KeyRank& b) {
  if (a.rank != b.rank) return a.rank < b.rank;
  switch (a.rank) {
    case 0:
      if (a.isInteger && b.isInteger) return a.integer < b.integer;
      if (a.number != b.number) return a.number < b.number;
      if (a.isInteger != b.isInteger) return a.isInteger;  // 2 before 2.0 never happens: one key
      return a.integer < b.integer;
    case 1: return a.number < b.number;
    case 2: {
      const int c = std::memcmp(a.bytes, b.bytes, std::min(a.length, b.length));
      return c != 0 ? c < 0 : a.length < b.length;
    }
    default: return a.raw < b.raw;
  }
}

KeyRank rankOf(lua_State* L, int idx, lua_Integer raw) {
  KeyRank k{3, false, 0, 0, nullptr, 0, raw};
  switch (lua_type(L, idx)) {
    case LUA_TNUMBER:
      k.rank = 0;
      k.isInteger = lua_isinteger(L, idx);
      if (k.isInteger) k.integer = lua_tointeger(L, idx);
      k.number = lua_tonumber(L, idx);
      break;
    case LUA_TBOOLEAN:
      k.rank = 1;
      k.number = lua_toboolean(L, idx);
      break;
    case LUA_TSTRING:
      k.rank = 2;
      k.bytes = lua_tolstring(L, idx, &k.length);
      break;
    default: break;
  }
  return k;
}

// Pushes a sequence of the keys of the table at idx in the sandbox's order; charges the sort.
void pushOrderedKeys(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  lua_newtable(L);  // the keys in Lua's own order
  const int raw = lua_gettop(L);
  lua_Integer n = 0;
  lua_pushnil(L);
  while (lua_next(L, idx)) {
    lua_pop(L, 1);
    lua_pushvalue(L, -1);
    lua_rawseti(L, raw, ++n);
  }
  charge(L, static_cast<double>(n) * (1 + std::log2(static_cast<double>(n) + 1)));
  // Ranks in Lua-owned memory (a userdata): nothing to free if an allocation below fails.
  auto* ranks = static_cast<KeyRank*>(lua_newuserdatauv(L, sizeof(KeyRank) * static_cast<std::size_t>(n), 0));
  for (lua_Integer i = 1; i <= n; ++i) {
    lua_rawgeti(L, raw, i);
    ranks[i - 1] = rankOf(L, -1, i);  // a string's bytes stay valid: the raw table holds it
    lua_pop(L, 1);
  }
  std::sort(ranks, ranks + n, keyBefore);
  lua_createtable(L, static_cast<int>(std::min<lua_Integer>(n, 1 << 30)), 0);
  for (lua_Integer i = 1; i <= n; ++i) {
    lua_rawgeti(L, raw, ranks[i - 1].raw);
    lua_rawseti(L, -2, i);
  }
  lua_replace(L, raw);
  lua_settop(L, raw);
}

// From place *pos of the ordered keys at `order`, pushes the next key of table t that is still
// present and its value (returns 2), or nil (returns 1); *pos is left on the key returned.
int pushNextOrdered(lua_State* L, int t, int order, lua_Integer* pos) {
  const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, order));
  while (*pos < n) {
    lua_rawgeti(L, order, ++*pos);
    lua_pushvalue(L, -1);
    if (lua_rawget(L, t) != LUA_TNIL) return 2;
    lua_pop(L, 2);
  }
  lua_pushnil(L);
  return 1;
}

// The iterator pairs returns: upvalue 1 the ordered keys, upvalue 2 the place reached.
int pairsStep(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);
  lua_Integer pos = lua_tointeger(L, lua_upvalueindex(2));
  const int results = pushNextOrdered(L, 1, lua_upvalueindex(1), &pos);
  lua_pushinteger(L, pos);
  lua_replace(L, lua_upvalueindex(2));
  return results;
}

int pairsContinuation(lua_State*, int, lua_KContext) { return 3; }

int sandboxPairs(lua_State* L) {
  luaL_checkany(L, 1);
  if (luaL_getmetafield(L, 1, "__pairs") != LUA_TNIL) {  // as Lua's own pairs
    lua_pushvalue(L, 1);
    lua_callk(L, 1, 3, 0, pairsContinuation);
    return 3;
  }
  luaL_checktype(L, 1, LUA_TTABLE);
  lua_settop(L, 1);
  pushOrderedKeys(L, 1);
  lua_pushinteger(L, 0);
  lua_pushcclosure(L, pairsStep, 2);
  lua_pushvalue(L, 1);
  lua_pushnil(L);
  return 3;
}

// next(t, k): the key after k in the sandbox's order. The ordered keys of the last table
// traversed are kept (registry[&kNextKey] = { t, keys, place }), so `for k, v in next, t`
// costs what pairs does; another table, or a key that is not the last one returned, orders the
// keys again.
const char kNextKey = 0;

int sandboxNext(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);
  lua_settop(L, 2);
  lua_rawgetp(L, LUA_REGISTRYINDEX, &kNextKey);  // 3
  lua_rawgeti(L, 3, 1);                          // 4: the table last traversed
  lua_rawgeti(L, 3, 2);                          // 5: its ordered keys
  lua_rawgeti(L, 3, 3);
  lua_Integer pos = lua_tointeger(L, -1);
  lua_pop(L, 1);
  bool continued = false;
  if (!lua_isnil(L, 2) && lua_rawequal(L, 4, 1)) {
    lua_rawgeti(L, 5, pos);
    continued = lua_rawequal(L, -1, 2);
    lua_pop(L, 1);
  }
  if (!continued) {
    lua_settop(L, 3);
    pushOrderedKeys(L, 1);  // 4
    lua_pushvalue(L, 1);
    lua_rawseti(L, 3, 1);
    lua_pushvalue(L, 4);
    lua_rawseti(L, 3, 2);
    lua_pushvalue(L, 4);    // 5, as above
    pos = 0;
    if (!lua_isnil(L, 2)) {
      const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, 5));
      while (pos < n && (lua_rawgeti(L, 5, ++pos), !lua_rawequal(L, -1, 2))) lua_pop(L, 1);
      if (!lua_rawequal(L, -1, 2)) return luaL_error(L, "invalid key to 'next'");
      lua_pop(L, 1);
    }
  }
  const int results = pushNextOrdered(L, 1, 5, &pos);
  lua_pushinteger(L, pos);
  lua_rawseti(L, 3, 3);
  return results;
}

// Library functions that scan their string arguments or push many results without allocating
// (tonumber, utf8.len/offset/codepoint/char, string.byte/char/unpack): charged one unit per
// kBytesPerUnit bytes of their string arguments, before, and one per result, after.
int sandboxScanning(lua_State* L) {
  const int nargs = lua_gettop(L);
  double bytes = 0;
  for (int i = 1; i <= nargs; ++i)
    if (lua_type(L, i) == LUA_TSTRING) bytes += static_cast<double>(lua_rawlen(L, i));
  charge(L, bytes / kBytesPerUnit);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  const int results = callOriginalWithPosition(L, nargs, LUA_MULTRET);
  charge(L, results);
  return results;
}

// math.randomseed() without a seed would seed from the clock: grading must be deterministic.
int sandboxRandomseed(lua_State* L) {
  if (lua_gettop(L) == 0) lua_pushinteger(L, 0);
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, nargs, LUA_MULTRET);
  return lua_gettop(L);
}

// ---- Absent libraries: touching them stops the run with a message that says why -------------
constexpr const char* kAbsentGlobals[] = {"os",      "io",       "debug",          "package",
                                          "require", "dofile",   "loadfile",       "collectgarbage",
                                          "loadstring", "warn",  "module",         "setfenv",
                                          "getfenv", "newproxy", "jit",            "ffi"};

void markAbsent(lua_State* L, const std::string& what) {
  markStop(L, Abort::Forbidden,
           "forbidden: '" + what + "' is not available in the sandbox (student code gets no io, "
           "os, debug, package, require, dofile, loadfile, collectgarbage or string.dump)");
}

// __index of the globals table: nil for unknown names, a stop for the removed libraries.
int absentGlobal(lua_State* L) {
  if (lua_type(L, 2) == LUA_TSTRING) {
    const char* k = lua_tostring(L, 2);
    for (const char* name : kAbsentGlobals)
      if (std::strcmp(k, name) == 0) {
        markAbsent(L, name);
        raiseAbort(L, implOf(L));
      }
    // Strict globals: a misspelt name is an error at the student's line, not a silent nil.
    luaL_where(L, 1);  // level 1: the student function that read the global
    lua_pushfstring(L, "undefined global '%s'", k);
    lua_concat(L, 2);
    return lua_error(L);
  }
  return 0;
}

// __index of the string library table (and so of every string value): string.dump is absent.
int absentStringField(lua_State* L) {
  if (lua_type(L, 2) == LUA_TSTRING && std::strcmp(lua_tostring(L, 2), "dump") == 0) {
    markAbsent(L, "string.dump");
    raiseAbort(L, implOf(L));
  }
  return 0;
}

void setAbsentIndex(lua_State* L, int tableIdx, lua_CFunction index) {
  tableIdx = lua_absindex(L, tableIdx);
  lua_newtable(L);
  lua_pushcfunction(L, index);
  lua_setfield(L, -2, "__index");
  lua_pushliteral(L, "locked");
  lua_setfield(L, -2, "__metatable");
  lua_setmetatable(L, tableIdx);
}

// ---- Building the sandbox's globals -------------------------------------------------------
void wrapField(lua_State* L, int tableIdx, const char* name, lua_CFunction wrapper, int id = -1) {
  tableIdx = lua_absindex(L, tableIdx);
  lua_getfield(L, tableIdx, name);
  int nup = 1;
  if (id >= 0) {
    lua_pushinteger(L, id);
    nup = 2;
  }
  lua_pushcclosure(L, wrapper, nup);
  lua_setfield(L, tableIdx, name);
}

void removeField(lua_State* L, int tableIdx, const char* name) {
  tableIdx = lua_absindex(L, tableIdx);
  lua_pushnil(L);
  lua_setfield(L, tableIdx, name);
}

// Locks the metatable of the value on top of the stack (getmetatable returns a marker string).
void lockMetatable(lua_State* L, const char* marker) {
  if (lua_getmetatable(L, -1)) {
    lua_pushstring(L, marker);
    lua_setfield(L, -2, "__metatable");
    lua_pop(L, 1);
  }
}

// Locks every metatable the host registered (luaL_newmetatable's convention: a table with a
// __name under a string key in the registry): vectors, matrices, matrix rows, contexts, and any
// type the bindings add later. Their metamethods are C functions that check their arguments'
// types; locked, they cannot be replaced, extended with a __gc or __close, or even read.
void lockRegisteredMetatables(lua_State* L) {
  lua_pushnil(L);
  while (lua_next(L, LUA_REGISTRYINDEX)) {
    if (lua_type(L, -2) == LUA_TSTRING && lua_type(L, -1) == LUA_TTABLE) {
      lua_pushliteral(L, "__name");
      const bool isMetatable = lua_rawget(L, -2) == LUA_TSTRING;
      lua_pop(L, 1);
      lua_pushliteral(L, "__metatable");
      const bool locked = lua_rawget(L, -2) != LUA_TNIL;
      lua_pop(L, 1);
      if (isMetatable && !locked) {
        lua_pushliteral(L, "__metatable");
        lua_pushliteral(L, "locked");
        lua_rawset(L, -3);
      }
    }
    lua_pop(L, 1);
  }
}

#ifndef OSCLAB_SANDBOX_NO_MATRICES
// ---- Vectors and matrices: no O(n^3) work that runs for seconds inside one C call -------------
// A product costs entries(A) * max(rows(B), cols(B)) (+ the same the other way round, whichever
// way the operands conform); inverse, solve, pinv, svd, det and rank cost about 10 n^3 for an
// n x n matrix (n = the larger dimension), and m:norm(2) (an SVD) 10 max(r, c) min(r, c)^2.
// Calls over kMaxMatrixOperations are refused: robot matrices are 7 x 7, the limit allows
// products of ~450 x 450 and decompositions of ~200 x 200.
constexpr double kMaxMatrixOperations = 1e8;
enum MatrixOp { kProduct = 0, kCubic = 1, kNorm = 2 };

// Dimensions of a vector (n x 1) or matrix argument; false for anything else.
bool dimensionsOf(lua_State* L, int idx, double& rows, double& cols) {
  const lua::MatrixData* d = lua::testMatrix(L, idx);
  if (!d) d = lua::testVector(L, idx);
  if (!d) return false;
  rows = static_cast<double>(d->rows);
  cols = static_cast<double>(d->cols);
  return true;
}

void markMatrixRefused(lua_State* L, const char* what, double rows, double cols, double cost) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s on a %.0f x %.0f operand (~%.2g operations, limit %.2g)", what,
                rows, cols, cost, kMaxMatrixOperations);
  markStop(L, Abort::Forbidden, std::string("forbidden: ") + buf +
                                    "; the sandbox refuses matrix operations that could run for "
                                    "seconds inside one call");
}

int sandboxMatrixOp(lua_State* L) {
  const int op = static_cast<int>(lua_tointeger(L, lua_upvalueindex(2)));
  const char* name = lua_tostring(L, lua_upvalueindex(3));
  double ra = 0, ca = 0, rb = 0, cb = 0, cost = 0;
  const bool a = dimensionsOf(L, 1, ra, ca);
  if (op == kProduct) {
    const bool b = dimensionsOf(L, 2, rb, cb);
    if (a && b) cost = ra * ca * std::max(rb, cb) + rb * cb * std::max(ra, ca);
  } else if (op == kCubic && a) {
    const double n = std::max(ra, ca);
    cost = 10 * n * n * n;
  } else if (op == kNorm && a && lua_type(L, 2) == LUA_TNUMBER && lua_tonumber(L, 2) == 2) {
    const double lo = std::min(ra, ca);
    cost = lo > 1 ? 10 * std::max(ra, ca) * lo * lo : 0;
  }
  if (cost > kMaxMatrixOperations) {
    markMatrixRefused(L, name, a ? ra : rb, a ? ca : cb, cost);
    raiseAbort(L, implOf(L));
  }
  charge(L, cost / kMatrixOpsPerUnit);  // allowed, but counted: a loop of them meets the budgets
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  return callOriginalWithPosition(L, nargs, LUA_MULTRET);
}

void wrapMatrixField(lua_State* L, int tableIdx, const char* field, int op, const char* name) {
  tableIdx = lua_absindex(L, tableIdx);
  if (lua_getfield(L, tableIdx, field) == LUA_TNIL) {
    lua_pop(L, 1);
    return;
  }
  lua_pushinteger(L, op);
  lua_pushstring(L, name);
  lua_pushcclosure(L, sandboxMatrixOp, 3);
  lua_setfield(L, tableIdx, field);
}

// For the vector or matrix on top of the stack: guards its product and its decompositions (in
// the methods table, upvalue 1 of its __index), then locks its metatable.
void guardMatrixType(lua_State* L) {
  if (!lua_getmetatable(L, -1)) return;
  const int mt = lua_gettop(L);
  wrapMatrixField(L, mt, "__mul", kProduct, "a matrix product");
  lua_getfield(L, mt, "__index");
  if (lua_iscfunction(L, -1) && lua_getupvalue(L, -1, 1)) {
    if (lua_istable(L, -1))
      for (const char* m : {"inverse", "solve", "pinv", "svd", "det", "rank"})
        wrapMatrixField(L, -1, m, kCubic, m);
    if (lua_istable(L, -1)) wrapMatrixField(L, -1, "norm", kNorm, "norm(2)");
    lua_pop(L, 1);
  }
  lua_settop(L, mt);
  lua_pushliteral(L, "locked");
  lua_setfield(L, mt, "__metatable");
  lua_pop(L, 1);
}

void guardMatrices(lua_State* L) {
  lua_getglobal(L, "vec");
  lockMetatable(L, "locked");  // the constructor tables' own metatables (__call)
  lua_newtable(L);
  lua_pushnumber(L, 0);
  lua_rawseti(L, -2, 1);
  lua_call(L, 1, 1);
  guardMatrixType(L);
  lua_pop(L, 1);
  lua_getglobal(L, "mat");
  lockMetatable(L, "locked");
  lua_newtable(L);
  lua_newtable(L);
  lua_pushnumber(L, 0);
  lua_rawseti(L, -2, 1);
  lua_rawseti(L, -2, 1);
  lua_call(L, 1, 1);
  guardMatrixType(L);
  lua_geti(L, -1, 1);  // a row view: its metatable is reachable too
  lockMetatable(L, "locked");
  lua_pop(L, 2);
}
#endif

// The libraries the sandbox offers: base, string, table, math, utf8 and coroutine (no io, os,
// package, debug).
void openSafeLibraries(lua_State* L) {
  luaL_requiref(L, LUA_GNAME, luaopen_base, 1);
  lua_pop(L, 1);
  for (auto [name, open] : {std::pair{LUA_STRLIBNAME, luaopen_string},
                            std::pair{LUA_TABLIBNAME, luaopen_table},
                            std::pair{LUA_MATHLIBNAME, luaopen_math},
                            std::pair{LUA_UTF8LIBNAME, luaopen_utf8},
                            std::pair{LUA_COLIBNAME, luaopen_coroutine}}) {
    luaL_requiref(L, name, open, 1);
    lua_pop(L, 1);
  }
}

// A new table with weak keys and a locked metatable, kept in the registry under `key`.
void newWeakKeyRegistryTable(lua_State* L, const void* key) {
  lua_newtable(L);
  lua_createtable(L, 0, 2);
  lua_pushliteral(L, "k");
  lua_setfield(L, -2, "__mode");
  lua_pushliteral(L, "locked");
  lua_setfield(L, -2, "__metatable");
  lua_setmetatable(L, -2);
  lua_rawsetp(L, LUA_REGISTRYINDEX, key);
}

// The base library's functions the sandbox removes, replaces or wraps, with the registry tables
// the replacements keep their state in.
void sandboxBaseLibrary(lua_State* L, int G) {
  for (const char* name : {"dofile", "loadfile", "collectgarbage", "warn"}) removeField(L, G, name);
  lua_pushcfunction(L, sandboxPrint);
  lua_setfield(L, G, "print");
  lua_pushcfunction(L, sandboxLoad);
  lua_setfield(L, G, "load");
  lua_pushcfunction(L, sandboxTostring);
  lua_setfield(L, G, "tostring");
  lua_pushcfunction(L, sandboxPairs);
  lua_setfield(L, G, "pairs");
  lua_pushcfunction(L, sandboxNext);
  lua_setfield(L, G, "next");
  lua_newtable(L);  // next's ordered keys of the table last traversed
  lua_rawsetp(L, LUA_REGISTRYINDEX, &kNextKey);
  newWeakKeyRegistryTable(L, &kObjectIdsKey);  // tostring's numbers for objects: plain numbers as values
  lua_pushcfunction(L, sandboxSetmetatable);
  lua_setfield(L, G, "setmetatable");
  // The copies of students' metatables (see sandboxSetmetatable): weak keys, so a metatable no
  // longer used is collected with its copy (each copy refers only to its own key and to what
  // that key refers to, so the ephemeron table converges in one extra pass).
  newWeakKeyRegistryTable(L, &kCopiesKey);
  wrapField(L, G, "pcall", callOriginalThenRethrow);
  wrapField(L, G, "tonumber", sandboxScanning);
  wrapField(L, G, "xpcall", sandboxXpcall);
}

// string: no dump; rep, format and the pattern functions bounded; its metatable locked.
void sandboxStringLibrary(lua_State* L, int G) {
  lua_getfield(L, G, LUA_STRLIBNAME);
  removeField(L, -1, "dump");
  wrapField(L, -1, "rep", sandboxRep);
  wrapField(L, -1, "format", sandboxFormat);
  for (const char* name : {"byte", "char", "unpack"}) wrapField(L, -1, name, sandboxScanning);
  wrapField(L, -1, "find", sandboxPattern, kFind);
  wrapField(L, -1, "match", sandboxPattern, kMatch);
  wrapField(L, -1, "gmatch", sandboxPattern, kGmatch);
  wrapField(L, -1, "gsub", sandboxPattern, kGsub);
  setAbsentIndex(L, -1, absentStringField);
  lua_pop(L, 1);
  lua_pushliteral(L, "");
  lockMetatable(L, "the string metatable is locked in the sandbox");
  lua_pop(L, 1);
}

// table, math, utf8 and coroutine: bounded work per call, a fixed random seed, errors that
// stay uncatchable.
void sandboxOtherLibraries(lua_State* L, int G) {
  lua_getfield(L, G, LUA_TABLIBNAME);
  wrapField(L, -1, "insert", sandboxTable, kInsert);
  wrapField(L, -1, "remove", sandboxTable, kRemove);
  wrapField(L, -1, "move", sandboxTable, kMove);
  wrapField(L, -1, "concat", sandboxTable, kConcat);
  wrapField(L, -1, "sort", sandboxTable, kSort);
  wrapField(L, -1, "unpack", sandboxTable, kUnpack);
  lua_pop(L, 1);

  lua_getfield(L, G, LUA_MATHLIBNAME);
  wrapField(L, -1, "randomseed", sandboxRandomseed);
  lua_getfield(L, -1, "randomseed");
  lua_call(L, 0, 0);  // fixed seed
  lua_pop(L, 1);

  lua_getfield(L, G, LUA_UTF8LIBNAME);
  for (const char* name : {"len", "offset", "codepoint", "char"}) wrapField(L, -1, name, sandboxScanning);
  lua_pop(L, 1);

  lua_getfield(L, G, LUA_COLIBNAME);
  wrapField(L, -1, "resume", callOriginalThenRethrow);
  wrapField(L, -1, "close", callOriginalThenRethrow);
  lua_pop(L, 1);
}

int setupSandbox(lua_State* L) {
  openSafeLibraries(L);
  lua_pushglobaltable(L);
  const int G = lua_gettop(L);
  sandboxBaseLibrary(L, G);
  sandboxStringLibrary(L, G);
  sandboxOtherLibraries(L, G);
#ifndef OSCLAB_SANDBOX_NO_MATRICES
  lua::openMatrices(L);
  guardMatrices(L);
#endif
  lockRegisteredMetatables(L);
  setAbsentIndex(L, G, absentGlobal);
  lua_settop(L, 0);
  return 0;
}

// ---- Crossing values -----------------------------------------------------------------------
#ifdef OSCLAB_SANDBOX_NO_MATRICES
// Plain values only (numbers, strings, booleans, nil, tables of these without metatables);
// errors are raised in `from`. Stand-in for lua::copyValue while the bindings are not built.
void copyPlain(lua_State* from, int idx, lua_State* to, int depth, int& items) {
  idx = lua_absindex(from, idx);
  if (++items > kMaxCopyItems)
    luaL_error(from, "value too large to cross (more than %d items)", kMaxCopyItems);
  if (!lua_checkstack(to, 4) || !lua_checkstack(from, 4)) luaL_error(from, "stack overflow");
  switch (lua_type(from, idx)) {
    case LUA_TNIL: lua_pushnil(to); break;
    case LUA_TBOOLEAN: lua_pushboolean(to, lua_toboolean(from, idx)); break;
    case LUA_TNUMBER:
      if (lua_isinteger(from, idx)) lua_pushinteger(to, lua_tointeger(from, idx));
      else lua_pushnumber(to, lua_tonumber(from, idx));
      break;
    case LUA_TSTRING: {
      std::size_t len = 0;
      const char* s = lua_tolstring(from, idx, &len);
      lua_pushlstring(to, s, len);
      break;
    }
    case LUA_TTABLE:
      if (depth >= kMaxCopyDepth) luaL_error(from, "table nested deeper than %d levels", kMaxCopyDepth);
      if (lua_getmetatable(from, idx)) luaL_error(from, "a table with a metatable cannot cross");
      lua_newtable(to);
      lua_pushnil(from);
      while (lua_next(from, idx)) {
        copyPlain(from, -2, to, depth + 1, items);
        copyPlain(from, -1, to, depth + 1, items);
        lua_rawset(to, -3);
        lua_pop(from, 1);
      }
      break;
    default:
      luaL_error(from, "a %s value cannot cross between the lab and the solution",
                 luaL_typename(from, idx));
  }
}
#endif

void copyAcross(lua_State* from, int idx, lua_State* to) {
#ifdef OSCLAB_SANDBOX_NO_MATRICES
  int items = 0;
  copyPlain(from, idx, to, 0, items);
#else
  lua::copyValue(from, idx, to, kMaxCopyDepth, kMaxCopyItems);
#endif
}

// What exportResult finds in a result before anything is copied back to the lab: the first
// problem in a fixed order of kinds (not the order pairs happens to visit), and what the copy
// will cost.
struct ResultCheck {
  bool notFinite = false, notData = false, tooManyStrings = false;
  std::size_t stringBytes = 0;  // all strings of the result (each reference counted)
  double copyBytes = 0;         // what the copy allocates in the lab's state (each reference)
};
constexpr std::size_t kMaxResultStringBytes = 1u << 20;  // all strings of one result together
constexpr double kCopyBytesPerEntry = 40;  // a table entry in the copy (key, value, node)

// Walks the value at idx (recursively through plain tables, vectors and matrices): every number
// must be finite, its strings must not add up to more than kMaxResultStringBytes (a result of
// tens of megabytes would land in the lab's state, which has no memory limit), and the copy it
// would make is counted, every reference as its own copy (which is what copyValue makes): a
// table of 200 references to one 50 MB matrix is a 10 GB copy. The walk stops once the copy is
// over `maxCopyBytes`, so it never scans more than that. Raw access only: no metamethod runs.
void checkResult(lua_State* L, int idx, int depth, double maxCopyBytes, ResultCheck& r) {
  if (r.copyBytes > maxCopyBytes) return;
  idx = lua_absindex(L, idx);
  switch (lua_type(L, idx)) {
    case LUA_TNUMBER:
      if (!lua_isinteger(L, idx) && !std::isfinite(lua_tonumber(L, idx))) r.notFinite = true;
      return;
    case LUA_TSTRING:
      r.stringBytes += lua_rawlen(L, idx);
      r.copyBytes += static_cast<double>(lua_rawlen(L, idx));
      if (r.stringBytes > kMaxResultStringBytes) r.tooManyStrings = true;
      return;
    case LUA_TTABLE: {
      if (depth > kMaxCopyDepth || !lua_checkstack(L, 4)) return;  // the copy refuses it
      lua_pushnil(L);
      while (lua_next(L, idx)) {
        r.copyBytes += kCopyBytesPerEntry;
        checkResult(L, -2, depth + 1, maxCopyBytes, r);
        checkResult(L, -1, depth + 1, maxCopyBytes, r);
        lua_pop(L, 1);
        if (r.copyBytes > maxCopyBytes) {
          lua_pop(L, 1);
          return;
        }
      }
      return;
    }
#ifndef OSCLAB_SANDBOX_NO_MATRICES
    case LUA_TUSERDATA: {  // vectors and matrices only: a context handed in does not go back
      lua::MatrixData* d = lua::testVector(L, idx);
      if (!d) d = lua::testMatrix(L, idx);
      if (!d) {
        r.notData = true;
        return;
      }
      r.copyBytes += 8.0 * static_cast<double>(d->rows) * static_cast<double>(d->cols);
      if (r.copyBytes <= maxCopyBytes && !d->map().allFinite()) r.notFinite = true;
      return;
    }
#endif
    default: return;
  }
}

// Protected in the student's state, still inside the call: [1] = lightuserdata(from), [2] = the
// result. A result whose copy would be larger than the memory limit is the solution's memory
// use ("memory limit", at its function), never the lab's; the copy's work is charged to the
// call's budgets (one unit per kBytesPerUnit bytes, as allocations are).
int exportResult(lua_State* S) {
  auto* from = static_cast<lua_State*>(lua_touserdata(S, 1));
  Impl* I = implOf(S);
  const double maxCopy = static_cast<double>(I->limits.memoryBytes);
  ResultCheck r;
  checkResult(S, 2, 0, maxCopy, r);
  if (r.copyBytes > maxCopy) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.3g", r.copyBytes);
    const std::string what = I->function ? "the call to '" + *I->function + "'" : "loading " + I->displayName;
    markStop(S, Abort::Memory,
             "memory limit: " + what + " returned a value whose copy would need " + buf +
                 " bytes, more than the " + std::to_string(I->limits.memoryBytes >> 20) +
                 " MiB the solution may use (the per-run memory limit; a value referenced "
                 "several times in a result is copied once per reference)");
    raiseAbort(S, I);
  }
  if (r.notData) {
    markStop(S, Abort::BadResult,
             "bad result: the solution returned an object of the API (a Context?); only numbers, "
             "strings, booleans, vectors, matrices and plain tables of them are results");
    raiseAbort(S, I);
  }
  if (r.notFinite) {
    markStop(S, Abort::BadResult,
             "bad result: the solution returned NaN or infinity where a finite number is needed");
    raiseAbort(S, I);
  }
  if (r.tooManyStrings) {
    markStop(S, Abort::BadResult, "bad result: the solution returned more than 1 MiB of strings");
    raiseAbort(S, I);
  }
  charge(S, r.copyBytes / kBytesPerUnit);
  copyAcross(S, 2, from);
  return 0;
}

// Protected in the lab's state: [1] = lightuserdata(student state), [2..] = the arguments.
int importArgs(lua_State* from) {
  auto* S = static_cast<lua_State*>(lua_touserdata(from, 1));
  const int n = lua_gettop(from);
  if (!lua_checkstack(S, n + 8)) luaL_error(from, "too many arguments for the solution");
  for (int i = 2; i <= n; ++i) copyAcross(from, i, S);
  return 0;
}

}  // namespace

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
  I->waitAtCallStart = -1;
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

void StudentState::call(lua_State* from, const std::string& function, int nargs) {
  using K = StudentError::Kind;
  Impl* I = impl_.get();
  lua_State* L = I->L;
  if (!has(function)) {
    lua_pop(from, nargs);
    throw StudentError(K::Missing, (I->displayName.empty() ? std::string("the solution")
                                                           : I->displayName) +
                                       " does not define the function '" + function + "'");
  }
  lua_settop(L, 0);
  {
    HostSection host(I);
    lua_pushcfunction(L, hostMessageHandler);                      // 1
    lua_rawgeti(L, LUA_REGISTRYINDEX, I->solutionRef);
    lua_pushlstring(L, function.data(), function.size());
    lua_rawget(L, -2);
    lua_remove(L, -2);                                              // 2: the function
    // Arguments: copied from the lab's state under a pcall there (copy errors raise in `from`).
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
      throw std::invalid_argument("arguments for the solution's '" + function +
                                  "' cannot be passed: " + msg);
    }
  }
  const int given = lua_gettop(L) - 2;
  beginCall(I, &function);
  int status = lua_pcall(L, given, 1, 1);
  if (status != LUA_OK) {
    endCall(I);
    HostSection host(I);
    std::string msg = popMessage(L);
    lua_settop(L, 0);
    throw classify(I, status, msg);
  }
  // [1] handler, [2] result. Back to the lab: finite numbers and plain values only. Still inside
  // the call: copying the result is the call's work, charged to its budgets (exportResult).
  const int fromTop = lua_gettop(from);
  lua_pushcfunction(L, exportResult);
  lua_pushlightuserdata(L, from);
  lua_pushvalue(L, 2);
  status = lua_pcall(L, 2, 0, 0);
  endCall(I);
  HostSection host(I);
  if (status != LUA_OK) {
    std::string msg = popMessage(L);
    lua_settop(L, 0);
    lua_settop(from, fromTop);
    if (I->abort != Abort::None) throw classify(I, status, msg);
    throw StudentError(K::BadResult, "bad result from '" + function + "': " + msg);
  }
  lua_settop(L, 0);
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
