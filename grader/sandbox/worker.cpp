// Forked, resource-limited execution of one grading job. See worker.hpp and docs/sandbox.md.
#include "grader/sandbox/worker.hpp"

#include "grader/sandbox/cpu_wait.hpp"
#include "grader/sandbox/seccomp.hpp"

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <stdexcept>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

// AddressSanitizer reserves terabytes of virtual address space for its shadow memory at start-up
// and maps more as the program runs, so under it an address-space limit (RLIMIT_AS) makes every
// allocation fail. Sanitized builds (-DOSCLAB_SANITIZE=ON) skip that limit; the sandbox's own
// allocator still enforces SandboxLimits::memoryBytes on Lua.
#if defined(__SANITIZE_ADDRESS__)
#define OSCLAB_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OSCLAB_UNDER_ASAN 1
#endif
#endif
#ifdef OSCLAB_UNDER_ASAN
constexpr bool kAddressSpaceLimit = false;
#else
constexpr bool kAddressSpaceLimit = true;
#endif

namespace osclab::grader {

const char* WorkerOutcome::statusName() const {
  switch (status) {
    case Status::Ok: return "ok";
    case Status::Failed: return "failed";
    case Status::TimedOut: return "timed out";
    case Status::Crashed: return "crashed";
    case Status::OutputTooLarge: return "output too large";
  }
  return "unknown";
}

namespace {

// The result frame the child writes to the pipe: magic, tag, student-error kind, body length, body.
constexpr char kMagic[4] = {'O', 'S', 'C', 'W'};
enum : char { kTagOk = 'O', kTagFailed = 'F', kTagStudent = 'S', kTagTooLarge = 'L' };
constexpr std::size_t kHeaderBytes = 4 + 1 + 1 + 8;

constexpr int kResultFd = 3;  // where the child keeps the pipe's write end

bool writeAll(int fd, const char* data, std::size_t n) {
  while (n > 0) {
    ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

void writeFrame(char tag, char kind, const std::string& body) {
  char header[kHeaderBytes];
  std::memcpy(header, kMagic, 4);
  header[4] = tag;
  header[5] = kind;
  std::uint64_t n = body.size();
  for (int i = 0; i < 8; ++i) header[6 + i] = static_cast<char>((n >> (8 * i)) & 0xff);
  if (writeAll(kResultFd, header, kHeaderBytes)) writeAll(kResultFd, body.data(), body.size());
}

// Address space the process has mapped now (VmSize), from /proc/self/statm; 0 if unknown.
std::size_t currentAddressSpace() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long pages = 0;
  int got = std::fscanf(f, "%lu", &pages);
  std::fclose(f);
  return got == 1 ? pages * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE)) : 0;
}

void setLimit(int resource, rlim_t soft, rlim_t hard) {
  rlimit r{soft, hard};
  ::setrlimit(resource, &r);  // best effort: a limit we cannot lower is still bounded by the timer
}

// Everything between fork and job() in the child. Runs in a copy of a possibly multithreaded
// process, so it only makes system calls (plus the seccomp filter's vector, seccomp.cpp; glibc's
// malloc is fork-safe).
void prepareChild(int writeFd, const WorkerLimits& limits, std::size_t inheritedAddressSpace) {
  ::setpgid(0, 0);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // the grader died: so does its worker

  // The pipe goes to kResultFd; stdio to /dev/null; every other inherited fd is closed.
  int w = ::fcntl(writeFd, F_DUPFD, 10);
  if (limits.silenceStdio) {
    int null = ::open("/dev/null", O_RDWR);
    if (null >= 0) {
      ::dup2(null, 0);
      ::dup2(null, 1);
      ::dup2(null, 2);
      if (null > 2) ::close(null);
    }
  }
  ::dup2(w, kResultFd);
#ifdef SYS_close_range
  if (::syscall(SYS_close_range, kResultFd + 1, ~0u, 0) != 0)
#endif
  {
    for (int fd = kResultFd + 1; fd < 65536; ++fd) ::close(fd);
  }

  // Default dispositions for the signals the grader may have handlers for; writes past
  // RLIMIT_FSIZE fail with EFBIG instead of killing the child.
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGCHLD, SIGALRM, SIGSEGV, SIGABRT, SIGBUS, SIGFPE})
    ::signal(sig, SIG_DFL);
  ::signal(SIGXFSZ, SIG_IGN);
  ::signal(SIGPIPE, SIG_DFL);
  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);

  setLimit(RLIMIT_CORE, 0, 0);
  setLimit(RLIMIT_FSIZE, static_cast<rlim_t>(limits.maxFileBytes), static_cast<rlim_t>(limits.maxFileBytes));
  setLimit(RLIMIT_NOFILE, static_cast<rlim_t>(limits.maxOpenFiles),
           static_cast<rlim_t>(limits.maxOpenFiles));
  if (limits.cpuSeconds > 0) {
    rlim_t soft = static_cast<rlim_t>(limits.cpuSeconds + 0.999);
    setLimit(RLIMIT_CPU, soft, soft + 1);
  }
  if (kAddressSpaceLimit && limits.addressSpaceHeadroomBytes > 0) {
    rlim_t as = static_cast<rlim_t>(inheritedAddressSpace + limits.addressSpaceHeadroomBytes);
    setLimit(RLIMIT_AS, as, as);
  }
  if (limits.forbidWritesAndProcesses) {
    setLimit(RLIMIT_NPROC, 0, 0);  // ignored for root; the seccomp filter is what counts
    ::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0);
    installSeccompFilter();
  }
}

