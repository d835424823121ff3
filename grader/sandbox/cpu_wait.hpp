// How long a thread has waited for a processor: the time it was ready to run while others ran.
// The hang guards (the sandbox's per call, the worker's kill timer) do not count it, so a busy
// machine makes a call slower by the wall clock but never turns it into "not graded"; only time
// that is neither running nor waiting to run (a thread blocked, a stalled machine) moves them.
#pragma once

#include <sys/types.h>

namespace osclab::grader {

/// The seconds thread `tid` (0: the calling thread) has spent runnable but not running since it
/// started: the second field of Linux's /proc/<tid>/schedstat (the scheduler's run delay). A
/// forked process starts at 0. Returns 0 when the kernel does not say (no CONFIG_SCHED_INFO),
/// so the guards then fall back to the plain wall clock.
double secondsWaitingForCpu(pid_t tid = 0);

/// How far a hang guard of `guardSeconds` moves for `waitedSeconds` of waiting for a processor:
/// all of it, up to 9 times the guard (so the guard ends a call that the machine never runs,
/// after at most 10 times its length). Both guards (the sandbox's, the worker's) use this rule.
double guardStretchSeconds(double waitedSeconds, double guardSeconds);

}  // namespace osclab::grader
