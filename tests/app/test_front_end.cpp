// The two programs of the `osclab` command (app/front_end.cpp, app/main.cpp): the front end
// answers --help, --version and bad command lines alone, exactly as the full program (the core)
// does; it hands everything else to the core, found next to it (build tree) or in
// libexec/osclab/ (installed); without the core it says where it looked.
#include <catch2/catch.hpp>

#include "run.hpp"

namespace fs = std::filesystem;
using namespace osclab::test;
using Catch::Matchers::Contains;

namespace {

/// A copy of the front end alone in a folder of its own (a hard link when the file system allows).
std::string loneFrontEnd(const TempDir& dir) {
  const fs::path copy = dir.path / "bin" / "osclab";
  fs::create_directories(copy.parent_path());
  std::error_code ec;
  fs::create_hard_link(OSCLAB_EXE, copy, ec);
  if (ec) fs::copy_file(OSCLAB_EXE, copy);
  return copy.string();
}

}  // namespace

TEST_CASE("the front end and the core report the same version, the project's", "[app][front_end]") {
  const std::string expected = std::string("osclab ") + OSCLAB_EXPECTED_VERSION + "\n";
  for (const char* flag : {"--version", "-V"}) {
    INFO(flag);
    const Result front = runOsclab(flag), core = runProgram(OSCLAB_CORE_EXE, flag);
    CHECK(front.code == 0);
    CHECK(core.code == 0);
    CHECK(front.out == expected);
    CHECK(core.out == expected);
    CHECK(front.err.empty());
  }
}

TEST_CASE("without its core, the front end answers help, version and usage errors exactly as the core does",
          "[app][front_end][errors]") {
  TempDir dir;
  const std::string lone = loneFrontEnd(dir);
  const std::string lab = fixture("mini_lab.lua");
  // Every command line the arguments alone decide: help, version, each kind of usage error.
  const std::vector<std::string> commandLines = {
      "", "--help", "-h", "help", "--version", "-V", lab + " --help", lab + " x=1 -h",
      "grade --help", "gradescope --help", "new-lab --help",
      lab + " --solutoin x.lua", lab + " --solution", lab + " --out", lab + " --out --solution x.lua",
      "--solution x.lua", "no_such_lab.lua", "grdae", "gradescop",
      "grade " + lab, "grade", "grade " + lab + " " + fixture("subs") + " --gradebook g.csv --jobs 0",
      "grade " + lab + " sub.lua --colour", "gradescope", "gradescope " + lab + " extra",
      "new-lab", "new-lab a b", "new-lab x --dir"};
  for (const std::string& args : commandLines) {
    INFO("osclab " << args);
    const Result front = runProgram(lone, args, dir.path.string()),
                 core = runProgram(OSCLAB_CORE_EXE, args, dir.path.string());
    CHECK(front.code == core.code);
    CHECK(front.out == core.out);
    CHECK(front.err == core.err);
    CHECK_THAT(front.err, !Contains("osclab-core"));
  }
}

TEST_CASE("without its core, a command that needs it fails naming where the core was expected",
          "[app][front_end][errors]") {
  TempDir dir;
  const std::string lone = loneFrontEnd(dir);
  const Result r = runProgram(lone, fixture("mini_lab.lua"));
  CHECK(r.code == 2);
  CHECK(r.out.empty());
  const std::string installed = ((dir.path / "bin" / OSCLAB_CORE_FROM_BINDIR).lexically_normal() / "osclab-core").string();
  CHECK_THAT(r.err, Contains("cannot find osclab-core") && Contains(installed) &&
                        Contains((dir.path / "bin" / "osclab-core").string()) && Contains("cmake --install"));
}

TEST_CASE("the front end hands a command to the core: the same output and exit code", "[app][front_end]") {
  TempDir dir;
  const std::string args = "grade " + fixture("mini_lab.lua") + " " + fixture("subs/missing_scale.lua") + " --out out";
  const Result front = runOsclab(args, dir.path.string()), core = runProgram(OSCLAB_CORE_EXE, args, dir.path.string());
  CHECK(front.code == 1);  // some check failed
  CHECK(core.code == front.code);
  CHECK_THAT(front.out, Contains("score: 7/10"));
  CHECK(front.out == core.out);
}

TEST_CASE("an installed osclab (cmake --install) runs labs through its core in libexec/osclab", "[app][front_end][install]") {
  TempDir dir;
  // DESTDIR puts the whole installation (bin/, libexec/, share/osclab/) under the temp folder.
  const std::string install = "DESTDIR='" + (dir / "root") + "' '" + OSCLAB_CMAKE + "' --install '" +
                              OSCLAB_BINARY_DIR + "' >'" + (dir / "install.log") + "' 2>&1";
  INFO(readText(dir / "install.log"));
  REQUIRE(shell(install) == 0);
  const fs::path bin = dir / ("root" + std::string(OSCLAB_INSTALL_BINDIR));
  const std::string osclab = (bin / "osclab").string();
  CHECK(fs::exists((bin / OSCLAB_CORE_FROM_BINDIR / "osclab-core").lexically_normal()));
  CHECK_FALSE(fs::exists(bin / "osclab-core"));

  const Result version = runProgram(osclab, "--version");
  CHECK(version.code == 0);
  CHECK(version.out == std::string("osclab ") + OSCLAB_EXPECTED_VERSION + "\n");

  const Result good = runProgram(osclab, "grade " + fixture("mini_lab.lua") + " " + fixture("mini_solution.lua") + " --out out",
                                 dir.path.string());
  INFO(good.out << good.err);
  CHECK(good.code == 0);
  CHECK_THAT(good.out, Contains("score: 10/10"));
  const Result bad = runProgram(osclab, "grade " + fixture("mini_lab.lua") + " " + fixture("subs/missing_scale.lua") + " --out out",
                                dir.path.string());
  CHECK(bad.code == 1);
  CHECK_THAT(bad.out, Contains("score: 7/10"));
}