[[noreturn]] void runChild(const std::function<std::string()>& job, const WorkerLimits& limits) {
  // A student's call that loops in C past its CPU-time limit ends this worker (SIGXCPU: a
  // timeout), since nothing else can unwind it (docs/sandbox.md).
  stopProcessOnRunawayCalls();
  try {
    std::string payload = job();
    if (payload.size() > limits.maxOutputBytes)
      writeFrame(kTagTooLarge, 0, std::to_string(payload.size()));
    else
      writeFrame(kTagOk, 0, payload);
  } catch (const StudentError& e) {
    writeFrame(kTagStudent, static_cast<char>(e.kind()), e.what());
  } catch (const std::bad_alloc&) {
    writeFrame(kTagFailed, 0, "out of memory in the worker (address-space limit reached)");
  } catch (const std::exception& e) {
    writeFrame(kTagFailed, 0, e.what());
  } catch (...) {
    writeFrame(kTagFailed, 0, "unknown exception in the worker");
  }
  ::_exit(0);  // no atexit handlers, no static destructors, no flushing the parent's buffers
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string signalName(int sig) {
  const char* d = ::sigdescr_np(sig);
  return "signal " + std::to_string(sig) + (d ? std::string(" (") + d + ")" : std::string());
}

using Clock = std::chrono::steady_clock;

// The kill timer `deadline` (`wallSeconds` after `start`) has passed: moves it by the time the
// child has spent waiting for a processor (cpu_wait.hpp: guardStretchSeconds), and says
// whether that put it ahead again. A loaded machine makes a run slower by the wall clock, never
// "killed after the wall-clock limit"; a child that neither runs nor waits to run (blocked,
// deadlocked) is still killed on time.
bool killTimerMovedByWaiting(pid_t pid, Clock::time_point start, double wallSeconds, Clock::time_point& deadline) {
  const double stretch = guardStretchSeconds(secondsWaitingForCpu(pid), wallSeconds);
  const auto moved = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wallSeconds + stretch));
  if (moved <= Clock::now()) return false;
  deadline = moved;
  return true;
}

/// A forked child as the parent watches it: its pid, its result pipe's read end and its kill timer.
struct Child {
  pid_t pid = -1;
  int resultFd = -1;
  Clock::time_point start, deadline;
  double wallSeconds = 0;

