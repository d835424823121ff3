// The sandbox for student code: one lua_State per solution (per graded check), never the lab's.
// Only numbers, vectors and matrices (and plain tables of them) cross between the lab's state and
// this one (lua::copyValue). Implemented in grader/sandbox/student_state.cpp and the files it
// lists (one per concern, over sandbox_core.hpp); the lab runner uses it for both practice runs
// (`osclab LAB.lua --solution FILE`) and grading, so they behave the same.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

extern "C" {
#include <lua.h>
}

namespace osclab::grader {

/// What student code may use. "Too slow" is decided by COUNTED work only, never by the wall
/// clock, so a grade does not depend on the machine's load:
///  - the instruction budgets (a count hook; deterministic) stop any loop of Lua code, and count
///    the work C functions do inside one instruction as instructions (docs/sandbox.md, "Work
///    done in C": allocated bytes, vector entries, matrix operations, pattern bounds, __index
///    chain steps);
///  - a CPU-time limit per call (a timer on the thread's CPU clock, acting even inside a C call)
///    bounds what is not charged (comparing huge strings). It is set far above the time the
///    budget takes (Lua code with its charged work burns 5e7 to 3e8 units per CPU second,
///    bench_sandbox), so counted work always meets its budget first. The CPU time of a whole
///    run is the worker's limit (WorkerLimits::cpuSeconds, RLIMIT_CPU);
///  - the wall clock is only a hang guard, far above both (it fires only if something blocks).
/// A run is the life of one StudentState: loading the file plus every call made into it.
struct SandboxLimits {
  std::int64_t callInstructions = 200'000'000;   // one call, or loading the file
  std::int64_t runInstructions = 2'000'000'000;  // load and all calls together
  double callCpuSeconds = 20;                    // CPU time of one call (or of loading)
  double callWallSeconds = 80;                   // hang guard for one call (never reached by work)
  std::size_t memoryBytes = 64u << 20;           // the state's allocator refuses beyond this
  std::size_t printBytes = 16u << 10;            // captured print output kept; the rest is dropped

  /// The limits for a lab's `limits = { call_seconds = c, seconds = s }`: a call may execute
  /// c * 1e8 instructions and use 10 c s of CPU, a run c * 1e9 instructions (ten full calls);
  /// the run's CPU time, s seconds, is the worker's limit. The hang guard is 4 times the CPU
  /// limit.
  static SandboxLimits forLab(double callSeconds, double runSeconds, std::size_t memoryBytes);
};

/// Why student code was stopped; `what()` is the message shown to the student.
class StudentError : public std::runtime_error {
 public:
  enum class Kind {
    Syntax,     // the file does not compile: "my03.lua:12: '=' expected near 'end'"
    Runtime,    // an error raised by student code, with file:line
    Timeout,    // an instruction budget or a CPU-time limit ran out
    Memory,     // the memory limit was reached
    Forbidden,  // a refused operation (binary chunk, __gc metatable, os/io access, ...)
    BadResult,  // a return value that cannot cross (function, NaN, wrong type)
    Missing,    // the solution does not define the requested function
    // Not the solution's doing: the hang guard fired before the CPU-time limit, so the machine
    // gave the call too little CPU. The grader reports it as not graded, never as a low score.
    Overloaded,
  };
  StudentError(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const { return kind_; }
  const char* kindName() const;  // "syntax error", "timeout", ...

 private:
  Kind kind_;
};

/// One per solution per check. Its CPU timer measures the thread that constructs it: use a state
/// on that thread.
class StudentState {
 public:
  explicit StudentState(const SandboxLimits& limits = {});
  ~StudentState();
  StudentState(const StudentState&) = delete;
  StudentState& operator=(const StudentState&) = delete;

  /// Loads a solution file as text only (binary chunks refused) with chunk name "@displayName"
  /// (escaped, grader/sandbox/untrusted.hpp), and runs it under the limits; it must return a table of
  /// functions. The file must be a regular file: a symbolic link or a FIFO is refused. A UTF-8
  /// byte order mark is skipped; CRLF line endings are fine. Throws StudentError.
  void load(const std::string& path, const std::string& displayName);
  /// The same for a solution's text already read (by the grader, once: grader/grading/submission.hpp).
  void loadSource(const std::string& source, const std::string& displayName);
  bool has(const std::string& function) const;
  /// Where the solution defines `function`: "my04.lua:7" (its first line), or "" when it is not
  /// a Lua function of the solution's file.
  std::string definedAt(const std::string& function) const;
  std::vector<std::string> functions() const;

  /// Calls the solution's `function` with the top `nargs` values of `from`'s stack (popped,
  /// copied into this state), under the limits; pushes its first result, copied back, onto
  /// `from`. Throws StudentError; `from`'s stack is balanced (args popped) either way.
  void call(lua_State* from, const std::string& function, int nargs);

  /// Captured print output since the last call (bounded, control characters escaped).
  std::string takeOutput();

  lua_State* state();  // for tests of the sandbox itself

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// For worker processes (runIsolated's child): a call still running a second past its per-call
/// CPU-time limit without reaching a Lua instruction, charged work or an allocation (a C function
/// looping without end) ends this process with SIGXCPU, the signal of a CPU-time limit. Outside a
/// worker the call would go on until it returns.
void stopProcessOnRunawayCalls();

/// Tests only: makes every read of the sandbox's wall clock (hook intervals, hang guard) come
/// `perClockRead` after the one before, as on a machine so loaded that the grader's thread is
/// descheduled between any two hooks. Zero (the default) turns it off.
void simulateDeschedulingForTests(std::chrono::nanoseconds perClockRead);

}  // namespace osclab::grader
