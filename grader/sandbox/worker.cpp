// Forked, resource-limited execution of one grading job. See worker.hpp and docs/sandbox.md.
#include "grader/sandbox/worker.hpp"

#include "grader/sandbox/cpu_wait.hpp"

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

#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sched.h>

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

#if defined(__x86_64__)
constexpr std::uint32_t kAuditArch = AUDIT_ARCH_X86_64;
#elif defined(__aarch64__)
constexpr std::uint32_t kAuditArch = AUDIT_ARCH_AARCH64;
#else
constexpr std::uint32_t kAuditArch = 0;  // no filter on other architectures (docs/sandbox.md)
#endif

// Seccomp filter: refuse creating processes and any file-system modification with EPERM; let
// threads (clone with CLONE_THREAD) and read-only opens through. io_uring is refused because
// its operations bypass seccomp.
bool installSeccompFilter() {
  if (kAuditArch == 0) return false;
  constexpr std::uint32_t kDeny = SECCOMP_RET_ERRNO | (EPERM & SECCOMP_RET_DATA);
  constexpr std::uint32_t kNoSys = SECCOMP_RET_ERRNO | (ENOSYS & SECCOMP_RET_DATA);
  constexpr std::uint32_t kWriteFlags = O_WRONLY | O_RDWR | O_CREAT | O_TRUNC | O_APPEND;
  const int denied[] = {
#ifdef __NR_fork
      __NR_fork,
#endif
#ifdef __NR_vfork
      __NR_vfork,
#endif
      __NR_execve, __NR_execveat, __NR_ptrace, __NR_process_vm_writev,
#ifdef __NR_creat
      __NR_creat,
#endif
#ifdef __NR_unlink
      __NR_unlink,
#endif
#ifdef __NR_rename
      __NR_rename,
#endif
#ifdef __NR_mkdir
      __NR_mkdir,
#endif
#ifdef __NR_rmdir
      __NR_rmdir,
#endif
#ifdef __NR_link
      __NR_link,
#endif
#ifdef __NR_symlink
      __NR_symlink,
#endif
#ifdef __NR_chmod
      __NR_chmod,
#endif
#ifdef __NR_chown
      __NR_chown,
#endif
#ifdef __NR_mknod
      __NR_mknod,
#endif
      __NR_unlinkat, __NR_renameat, __NR_renameat2, __NR_mkdirat, __NR_linkat, __NR_symlinkat,
      __NR_mknodat, __NR_truncate, __NR_fchmodat, __NR_fchownat, __NR_mount, __NR_umount2,
      __NR_socket, __NR_io_uring_setup, __NR_io_uring_enter, __NR_io_uring_register};
  constexpr std::size_t nDenied = sizeof(denied) / sizeof(denied[0]);

  std::vector<sock_filter> prog;
  auto stmt = [&](std::uint16_t code, std::uint32_t k) { prog.push_back(BPF_STMT(code, k)); };
  auto jump = [&](std::uint16_t code, std::uint32_t k, std::uint8_t jt, std::uint8_t jf) {
    prog.push_back(BPF_JUMP(code, k, jt, jf));
  };
  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch));
  jump(BPF_JMP | BPF_JEQ | BPF_K, kAuditArch, 1, 0);
  stmt(BPF_RET | BPF_K, SECCOMP_RET_KILL_PROCESS);
  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr));
  for (std::size_t i = 0; i < nDenied; ++i) {
    jump(BPF_JMP | BPF_JEQ | BPF_K, static_cast<std::uint32_t>(denied[i]), 0, 1);
    stmt(BPF_RET | BPF_K, kDeny);
  }
  // clone3's flags live in memory seccomp cannot read: ENOSYS makes glibc fall back to clone.
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_clone3, 0, 1);
  stmt(BPF_RET | BPF_K, kNoSys);
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_openat2, 0, 1);
  stmt(BPF_RET | BPF_K, kNoSys);
  // clone: threads only (first argument = flags on x86_64 and aarch64).
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_clone, 0, 4);
  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, args[0]));
  jump(BPF_JMP | BPF_JSET | BPF_K, CLONE_THREAD, 0, 1);
  stmt(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
  stmt(BPF_RET | BPF_K, kDeny);
  // openat(dirfd, path, flags): read-only only.
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_openat, 0, 4);
  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, args[2]));
  jump(BPF_JMP | BPF_JSET | BPF_K, kWriteFlags, 0, 1);
  stmt(BPF_RET | BPF_K, kDeny);
  stmt(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
#ifdef __NR_open
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_open, 0, 4);
  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, args[1]));
  jump(BPF_JMP | BPF_JSET | BPF_K, kWriteFlags, 0, 1);
  stmt(BPF_RET | BPF_K, kDeny);
  stmt(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
#endif
  stmt(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);

  sock_fprog fprog{static_cast<unsigned short>(prog.size()), prog.data()};
  return ::prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &fprog) == 0;
}

// Everything between fork and job() in the child. Runs in a copy of a possibly multithreaded
// process, so it only makes system calls (plus the filter vector's one allocation; glibc's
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

}  // namespace


namespace {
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
}  // namespace