  /// Whether the kill timer has run out, once the child's waits for a processor are added to it.
  bool killTimerRanOut() {
    return millisecondsLeft() <= 0 && !killTimerMovedByWaiting(pid, start, wallSeconds, deadline);
  }
  /// A poll timeout up to the kill timer (rounded up, so the wait ends past it).
  int pollTimeout() const { return static_cast<int>(std::min<long long>(millisecondsLeft() + 1, 1 << 30)); }

 private:
  long long millisecondsLeft() const {
    return std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  }
};

/// Forks the child that runs `job` (it never returns here) and starts its kill timer.
Child startChild(const std::function<std::string()>& job, const WorkerLimits& limits) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("runIsolated: pipe failed: ") + std::strerror(errno));
  const std::size_t inherited =
      kAddressSpaceLimit && limits.addressSpaceHeadroomBytes > 0 ? currentAddressSpace() : 0;

  Child child;
  child.start = Clock::now();
  child.pid = ::fork();
  if (child.pid < 0) {
    int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error(std::string("runIsolated: fork failed: ") + std::strerror(err));
  }
  if (child.pid == 0) {
    ::close(fds[0]);
    prepareChild(fds[1], limits, inherited);
    runChild(job, limits);
  }
  ::close(fds[1]);
  ::setpgid(child.pid, child.pid);  // also done by the child; whichever runs first wins the race
  child.resultFd = fds[0];
  child.wallSeconds = limits.wallSeconds;
  child.deadline =
      child.start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(limits.wallSeconds));
  return child;
}

/// How the parent stopped reading the child's result.
enum class Ending { Exited, TimedOut, TooLarge };

/// Reads the result frame until the child closes its end (normally by exiting), the kill timer
/// runs out, or more than `maxBytes` arrive.
Ending readResult(Child& child, std::size_t maxBytes, std::string& buffer) {
  char chunk[65536];
  for (;;) {
    if (child.killTimerRanOut()) return Ending::TimedOut;
    pollfd p{child.resultFd, POLLIN, 0};
    int r = ::poll(&p, 1, child.pollTimeout());
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;  // loop re-checks the deadline
    ssize_t n = ::read(child.resultFd, chunk, sizeof chunk);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) return Ending::Exited;  // EOF: the child closed its end
    buffer.append(chunk, static_cast<std::size_t>(n));
    if (buffer.size() > maxBytes) return Ending::TooLarge;
  }
}

/// Waits (up to the kill timer) for the child to exit, leaving it unreaped; false if it did not.
bool waitForExit(Child& child) {
#ifdef SYS_pidfd_open
  const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, child.pid, 0));  // readable on exit
#else
  const int pidfd = -1;
#endif
  bool exited = true;
  for (;;) {
    siginfo_t info{};
    int r = ::waitid(P_PID, static_cast<id_t>(child.pid), &info, WEXITED | WNOHANG | WNOWAIT);
    if (r == 0 && info.si_pid == child.pid) break;
    if (r < 0 && errno != EINTR) break;
    if (child.killTimerRanOut()) {
      exited = false;
      break;
    }
    if (pidfd >= 0) {
      pollfd p{pidfd, POLLIN, 0};
      ::poll(&p, 1, child.pollTimeout());
    } else {
      ::usleep(500);
    }
  }
  if (pidfd >= 0) ::close(pidfd);
  return exited;
}

/// What the kernel says of the finished child.
struct Reaped {
  int status = 0;
  rusage usage{};
  double cpuSeconds() const {
    return usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6 + usage.ru_stime.tv_sec + usage.ru_stime.tv_usec * 1e-6;
  }
};

/// Kills the child's whole process group before reaping it, while the unreaped child still holds
/// the group id so it cannot be reused, then reaps it.
Reaped killAndReap(pid_t pid) {
  ::kill(-pid, SIGKILL);
  ::kill(pid, SIGKILL);
  Reaped reaped;
  while (::wait4(pid, &reaped.status, 0, &reaped.usage) < 0 && errno == EINTR) {
  }
  return reaped;
}

std::string seconds3(double s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", s);
  return buf;
}

