// `osclab gradescope`: the zip, laid out and run exactly as Gradescope does (the zip unpacked in
// ROOT/source, a COPY of run_autograder at ROOT/run_autograder, the student's files in
// ROOT/submission, results in ROOT/results), grades the reference to full marks and a wrong
// solution to the score its header declares, and says the GRADER failed when it did; the
// bundle's setup.sh decides per system what to install (dry runs against fake os-release files).
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <regex>
#include <sstream>

#include "run.hpp"

using namespace osclab::test;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
namespace fs = std::filesystem;

namespace {

const std::string kLab04 = std::string(OSCLAB_SOURCE_TREE) + "/labs/04_inverse_jacobian.lua";

/// `-- expect-score: N` from a wrong solution's header (tests/labs/README.md).
double declaredScore(const std::string& file) {
  std::smatch m;
  const std::string text = readText(file);
  REQUIRE(std::regex_search(text, m, std::regex("-- expect-score: ([0-9.]+)")));
  return std::stod(m[1]);
}

/// A folder standing for /autograder, holding the unpacked zip as Gradescope lays it out.
struct Autograder {
  TempDir dir;
  std::string root = dir / "autograder";

  explicit Autograder(const std::string& lab) {
    Result made = runOsclab("gradescope '" + lab + "' -o '" + (dir / "autograder.zip") + "'");
    INFO(made.out << made.err);
    REQUIRE(made.code == 0);
    REQUIRE(shell("mkdir -p '" + root + "/source' && cd '" + root + "/source' && unzip -q '" + (dir / "autograder.zip") +
                  "' && cp run_autograder ../run_autograder") == 0);
  }

  /// Runs the COPY ROOT/run_autograder from ROOT, as Gradescope does, with `file` as the only
  /// submitted file; returns results.json. `env` adds assignments (OSCLAB_BIN is the build's osclab unless set).
  nlohmann::json grade(const std::string& file, const std::string& env = "", std::string* printed = nullptr) {
    REQUIRE(shell("rm -rf '" + root + "/submission' '" + root + "/results' && mkdir -p '" + root + "/submission' '" + root +
                  "/results'") == 0);
    if (!file.empty()) writeText(root + "/submission/" + fs::path(file).filename().string(), readText(file));
    const std::string vars = "OSCLAB_AUTOGRADER_ROOT='" + root + "' " +
                             (env.find("OSCLAB_BIN=") == std::string::npos ? "OSCLAB_BIN='" + std::string(OSCLAB_EXE) + "' " : "") + env;
    Result r = runProgram(root + "/run_autograder", "", root, vars);
    INFO(r.out << r.err);
    CHECK(r.code == 0);  // Gradescope reads results.json; run_autograder itself never fails
    if (printed) *printed = r.out + r.err;
    const std::string results = readText(root + "/results/results.json");
    REQUIRE_FALSE(results.empty());
    return nlohmann::json::parse(results);
  }
};

double sumOfMaxScores(const nlohmann::json& j) {
  double s = 0;
  for (const auto& t : j["tests"]) s += t["max_score"].get<double>();
  return s;
}

/// What every results.json for a grader failure must say, whoever wrote it (osclab or run_autograder):
/// not graded, score 0, status grader_error with the reason (`detail`) in extra_data, and an
/// output the student can read that says it was not graded and nothing of osclab's log.
void checkGraderFailure(const nlohmann::json& j, const std::string& detail) {
  INFO(j.dump(2));
  CHECK(j["score"] == 0);
  CHECK(j["extra_data"]["graded"] == false);
  CHECK(j["extra_data"]["status"] == "grader_error");
  CHECK_THAT(j["extra_data"]["grader_error"].get<std::string>(), Contains(detail));
  CHECK_THAT(j["output"].get<std::string>(),
             StartsWith("Not graded: grader error.") && Contains("not because of your code"));
  CHECK(j["output"].get<std::string>().find("What the grader said") == std::string::npos);
  for (const char* key : {"score", "execution_time", "output", "output_format", "test_output_format", "visibility",
                          "stdout_visibility", "extra_data", "tests", "leaderboard"})
    CHECK(j.contains(key));
}

}  // namespace

