// The sandbox's budgets (see sandbox_core.hpp, docs/sandbox.md): the allocator that refuses beyond
// the memory limit and charges what it allocates, the per-call CPU timer, and the count hook that
// enforces the instruction budgets and the hang guard.
#include "grader/sandbox/sandbox_core.hpp"

namespace osclab::grader::sandbox {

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
  // The estimate can fall below zero in a young thread whose first hook comes after its
  // deadline (CPU ticks round down; time blocked counts as neither running nor waiting): zero
  // then, which can only stretch the guard by the thread's earlier waits, never shorten it.
  // (A negative value once meant "not noted" and ended a merely slow call as "overloaded".)
  I->waitAtCallStart = std::max(0.0, secondsWaitingForCpu() - std::max(0.0, sinceStart - ran));
  I->waitNoted = true;
}

// The hang guard's deadline has passed: moves it by the time the thread has spent waiting for
// a processor since the call began (cpu_wait.hpp: guardStretchSeconds),
// and says whether that put the deadline ahead again. Read only when a deadline passes.
bool guardMovedByWaiting(Impl* I) {
  if (!I->waitNoted) return false;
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
  if (!I->waitNoted && now - I->callStart > kWaitBaselineAfter) noteWaitBaseline(I, now);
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


}  // namespace osclab::grader::sandbox
