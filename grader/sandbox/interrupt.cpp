// Interruption by SIGINT or SIGTERM (see interrupt.hpp).
#include "grader/sandbox/interrupt.hpp"

#include <fcntl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

namespace osclab::grader {

namespace {

volatile std::sig_atomic_t g_signal = 0;

// Async-signal-safe: only open/read/close/kill and arithmetic. The kernel lists the children a
// thread forked in /proc/self/task/<tid>/children; osclab forks from its main thread only.
void killChildren() {
  char path[64] = "/proc/self/task/";
  long tid = ::syscall(SYS_gettid);
  char digits[24];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + tid % 10);
    tid /= 10;
  } while (tid > 0 && n < 23);
  int p = 16;
  while (n > 0) path[p++] = digits[--n];
  for (const char* s = "/children"; *s; ++s) path[p++] = *s;
  path[p] = '\0';
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  char buf[4096];
  long pid = 0;
  bool inNumber = false;
  for (;;) {
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    for (ssize_t i = 0; i < got; ++i) {
      if (buf[i] >= '0' && buf[i] <= '9') {
        pid = pid * 10 + (buf[i] - '0');
        inNumber = true;
      } else if (inNumber) {
        ::kill(static_cast<pid_t>(-pid), SIGKILL);  // a worker leads its own process group
        ::kill(static_cast<pid_t>(pid), SIGKILL);
        pid = 0;
        inNumber = false;
      }
    }
  }
  if (inNumber) {
    ::kill(static_cast<pid_t>(-pid), SIGKILL);
    ::kill(static_cast<pid_t>(pid), SIGKILL);
  }
  ::close(fd);
}

void onInterrupt(int sig) {
  const int savedErrno = errno;
  if (g_signal == 0) g_signal = sig;
  killChildren();
  errno = savedErrno;
}

}  // namespace

void installInterruptHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onInterrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

int interruptSignal() { return g_signal; }

const char* interruptSignalName(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "a signal";
  }
}

}  // namespace osclab::grader