/// The child was killed by `sig`: its CPU-time limit, or a crash.
void judgeSignal(int sig, double cpu, const WorkerLimits& limits, WorkerOutcome& out) {
  if (sig == SIGXCPU || (sig == SIGKILL && limits.cpuSeconds > 0 && cpu >= limits.cpuSeconds)) {
    out.status = WorkerOutcome::Status::TimedOut;
    out.cpuLimit = true;
    out.message = "killed after the CPU-time limit of " + seconds3(limits.cpuSeconds) + " s";
    return;
  }
  // Our SIGKILL after a normal EOF only lands on an already-exited child, so a SIGKILL here
  // came from elsewhere (e.g. the kernel's OOM killer).
  out.status = WorkerOutcome::Status::Crashed;
  out.signal = sig;
  out.message = "the worker crashed: " + signalName(sig);
}

/// A clean exit: the result frame, complete or not.
void judgeFrame(const std::string& buffer, int status, const WorkerLimits& limits, WorkerOutcome& out) {
  const bool framed = buffer.size() >= kHeaderBytes && std::memcmp(buffer.data(), kMagic, 4) == 0;
  std::uint64_t n = 0;
  if (framed)
    for (int i = 0; i < 8; ++i)
      n |= static_cast<std::uint64_t>(static_cast<unsigned char>(buffer[6 + i])) << (8 * i);
  if (!framed || buffer.size() - kHeaderBytes != n) {
    out.status = WorkerOutcome::Status::Crashed;
    out.message = "the worker exited (status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                  ") without a complete result";
    return;
  }
  std::string body = buffer.substr(kHeaderBytes);
  switch (buffer[4]) {
    case kTagOk:
      out.status = WorkerOutcome::Status::Ok;
      out.payload = std::move(body);
      break;
    case kTagStudent:
      out.status = WorkerOutcome::Status::Failed;
      if (buffer[5] >= 0 && buffer[5] <= static_cast<char>(StudentError::Kind::Overloaded))
        out.studentError = static_cast<StudentError::Kind>(buffer[5]);
      out.message = std::move(body);
      break;
    case kTagTooLarge:
      out.status = WorkerOutcome::Status::OutputTooLarge;
      out.message = "the result (" + body + " bytes) exceeded " + std::to_string(limits.maxOutputBytes) + " bytes";
      break;
    default:
      out.status = WorkerOutcome::Status::Failed;
      out.message = std::move(body);
      break;
  }
}

/// The outcome from how reading ended and how the child ended.
void judge(Ending ending, const std::string& buffer, const Reaped& reaped, const WorkerLimits& limits,
           WorkerOutcome& out) {
  if (ending == Ending::TooLarge) {
    out.status = WorkerOutcome::Status::OutputTooLarge;
    out.message = "the result exceeded " + std::to_string(limits.maxOutputBytes) + " bytes";
  } else if (ending == Ending::TimedOut) {
    out.status = WorkerOutcome::Status::TimedOut;
    out.message = "killed after the wall-clock limit of " + seconds3(limits.wallSeconds) + " s";
  } else if (WIFSIGNALED(reaped.status)) {
    judgeSignal(WTERMSIG(reaped.status), reaped.cpuSeconds(), limits, out);
  } else {
    judgeFrame(buffer, reaped.status, limits, out);
  }
}

}  // namespace

WorkerOutcome runIsolated(const std::function<std::string()>& job, const WorkerLimits& limits) {
  Child child = startChild(job, limits);
  std::string buffer;
  Ending ending = readResult(child, limits.maxOutputBytes + kHeaderBytes, buffer);
  ::close(child.resultFd);
  if (ending == Ending::Exited && !waitForExit(child)) ending = Ending::TimedOut;
  const Reaped reaped = killAndReap(child.pid);

  WorkerOutcome out;
  out.seconds = secondsSince(child.start);
  out.peakMemoryBytes = static_cast<std::size_t>(reaped.usage.ru_maxrss) * 1024;
  judge(ending, buffer, reaped, limits, out);
  return out;
}

}  // namespace osclab::grader
