// Process isolation for graded checks: run one job in a forked child with resource limits and a
// kill timer, so that even a crash of the Lua interpreter (Lua 5.4.4's nested coroutine.close
// C-stack overflow segfaults) or a hang inside one C call costs only that check.
// Implemented in grader/sandbox/worker.cpp. See docs/sandbox.md for what is guaranteed.
//
// Typical use (the grader): one StudentState per check, created INSIDE the job, so the worker
// never holds the reference solution or expected values it does not need:
//
//   WorkerOutcome out = runIsolated([&] {
//     StudentState s(sandboxLimits);
//     s.load(path, "my03.lua");
//     ...                       // run the check, compare, serialise what the parent needs
//     return serialisedResult;  // the payload; at most maxOutputBytes
//   }, workerLimits);
//
// THREADS: the child is a fork() of the caller. Only the calling thread exists in the child; any
// lock another thread held at the moment of fork stays locked there forever. glibc's malloc is
// made fork-safe by glibc itself, but iostreams, locale, Simbody's and our own mutexes are not.
// So either fork from a single-threaded parent (`--jobs N` = N worker processes, each forking
// its own children), or make sure the job takes no lock another thread may hold. A deadlock in
// the child is still bounded: it ends as TimedOut after wallSeconds, never as a hang.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "grader/sandbox/student_state.hpp"

namespace osclab::grader {

/// The kill timer of a worker whose CPU limit is `cpuSeconds`: only a hang guard, far above the
/// counted limit (CPU time does not grow with the machine's load, wall time does: with two busy
/// processes per core a job takes three times its CPU time).
constexpr double kWallGuardFactor = 4;

struct WorkerLimits {
  double wallSeconds = 10.0;     // kill timer: SIGKILL to the child's process group after this
  double cpuSeconds = 10.0;      // RLIMIT_CPU (soft; the hard limit is one second later)

  /// Limits for a job whose work is bounded by `cpuSeconds` of CPU time (what decides), with the
  /// kill timer kWallGuardFactor times as long (a hang guard only).
  static WorkerLimits forCpuSeconds(double cpuSeconds) {
    WorkerLimits l;
    l.cpuSeconds = cpuSeconds;
    l.wallSeconds = kWallGuardFactor * cpuSeconds;
    return l;
  }
  /// RLIMIT_AS for the child, counted ABOVE the address space it inherits at fork (the parent's
  /// Simbody, thread stacks, ... are already mapped); 0 = no limit. The sandbox's allocator
  /// enforces SandboxLimits::memoryBytes on Lua itself; this is the backstop for C++ allocations.
  std::size_t addressSpaceHeadroomBytes = std::size_t(1) << 30;
  std::size_t maxOutputBytes = std::size_t(4) << 20;  // payload cap; beyond it: OutputTooLarge
  int maxOpenFiles = 32;         // RLIMIT_NOFILE (the job may still open files to READ)
  /// Stdin/stdout/stderr of the child go to /dev/null, so nothing it does can print fake grade
  /// lines on the grader's terminal. Turn off only to debug a job.
  bool silenceStdio = true;
  /// A seccomp filter in the child refuses (EPERM) creating processes (fork/vfork/clone without
  /// CLONE_THREAD, execve), and opening files for writing, creating, renaming or removing files.
  /// RLIMIT_FSIZE = 0 and RLIMIT_CORE = 0 are always set. Turn off only for a job that must
  /// write files (none of the grader's do: payloads go back through the pipe).
  bool forbidWritesAndProcesses = true;
  /// RLIMIT_FSIZE: the largest file the job may write (0: none). Practice runs, which write
  /// their plots and CSVs from the worker, raise it together with forbidWritesAndProcesses.
  std::size_t maxFileBytes = 0;
};

struct WorkerOutcome {
  enum class Status {
    Ok,              // job() returned; payload holds its result
    Failed,          // job() threw; message holds what(); studentError set if a StudentError
    TimedOut,        // CPU limit (cpuLimit) or wall-clock kill timer hit; the child was killed
    Crashed,         // the child died of a signal (signal holds it) or exited without a result
    OutputTooLarge,  // the payload exceeded maxOutputBytes; the child was killed
  };
  Status status = Status::Crashed;
  int signal = 0;                 // the terminating signal for Crashed (e.g. SIGSEGV)
  bool cpuLimit = false;          // TimedOut by the CPU-time limit (else by the kill timer)
  std::string payload;            // job()'s return value (Ok only)
  std::string message;            // human-readable reason for anything but Ok
  std::optional<StudentError::Kind> studentError;  // the kind, when job() threw a StudentError
  double seconds = 0;             // wall time from fork to reaping
  std::size_t peakMemoryBytes = 0;  // the child's peak resident set (getrusage ru_maxrss)

  bool ok() const { return status == Status::Ok; }
  const char* statusName() const;  // "ok", "failed", "timed out", "crashed", "output too large"
};

/// Runs job() in a forked child under `limits` and returns what happened. Never throws for
/// anything the child does; throws std::runtime_error only if fork/pipe themselves fail.
/// Thread-safe in the parent (each call waits only for its own child), see THREADS above.
WorkerOutcome runIsolated(const std::function<std::string()>& job, const WorkerLimits& limits = {});

}  // namespace osclab::grader