TEST_CASE("the autograder zip holds the set-up, run_autograder, the course and osclab's sources", "[app][gradescope]") {
  TempDir dir;
  Result made = runOsclab("gradescope " + fixture("mini_lab.lua") + " -o " + (dir / "autograder.zip"));
  INFO(made.out << made.err);
  REQUIRE(made.code == 0);
  REQUIRE(shell("cd '" + dir.path.string() + "' && mkdir -p ag/source && cd ag/source && unzip -q ../../autograder.zip") == 0);
  for (const char* f : {"setup.sh", "run_autograder", "course/mini_lab.lua", "course/mini_solution.lua",
                        "osclab/CMakeLists.txt", "osclab/grader/grading/grading.cpp", "osclab/app/main.cpp"})
    CHECK(fs::exists(dir / ("ag/source/" + std::string(f))));
  CHECK(shell("test -x '" + (dir / "ag/source/run_autograder") + "' && test -x '" + (dir / "ag/source/setup.sh") + "'") == 0);
  // Installed with the project's install rules, so the front end finds its core (osclab-core) in libexec/osclab
  // (test_front_end.cpp runs them).
  CHECK_THAT(readText(dir / "ag/source/setup.sh"), Contains("apt-get install") && Contains("libsimbody-dev") &&
                                                       Contains("--target osclab\n") && Contains("cmake --install \"$here/build\"\n"));
}

TEST_CASE("run_autograder, copied to the autograder root as Gradescope does, grades lab 04", "[app][gradescope]") {
  Autograder ag(kLab04);
  // Gradescope runs the copy: nothing of the course is beside it.
  REQUIRE_FALSE(fs::exists(ag.root + "/course"));

  SECTION("the reference solution gets every point") {
    const auto j = ag.grade(std::string(OSCLAB_SOURCE_TREE) + "/solutions/04_inverse_jacobian.lua");
    INFO(j.dump(2));
    REQUIRE(j["tests"].size() > 0);
    CHECK(j["score"].get<double>() == Approx(sumOfMaxScores(j)).margin(1e-9));
    CHECK(j["extra_data"]["graded"] == true);
    CHECK_FALSE(j["extra_data"].contains("grader_error"));
    CHECK(j["extra_data"].value("status", "graded") == "graded");
    for (const auto& t : j["tests"]) CHECK(t["status"] == "passed");
  }
  SECTION("a wrong solution gets the score its header declares") {
    const std::string wrong = std::string(OSCLAB_SOURCE_TREE) + "/tests/labs/wrong/04_inverse_jacobian/lambda_ignored.lua";
    const auto j = ag.grade(wrong);
    INFO(j.dump(2));
    CHECK(j["score"].get<double>() == Approx(declaredScore(wrong)).margin(1e-3));
    CHECK(j["score"].get<double>() < sumOfMaxScores(j));
    CHECK(j["extra_data"]["graded"] == true);
  }
  SECTION("an empty submission is the student's: not graded, no grader error, said once") {
    const auto j = ag.grade("");
    CHECK(j["score"] == 0);
    CHECK(j["extra_data"]["graded"] == false);
    CHECK_FALSE(j["extra_data"].contains("grader_error"));
    CHECK(j["tests"].empty());  // not one identical failed test per check
    CHECK_THAT(j["output"].get<std::string>(), Contains("Not graded: submission: the submission holds no .lua file"));
  }
}

