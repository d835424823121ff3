// Ctrl-C (SIGINT) and SIGTERM while osclab runs experiments: the handler stops every child of
// this process at once (each worker, helper lane, submission process: SIGKILL to it and to its
// process group; their own children follow by PR_SET_PDEATHSIG) and records the signal. The
// loops that start runs ask interruptSignal() and start no more; the command then removes its
// temporary files, writes what is finished (a batch's gradebook) and exits with kInterrupted.
#pragma once

namespace osclab::grader {

/// Exit code after an interruption (128 + SIGINT, what shells report for Ctrl-C; also for SIGTERM).
constexpr int kInterruptedExitCode = 130;

/// Installs the handler for SIGINT and SIGTERM (no SA_RESTART: a waiting poll() returns).
/// Forked children inherit it, so a Ctrl-C that reaches a whole process group stops each level.
void installInterruptHandlers();

/// The signal that interrupted this process (SIGINT or SIGTERM), or 0.
int interruptSignal();

/// "SIGINT" or "SIGTERM" (or "signal N").
const char* interruptSignalName(int signal);

}  // namespace osclab::grader
