// runIsolated: every way a job can end is reported, none takes the test process down with it.
#include <catch2/catch.hpp>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "grader/sandbox/worker.hpp"

using osclab::grader::runIsolated;
using osclab::grader::StudentError;
using osclab::grader::WorkerLimits;
using Status = osclab::grader::WorkerOutcome::Status;
namespace fs = std::filesystem;

namespace {
// Limits for jobs that end by themselves: the kill timer is only a hang guard, far above any
// load's delay (the tests of the kill timer set their own).
WorkerLimits quick() {
  WorkerLimits l;
  l.wallSeconds = 60.0;
  l.cpuSeconds = 5.0;
  return l;
}
}  // namespace

TEST_CASE("a job's return value comes back as the payload", "[worker]") {
  auto out = runIsolated([] { return std::string("x\0y", 3) + std::string(100000, 'z'); }, quick());
  REQUIRE(out.status == Status::Ok);
  CHECK(out.payload.size() == 100003);
  CHECK(out.payload.substr(0, 3) == std::string("x\0y", 3));
  CHECK(out.message.empty());
}

TEST_CASE("the child works on a copy: the parent's memory is untouched", "[worker]") {
  int counter = 1;
  auto out = runIsolated([&] { counter = 42; return std::to_string(counter); }, quick());
  REQUIRE(out.ok());
  CHECK(out.payload == "42");
  CHECK(counter == 1);
}

TEST_CASE("an exception becomes Failed with its message, and a StudentError keeps its kind",
          "[worker]") {
  auto a = runIsolated([]() -> std::string { throw std::runtime_error("boom 7"); }, quick());
  CHECK(a.status == Status::Failed);
  CHECK(a.message == "boom 7");
  CHECK_FALSE(a.studentError.has_value());
  auto b = runIsolated([]() -> std::string {
    throw StudentError(StudentError::Kind::Forbidden, "no io here");
  }, quick());
  CHECK(b.status == Status::Failed);
  CHECK(b.message == "no io here");
  REQUIRE(b.studentError.has_value());
  CHECK(*b.studentError == StudentError::Kind::Forbidden);
}

TEST_CASE("a hanging job is killed at the wall-clock limit", "[worker]") {
  WorkerLimits l = quick();
  l.wallSeconds = 0.3;
  auto out = runIsolated([]() -> std::string { for (;;) ::pause(); }, l);
  CHECK(out.status == Status::TimedOut);
  CHECK_THAT(out.message, Catch::Contains("wall-clock"));
  CHECK(out.seconds >= 0.3);  // never before its limit (how long after depends on the load)
}

TEST_CASE("a job that closed its result pipe and keeps running is still killed", "[worker]") {
  WorkerLimits l = quick();
  l.wallSeconds = 0.3;
  auto out = runIsolated([]() -> std::string { ::close(3); for (;;) ::pause(); }, l);
  CHECK(out.status == Status::TimedOut);
}

TEST_CASE("a busy job is stopped by the CPU limit or the kill timer", "[worker]") {
  WorkerLimits l = quick();
  l.wallSeconds = 3.0;
  l.cpuSeconds = 1.0;
  auto out = runIsolated([]() -> std::string { volatile unsigned long x = 0; for (;;) x = x + 1; }, l);
  CHECK(out.status == Status::TimedOut);
}

TEST_CASE("a segfault, an abort and a bare exit are reported, not inherited", "[worker]") {
  auto segv = runIsolated([]() -> std::string { std::raise(SIGSEGV); return ""; }, quick());
  CHECK(segv.status == Status::Crashed);
  CHECK(segv.signal == SIGSEGV);
  CHECK_THAT(segv.message, Catch::Contains("signal 11"));
  auto abrt = runIsolated([]() -> std::string { std::abort(); }, quick());
  CHECK(abrt.status == Status::Crashed);
  CHECK(abrt.signal == SIGABRT);
  auto ex = runIsolated([]() -> std::string { ::_exit(0); }, quick());
  CHECK(ex.status == Status::Crashed);
  CHECK_THAT(ex.message, Catch::Contains("without a complete result"));
}

TEST_CASE("a payload beyond maxOutputBytes is refused", "[worker]") {
  WorkerLimits l = quick();
  l.maxOutputBytes = 1000;
  auto out = runIsolated([] { return std::string(5000, 'a'); }, l);
  CHECK(out.status == Status::OutputTooLarge);
  // A child that floods the pipe without framing is cut off as well.
  auto flood = runIsolated([]() -> std::string {
    std::string junk(1 << 16, 'j');
    for (;;) if (::write(3, junk.data(), junk.size()) < 0) return "";
  }, l);
  CHECK(flood.status == Status::OutputTooLarge);
}

TEST_CASE("the address-space limit turns a huge allocation into a failure", "[worker]") {
  WorkerLimits l = quick();
  l.addressSpaceHeadroomBytes = std::size_t(256) << 20;
  auto out = runIsolated([] {
    std::vector<char> big(std::size_t(2) << 30, 1);
    return std::to_string(big[12345]);
  }, l);
  CHECK(out.status == Status::Failed);
  CHECK_THAT(out.message, Catch::Contains("out of memory"));
}

TEST_CASE("the child can neither write files nor start processes", "[worker]") {
  const fs::path dir = fs::temp_directory_path() / ("osclab-worker-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path existing = dir / "existing.txt";
  { std::ofstream(existing) << "keep"; }
  auto out = runIsolated([&] {
    std::string r;
    r += std::ofstream(dir / "new.txt") ? "created;" : "nocreate;";
    r += std::ofstream(existing, std::ios::app) ? "append;" : "noappend;";
    r += ::unlink(existing.c_str()) == 0 ? "unlinked;" : "nounlink;";
    r += ::mkdir((dir / "sub").c_str(), 0755) == 0 ? "mkdir;" : "nomkdir;";
    pid_t pid = ::fork();
    if (pid == 0) ::_exit(0);
    r += pid > 0 ? "forked;" : "nofork;";
    r += std::system("true") == 0 ? "system;" : "nosystem;";
    r += std::ifstream(existing) ? "read;" : "noread;";  // reading stays possible
    std::thread t([] {});  // threads stay possible (clone with CLONE_THREAD)
    t.join();
    return r;
  }, quick());
  REQUIRE(out.status == Status::Ok);
  CHECK(out.payload == "nocreate;noappend;nounlink;nomkdir;nofork;nosystem;read;");
  CHECK_FALSE(fs::exists(dir / "new.txt"));
  CHECK_FALSE(fs::exists(dir / "sub"));
  std::ifstream in(existing);
  std::string content;
  in >> content;
  CHECK(content == "keep");
  fs::remove_all(dir);
}

TEST_CASE("the child's stdout goes nowhere: no fake grade lines on the terminal", "[worker]") {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  const int saved = ::dup(1);
  ::dup2(fds[1], 1);
  auto out = runIsolated([] {
    std::printf("Score: 100/100\n");
    std::fflush(stdout);
    return std::string("done");
  }, quick());
  ::dup2(saved, 1);
  ::close(saved);
  ::close(fds[1]);
  char buf[64];
  const ssize_t n = ::read(fds[0], buf, sizeof buf);
  ::close(fds[0]);
  CHECK(out.ok());
  CHECK(n == 0);  // nothing reached the parent's stdout
}

TEST_CASE("workers run from several threads at once each get their own outcome", "[worker]") {
  std::vector<std::string> got(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([&, i] { got[i] = runIsolated([i] { return std::to_string(i * i); }, quick()).payload; });
  for (auto& t : threads) t.join();
  CHECK(got == std::vector<std::string>{"0", "1", "4", "9"});
}