TEST_CASE("run_autograder says the grader failed, never the student, when osclab cannot grade", "[app][gradescope]") {
  Autograder ag(fixture("mini_lab.lua"));
  const std::string sub = fixture("subs/missing_scale.lua");
  // The same layout grades this submission normally (7 of 10 points: it forgets a scale).
  REQUIRE(ag.grade(sub)["score"] == 7);

  SECTION("osclab is not installed") {
    std::string printed;
    const auto j = ag.grade(sub, "OSCLAB_BIN=/nonexistent/osclab", &printed);
    checkGraderFailure(j, "exit code 127");
    CHECK(j["extra_data"]["osclab_exit_code"] == 127);
    CHECK_THAT(printed, Contains("run_autograder: not graded, grader error: osclab could not grade this submission"));
  }
  SECTION("osclab dies of a signal") {
    writeText(ag.dir / "segv.sh", "#!/bin/sh\necho 'half a report'\nkill -SEGV $$\n");
    REQUIRE(shell("chmod +x '" + (ag.dir / "segv.sh") + "'") == 0);
    std::string printed;
    const auto j = ag.grade(sub, "OSCLAB_BIN='" + (ag.dir / "segv.sh") + "'", &printed);
    checkGraderFailure(j, "signal 11");
    // osclab's log is for the instructor (stdout, hidden from students), never in results.json.
    CHECK_THAT(printed, Contains("half a report"));
    CHECK(j.dump().find("half a report") == std::string::npos);
  }
  SECTION("osclab exits 1 without writing results.json") {
    const auto j = ag.grade(sub, "OSCLAB_BIN=/bin/false");
    checkGraderFailure(j, "without writing results.json");
  }
  SECTION("the lab script has an error") {
    writeText(ag.root + "/source/course/mini_lab.lua", "return osclab.lab{ id = 'mini', \n");
    const auto j = ag.grade(sub);
    checkGraderFailure(j, "mini_lab.lua");
  }
  SECTION("the bundle's reference solution is missing: osclab's own grader-error results.json is passed through") {
    fs::remove(ag.root + "/source/course/mini_solution.lua");
    std::string printed;
    const auto j = ag.grade(sub, "", &printed);
    checkGraderFailure(j, "mini_solution.lua");
    CHECK_FALSE(j["extra_data"].contains("osclab_exit_code"));  // written by osclab, not by run_autograder
    CHECK_THAT(printed, Contains("its results.json says why"));
  }
  SECTION("the zip was not unpacked into source/") {
    fs::rename(ag.root + "/source", ag.root + "/elsewhere");
    const auto j = ag.grade(sub);
    checkGraderFailure(j, "must be unpacked, unchanged, in " + ag.root + "/source");
  }
}

// ---- setup.sh of the bundle: what it would run on each system (OSCLAB_SETUP_DRY_RUN=1) ----------

namespace {

struct SetupRun {
  Result result;
  std::string aptDir;
};

/// Dry-runs the bundle's setup.sh against an os-release file and an apt folder holding `sources`
/// (file name relative to the apt folder, content).
SetupRun dryRunSetup(const TempDir& dir, const std::string& osRelease,
                     const std::vector<std::pair<std::string, std::string>>& sources) {
  static int n = 0;
  const std::string tag = std::to_string(++n);
  writeText(dir / ("os-release." + tag), osRelease);
  SetupRun s;
  s.aptDir = dir / ("apt." + tag);
  fs::create_directories(s.aptDir + "/sources.list.d");
  for (const auto& [name, text] : sources) writeText(s.aptDir + "/" + name, text);
  s.result = runProgram(dir / "ag/setup.sh", "", "",
                        "OSCLAB_SETUP_DRY_RUN=1 OSCLAB_OS_RELEASE='" + (dir / ("os-release." + tag)) + "' OSCLAB_APT_DIR='" +
                            s.aptDir + "'");
  return s;
}

}  // namespace

