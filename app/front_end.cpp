// `osclab`, the command users run: a front end that links none of the engine (no Simbody,
// LAPACK, Lua), so that `osclab --help`, `osclab --version` and a bad command line answer in
// about a millisecond instead of the ~15 ms that loading those libraries and running their
// static initializers takes (docs/performance.md). It parses the command line with the core's
// own code (command_line.cpp); when the command needs the engine, it executes the core,
// `osclab-core`, with the same arguments, so the exit code, output and signals are the core's.
//
// Where the core is, relative to this executable (/proc/self/exe, symbolic links resolved):
//   1. next to it: the build tree (build/app/osclab, build/app/osclab-core);
//   2. OSCLAB_CORE_FROM_BINDIR: the installed layout, bin/osclab and libexec/osclab/osclab-core.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "app/command_line.hpp"

namespace fs = std::filesystem;
using namespace osclab::app;

namespace {

constexpr const char* kCoreName = "osclab-core";

/// Replaces this process with the core, or returns kUsage after saying why it cannot.
int execCore(char** argv) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) {
    std::cerr << "osclab: cannot find osclab-core, the program that runs labs: reading /proc/self/exe (where "
                 "this program is) failed: "
              << ec.message() << "\n";
    return kUsage;
  }
  const fs::path dir = self.parent_path();
  const std::vector<fs::path> candidates = {dir / kCoreName,
                                            (dir / OSCLAB_CORE_FROM_BINDIR / kCoreName).lexically_normal()};
  for (const fs::path& core : candidates) {
    if (::access(core.c_str(), F_OK) != 0) continue;
    ::execv(core.c_str(), argv);
    const int err = errno;
    std::cerr << "osclab: cannot run " << core.string() << " (osclab-core, the program that runs labs): "
              << std::strerror(err) << "\n";
    return kUsage;
  }
  std::cerr << "osclab: cannot find osclab-core, the program that runs labs, next to " << self.string()
            << ": expected it at " << candidates[1].string() << " (installed) or " << candidates[0].string()
            << " (build tree); build the target 'osclab', or install osclab again (cmake --install BUILD_DIR)\n";
  return kUsage;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const ParsedCommandLine parsed = parseCommandLine(argc, argv);
    if (!parsed.command) return parsed.exitCode;
  } catch (const std::exception& e) {
    std::cerr << "osclab: " << e.what() << "\n";
    return kUsage;
  } catch (...) {
    std::cerr << "osclab: unexpected error\n";
    return kUsage;
  }
  return execCore(argv);
}
