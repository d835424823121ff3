// How long a thread has waited for a processor (see cpu_wait.hpp).
#include "grader/sandbox/cpu_wait.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <string>

namespace osclab::grader {

double secondsWaitingForCpu(pid_t tid) {
  // open/read/close rather than a stream: this runs inside the sandbox's count hook.
  const std::string path = tid == 0 ? "/proc/thread-self/schedstat" : "/proc/" + std::to_string(tid) + "/schedstat";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  char buf[128];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return 0;
  buf[n] = '\0';
  unsigned long long running = 0, waiting = 0;
  if (std::sscanf(buf, "%llu %llu", &running, &waiting) != 2) return 0;
  return static_cast<double>(waiting) * 1e-9;
}

double guardStretchSeconds(double waitedSeconds, double guardSeconds) {
  constexpr double kMostStretch = 9;  // times the guard
  return waitedSeconds <= 0 ? 0 : waitedSeconds < kMostStretch * guardSeconds ? waitedSeconds : kMostStretch * guardSeconds;
}

}  // namespace osclab::grader