TEST_CASE("the bundle's setup.sh installs on Ubuntu 22.04, 24.04 and Debian 12, and refuses other systems",
          "[app][gradescope]") {
  TempDir dir;
  Result made = runOsclab("gradescope " + fixture("mini_lab.lua") + " -o " + (dir / "autograder.zip"));
  REQUIRE(made.code == 0);
  REQUIRE(shell("mkdir -p '" + (dir / "ag") + "' && cd '" + (dir / "ag") + "' && unzip -q ../autograder.zip") == 0);
  const std::string install = "would run: apt-get install -y -qq --no-install-recommends build-essential cmake pkg-config "
                              "libsimbody-dev libeigen3-dev liblua5.4-dev libcli11-dev nlohmann-json3-dev liburdfdom-dev libtinyxml-dev gnuplot-nox";

  SECTION("Ubuntu 22.04 without universe: a sources line of its own on the image's mirror") {
    auto s = dryRunSetup(dir,
                         "PRETTY_NAME=\"Ubuntu 22.04.4 LTS\"\nNAME=\"Ubuntu\"\nVERSION_ID=\"22.04\"\n"
                         "VERSION_CODENAME=jammy\nID=ubuntu\nID_LIKE=debian\n",
                         {{"sources.list", "# deb http://archive.ubuntu.com/ubuntu/ jammy universe\n"
                                           "deb http://mirror.example/ubuntu/ jammy main restricted\n"
                                           "deb http://security.ubuntu.com/ubuntu/ jammy-security main\n"}});
    INFO(s.result.out << s.result.err);
    CHECK(s.result.code == 0);
    CHECK_THAT(s.result.out, Contains("building for Ubuntu 22.04.4 LTS") &&
                                 Contains("would write " + s.aptDir + "/sources.list.d/osclab-universe.list:\n"
                                          "deb http://mirror.example/ubuntu/ jammy universe\n"
                                          "deb http://mirror.example/ubuntu/ jammy-updates universe\n"
                                          "deb http://mirror.example/ubuntu/ jammy-security universe\n") &&
                                 Contains("would run: apt-get update") && Contains(install) &&
                                 Contains("--target osclab") && Contains("would run: cmake --install"));
    // A dry run changes nothing.
    CHECK_FALSE(fs::exists(s.aptDir + "/sources.list.d/osclab-universe.list"));
  }
  SECTION("Ubuntu 24.04 (deb822 sources) with universe: nothing added") {
    auto s = dryRunSetup(dir, "PRETTY_NAME=\"Ubuntu 24.04.1 LTS\"\nVERSION_ID=\"24.04\"\nVERSION_CODENAME=noble\nID=ubuntu\n",
                         {{"sources.list.d/ubuntu.sources",
                           "Types: deb\nURIs: http://archive.ubuntu.com/ubuntu/\nSuites: noble noble-updates\n"
                           "Components: main restricted universe multiverse\n"}});
    INFO(s.result.out << s.result.err);
    CHECK(s.result.code == 0);
    CHECK_THAT(s.result.out, Contains("universe component is enabled") && Contains(install));
    CHECK_THAT(s.result.out, !Contains("would write"));
  }
  SECTION("Ubuntu 24.04 (deb822 sources) without universe: its mirror is found too") {
    auto s = dryRunSetup(dir, "VERSION_ID=24.04\nVERSION_CODENAME=noble\nID=ubuntu\n",
                         {{"sources.list.d/ubuntu.sources",
                           "Types: deb\nURIs: http://mirror.example/ubuntu/\nSuites: noble\nComponents: main\n"}});
    INFO(s.result.out << s.result.err);
    CHECK(s.result.code == 0);
    CHECK_THAT(s.result.out, Contains("deb http://mirror.example/ubuntu/ noble universe\n"));
  }
  SECTION("Debian 12: its archive has everything") {
    auto s = dryRunSetup(dir, "PRETTY_NAME=\"Debian GNU/Linux 12 (bookworm)\"\nVERSION_ID=\"12\"\nVERSION_CODENAME=bookworm\nID=debian\n",
                         {{"sources.list.d/debian.sources", "Types: deb\nURIs: http://deb.debian.org/debian\nComponents: main\n"}});
    INFO(s.result.out << s.result.err);
    CHECK(s.result.code == 0);
    CHECK_THAT(s.result.out, Contains("building for Debian GNU/Linux 12 (bookworm)") && Contains(install));
    CHECK_THAT(s.result.out, !Contains("universe"));
  }
  SECTION("any other system: a clear refusal naming the base image to choose, before anything runs") {
    const std::vector<std::pair<std::string, std::string>> others = {
        {"PRETTY_NAME=\"Ubuntu 20.04.6 LTS\"\nVERSION_ID=\"20.04\"\nID=ubuntu\n", "Ubuntu 20.04.6 LTS"},
        {"PRETTY_NAME=\"Fedora Linux 40\"\nVERSION_ID=40\nID=fedora\n", "Fedora Linux 40"}};
    for (const auto& [osRelease, pretty] : others) {
      auto s = dryRunSetup(dir, osRelease, {});
      INFO(s.result.out << s.result.err);
      CHECK(s.result.code == 1);
      CHECK_THAT(s.result.err, Contains("this image runs " + pretty) && Contains("choose the base image 'Ubuntu 22.04'"));
      CHECK_THAT(s.result.out, !Contains("would run"));
    }
  }
  SECTION("no os-release at all") {
    Result r = runProgram(dir / "ag/setup.sh", "", "", "OSCLAB_SETUP_DRY_RUN=1 OSCLAB_OS_RELEASE=/nonexistent/os-release");
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Contains("cannot read /nonexistent/os-release"));
  }
}

TEST_CASE("gradescope refuses a lab without a reference solution, saying so", "[app][gradescope]") {
  TempDir dir;
  writeText(dir / "lab.lua", "return osclab.lab{ id = 'x', title = 'X', functions = {},\n"
                             "experiments = { { name = 'e', run = function() return {} end } } }\n");
  Result r = runOsclab("gradescope lab.lua -o a.zip", dir.path.string());
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Contains("reference solution is not declared"));
  CHECK_FALSE(std::filesystem::exists(dir / "a.zip"));
}

