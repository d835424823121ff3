// Helpers for the sandbox tests: solution files in a temporary folder, a lab-side state.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

extern "C" {
#include <lauxlib.h>
#include <lualib.h>
}

namespace sandbox_test {

/// A temporary folder removed at the end of the test.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    static int counter = 0;
    path = std::filesystem::temp_directory_path() /
           ("osclab-sandbox-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const auto file = path / name;
    std::ofstream(file, std::ios::binary) << text;
    return file.string();
  }
};

/// The lab's side of a call: a plain state with the standard library.
struct LabState {
  lua_State* L = luaL_newstate();
  LabState() { luaL_openlibs(L); }
  ~LabState() { lua_close(L); }
  LabState(const LabState&) = delete;
  LabState& operator=(const LabState&) = delete;
};

}  // namespace sandbox_test
