// The sandbox's shared core (private to grader/sandbox): its limits and units of work, the
// per-state record every C function reaches through the allocator's user data (Sandbox), and
// the functions one file of the sandbox offers the others. student_state.cpp says what the
// sandbox is made of; docs/sandbox.md what it guarantees.
#pragma once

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

namespace osclab::grader::sandbox {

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
inline std::atomic<std::int64_t> gDeschedulingNs{0}, gSkewNs{0};

// The wall clock of the hang guard and the hook's intervals.
inline Clock::time_point wallNow() {
  const std::int64_t step = gDeschedulingNs.load(std::memory_order_relaxed);
  if (step == 0) return Clock::now();
  return Clock::now() + std::chrono::nanoseconds(gSkewNs.fetch_add(step, std::memory_order_relaxed) + step);
}

// The CPU time this thread has used, in seconds (a system call: read every kCpuCheckInterval).
inline double threadCpuSeconds() {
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
  // kWaitBaselineAfter (see noteWaitBaseline); waitNoted says whether it has been.
  double waitAtCallStart = 0;
  bool waitNoted = false;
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

inline Impl* implOf(lua_State* L) {
  void* ud = nullptr;
  lua_getallocf(L, &ud);
  return static_cast<Impl*>(ud);
}

// Raises the run's abort (no C++ object with a destructor may be alive in the caller's frame).
[[noreturn]] inline void raiseAbort(lua_State* L, Impl* I) {
  lua_pushstring(L, I->abortText.c_str());
  lua_error(L);
  std::abort();  // unreachable: lua_error does not return
}

// Records why the run stops; the caller then raises with raiseAbort in a later statement, so no
// temporary std::string is alive across the longjmp.
inline void markStop(lua_State* L, Abort why, const std::string& text) { implOf(L)->stop(why, text); }

std::string limitText(Impl* I, const char* limit, const std::string& amount);
std::string secondsText(double s);

// The message of the per-call CPU-time limit; recorded as the call's stop.
inline void stopForCpuTime(Impl* I) {
  I->stop(Abort::Timeout, limitText(I, "the per-call CPU-time limit",
                                    "used more than " + secondsText(I->limits.callCpuSeconds) +
                                        " of CPU time"));
}

// ---- Shared between the sandbox's files ---------------------------------------------------------
// Registry keys (their addresses are the keys, so one definition for every file).
inline const char kCopiesKey = 0;     // registry[&kCopiesKey]: student metatable -> its copy (weak keys)
inline const char kObjectIdsKey = 0;  // registry[&kObjectIdsKey]: object -> its number (weak keys)
inline const char kNextKey = 0;       // registry[&kNextKey]: next's ordered keys of the last table

enum PatternFn { kFind = 0, kMatch = 1, kGmatch = 2, kGsub = 3 };
enum TableFn { kInsert = 0, kRemove, kMove, kConcat, kSort, kUnpack };

// budgets.cpp: the allocator, the per-call CPU timer, the count hook, charged work.
extern thread_local Impl* tCalling;                 // the state whose call runs on this thread
extern std::atomic<bool> gStopProcessOnRunaway;     // stopProcessOnRunawayCalls() was called
void* sandboxAlloc(void* ud, void* ptr, std::size_t osize, std::size_t nsize);
void meterBindingWork(lua_State* L, double units);
void startCpuTimer(Impl* I);
void charge(lua_State* L, double units);
void countHook(lua_State* L, lua_Debug*);
void rethrowIfStopped(lua_State* L);
int callOriginalWithPosition(lua_State* L, int nargs, int nresults);

// library_guards.cpp: the message handler, uncatchable aborts, setmetatable, __index chains,
// print, load, patterns, the table library.
int hostMessageHandler(lua_State* L);
int callOriginalThenRethrow(lua_State* L);
int sandboxXpcall(lua_State* L);
int sandboxSetmetatable(lua_State* L);
std::string studentMessage(const std::string& msg);
int sandboxPrint(lua_State* L);
int sandboxLoad(lua_State* L);
int sandboxPattern(lua_State* L);
int sandboxRep(lua_State* L);
int sandboxTable(lua_State* L);

// determinism.cpp: object numbers instead of addresses, an iteration order of the keys alone.
lua_Integer objectId(lua_State* L, int idx);
int sandboxTostring(lua_State* L);
int sandboxFormat(lua_State* L);
int sandboxPairs(lua_State* L);
int sandboxNext(lua_State* L);
int sandboxScanning(lua_State* L);
int sandboxRandomseed(lua_State* L);

// safe_globals.cpp: the absent libraries, the globals' set-up (setupSandbox, run in the state).
int absentGlobal(lua_State* L);
int absentStringField(lua_State* L);
void setAbsentIndex(lua_State* L, int tableIdx, lua_CFunction index);
void wrapField(lua_State* L, int tableIdx, const char* name, lua_CFunction wrapper, int id = -1);
void removeField(lua_State* L, int tableIdx, const char* name);
void lockMetatable(lua_State* L, const char* marker);
void lockRegisteredMetatables(lua_State* L);
int setupSandbox(lua_State* L);

#ifndef OSCLAB_SANDBOX_NO_MATRICES
// matrix_guards.cpp: vectors' and matrices' operations charged and bounded.
void guardMatrices(lua_State* L);
#endif

// crossing.cpp: values crossing between the lab's state and the student's.
int exportResult(lua_State* S);
int importArgs(lua_State* from);

}  // namespace osclab::grader::sandbox