TEST_CASE("the zip's README says what the bundle is, and its recipe grades in Gradescope's layout", "[app][gradescope]") {
  TempDir dir;
  const std::string zip = dir / "autograder.zip";
  Result made = runOsclab("gradescope '" + kLab04 + "' -o '" + zip + "'");
  REQUIRE(made.code == 0);
  REQUIRE(shell("cd '" + dir.path.string() + "' && unzip -q -o autograder.zip README.md") == 0);
  const std::string readme = readText(dir / "README.md");
  CHECK_THAT(readme, Contains("Made by `osclab gradescope` for the lab `course/labs/04_inverse_jacobian.lua`") &&
                         Contains("`setup.sh`") && Contains("`run_autograder`") &&
                         Contains("- `course/solutions/04_inverse_jacobian.lua`") && Contains("`osclab/`"));
  // The recipe as printed, with this test's zip, a solution and a folder standing for /autograder.
  std::smatch m;
  REQUIRE(std::regex_search(readme, m, std::regex("```sh\n([\\s\\S]*?)```")));
  const std::string solution = std::string(OSCLAB_SOURCE_TREE) + "/solutions/04_inverse_jacobian.lua";
  std::istringstream lines(m[1].str());
  std::string recipe, line;
  int set = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("zip=", 0) == 0) line = "zip='" + zip + "'", ++set;
    else if (line.rfind("solution=", 0) == 0) line = "solution='" + solution + "'", ++set;
    else if (line.rfind("ag=", 0) == 0) line = "ag='" + (dir / "ag") + "'", ++set;
    recipe += line + "\n";
  }
  CHECK(set == 3);
  writeText(dir / "recipe.sh", recipe);
  Result ran = runProgram("/bin/bash", "'" + (dir / "recipe.sh") + "'", dir.path.string(),
                          "OSCLAB_BIN='" + std::string(OSCLAB_EXE) + "'");
  INFO(recipe << ran.out << ran.err);
  REQUIRE(ran.code == 0);
  const auto j = nlohmann::json::parse(readText(dir / "ag/results/results.json"));
  CHECK(j["score"].get<double>() == Approx(sumOfMaxScores(j)).margin(1e-9));
  // Run from the autograder root: the submission is named as Gradescope's run names it.
  CHECK_THAT(j["output"].get<std::string>(), Contains("Submission: submission/04_inverse_jacobian.lua"));
}

TEST_CASE("the bundle ships what the lab needs: its helpers, not the folder's other labs", "[app][gradescope]") {
  TempDir course;
  // A lab that loads a shared helper relative to its own file, beside next week's lab.
  writeText(course / "labs/common.lua", "return { target = function() return 5 end }\n");
  writeText(course / "labs/12_next_week.lua", "error('next week')\n");
  writeText(course / "labs/11_helped.lua", R"lua(
local here = debug.getinfo(1, "S").source:match("^@(.*/)") or "./"
local common = dofile(here .. "common.lua")
return osclab.lab{
  id = "11_helped", title = "Helped", solution = "../solutions/11_helped.lua",
  functions = { { name = "add", result = "number", receives = "a, b", returns = "a + b" } },
  experiments = { { name = "sum", uses = { "add" }, run = function(s) return { sum = s.add(2, 3) } end } },
  checks = { { name = "adds", experiment = "sum", points = 2,
               check = function(out) return osclab.expect.near(out.sum, common.target(), 1e-12, "add(2, 3)") end } },
}
)lua");
  writeText(course / "solutions/11_helped.lua", "local M = {}\nfunction M.add(a, b) return a + b end\nreturn M\n");
  Autograder ag(course / "labs/11_helped.lua");
  CHECK(fs::exists(ag.root + "/source/course/labs/11_helped.lua"));
  CHECK(fs::exists(ag.root + "/source/course/labs/common.lua"));
  CHECK(fs::exists(ag.root + "/source/course/solutions/11_helped.lua"));
  CHECK_FALSE(fs::exists(ag.root + "/source/course/labs/12_next_week.lua"));
  const auto j = ag.grade(course / "solutions/11_helped.lua");
  INFO(j.dump(2));
  CHECK(j["score"] == 2);
  CHECK(j["extra_data"]["status"] == "graded");
}