WorkerOutcome runIsolated(const std::function<std::string()>& job, const WorkerLimits& limits) {
  using Clock = std::chrono::steady_clock;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("runIsolated: pipe failed: ") + std::strerror(errno));
  const std::size_t inherited =
      kAddressSpaceLimit && limits.addressSpaceHeadroomBytes > 0 ? currentAddressSpace() : 0;

  const auto start = Clock::now();
  pid_t pid = ::fork();
  if (pid < 0) {
    int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error(std::string("runIsolated: fork failed: ") + std::strerror(err));
  }
  if (pid == 0) {
    ::close(fds[0]);
    prepareChild(fds[1], limits, inherited);
    runChild(job, limits);
  }
  ::close(fds[1]);
  ::setpgid(pid, pid);  // also done by the child; whichever runs first wins the race

  WorkerOutcome out;
  auto deadline = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(limits.wallSeconds));
  // Past the deadline, the kill timer is first moved by the child's waits for a processor.
  const auto pastKillTimer = [&] { return !killTimerMovedByWaiting(pid, start, limits.wallSeconds, deadline); };
  std::string buffer;
  bool timedOut = false, tooLarge = false;
  const std::size_t maxBytes = limits.maxOutputBytes + kHeaderBytes;
  char chunk[65536];
  for (;;) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0 && pastKillTimer()) {
      timedOut = true;
      break;
    }
    left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    pollfd p{fds[0], POLLIN, 0};
    int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count() + 1, 1 << 30)));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;  // loop re-checks the deadline
    ssize_t n = ::read(fds[0], chunk, sizeof chunk);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) break;  // EOF: the child closed its end (normally by exiting)
    buffer.append(chunk, static_cast<std::size_t>(n));
    if (buffer.size() > maxBytes) {
      tooLarge = true;
      break;
    }
  }
  ::close(fds[0]);

  // Wait (up to the deadline) for the child to finish; kill its whole process group before
  // reaping, while the unreaped child still holds the group id so it cannot be reused.
  if (!timedOut && !tooLarge) {
#ifdef SYS_pidfd_open
    const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));  // readable on exit
#else
    const int pidfd = -1;
#endif
    for (;;) {
      siginfo_t info{};
      int r = ::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT);
      if (r == 0 && info.si_pid == pid) break;
      if (r < 0 && errno != EINTR) break;
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0 && pastKillTimer()) {
        timedOut = true;
        break;
      }
      left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (pidfd >= 0) {
        pollfd p{pidfd, POLLIN, 0};
        ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count() + 1, 1 << 30)));
      } else {
        ::usleep(500);
      }
    }
    if (pidfd >= 0) ::close(pidfd);
  }
  ::kill(-pid, SIGKILL);
  ::kill(pid, SIGKILL);
  int status = 0;
  rusage usage{};
  while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  out.seconds = secondsSince(start);
  out.peakMemoryBytes = static_cast<std::size_t>(usage.ru_maxrss) * 1024;
  const double cpu = usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6 +
                     usage.ru_stime.tv_sec + usage.ru_stime.tv_usec * 1e-6;

  char buf[64];
  if (tooLarge) {
    out.status = WorkerOutcome::Status::OutputTooLarge;
    out.message = "the result exceeded " + std::to_string(limits.maxOutputBytes) + " bytes";
    return out;
  }
  if (timedOut) {
    out.status = WorkerOutcome::Status::TimedOut;
    std::snprintf(buf, sizeof buf, "%.3g", limits.wallSeconds);
    out.message = std::string("killed after the wall-clock limit of ") + buf + " s";
    return out;
  }
  if (WIFSIGNALED(status)) {
    int sig = WTERMSIG(status);
    if (sig == SIGXCPU || (sig == SIGKILL && limits.cpuSeconds > 0 && cpu >= limits.cpuSeconds)) {
      out.status = WorkerOutcome::Status::TimedOut;
      out.cpuLimit = true;
      std::snprintf(buf, sizeof buf, "%.3g", limits.cpuSeconds);
      out.message = std::string("killed after the CPU-time limit of ") + buf + " s";
      return out;
    }
    // Our SIGKILL after a normal EOF only lands on an already-exited child, so a SIGKILL here
    // came from elsewhere (e.g. the kernel's OOM killer).
    out.status = WorkerOutcome::Status::Crashed;
    out.signal = sig;
    out.message = "the worker crashed: " + signalName(sig);
    return out;
  }

  // A clean exit: parse the frame.
  const bool framed = buffer.size() >= kHeaderBytes && std::memcmp(buffer.data(), kMagic, 4) == 0;
  std::uint64_t n = 0;
  if (framed)
    for (int i = 0; i < 8; ++i)
      n |= static_cast<std::uint64_t>(static_cast<unsigned char>(buffer[6 + i])) << (8 * i);
  if (!framed || buffer.size() - kHeaderBytes != n) {
    out.status = WorkerOutcome::Status::Crashed;
    out.message = "the worker exited (status " +
                   std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                   ") without a complete result";
    return out;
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
      out.message = "the result (" + body + " bytes) exceeded " +
                    std::to_string(limits.maxOutputBytes) + " bytes";
      break;
    default:
      out.status = WorkerOutcome::Status::Failed;
      out.message = std::move(body);
      break;
  }
  return out;
}

}  // namespace osclab::grader
