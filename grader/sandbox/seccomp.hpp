// The worker's system-call filter (seccomp BPF), installed in the forked child when
// WorkerLimits::forbidWritesAndProcesses asks (worker.cpp prepareChild, docs/sandbox.md): no new
// processes, no ptrace, no change to any file system, no sockets, no io_uring; threads and
// read-only opens go through.
#pragma once

namespace osclab::grader {

/// Installs the filter on the calling process (after PR_SET_NO_NEW_PRIVS). False when the
/// architecture has no filter (only x86_64 and aarch64 do) or the kernel refused it.
bool installSeccompFilter();

}  // namespace osclab::grader
