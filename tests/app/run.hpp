// Running the built `osclab` in a shell and reading its exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace osclab::test {

inline std::string fixture(const std::string& name) { return std::string(OSCLAB_FIXTURES) + "/" + name; }

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/osclab-app-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

inline std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

inline void writeText(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

struct Result {
  int code = -1;
  std::string out, err;
};

/// Runs `PROGRAM ARGS` (in folder `cwd` if given, with `env` assignments before it).
inline Result runProgram(const std::string& program, const std::string& args, const std::string& cwd = "",
                         const std::string& env = "") {
  TempDir io;
  std::string cmd = (cwd.empty() ? "" : "cd '" + cwd + "' && ") + env + " '" + program + "' " + args + " >'" +
                    (io / "out") + "' 2>'" + (io / "err") + "' </dev/null";
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = readText(io / "out");
  r.err = readText(io / "err");
  return r;
}

/// Runs `osclab ARGS`, the built command (the front end, which executes the core).
inline Result runOsclab(const std::string& args, const std::string& cwd = "", const std::string& env = "") {
  return runProgram(OSCLAB_EXE, args, cwd, env);
}

inline int shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace osclab::test
