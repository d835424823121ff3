// End to end: `osclab grade` on every attack of the corpus against a small fixture lab
// (fixture/attack_lab.lua, whose one function is run(a, b) = a + b). Each must finish (no hang:
// an outer `timeout` would say 124), write results.json, give zero points, say what stopped the
// attack, and write nothing outside its output folder. The reference solution must get full
// marks, so zero points mean something.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <vector>
#include <filesystem>
#include <fstream>
#include <csignal>
#include <set>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kFixture = fs::path(OSCLAB_SANDBOX_TESTS_DIR) / "fixture" / "attack_lab.lua";
const fs::path kAttacks = fs::path(OSCLAB_SANDBOX_TESTS_DIR) / "attacks";

struct Graded {
  int exitCode = -1;
  bool timedOut = false;
  json results;     // results.json, or null if none was written
  std::string log;  // what the command printed
};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs `osclab grade LAB SUBMISSION --json results.json --out out` inside `dir`.
Graded grade(const fs::path& submission, const fs::path& dir, const fs::path& lab = kFixture) {
  const fs::path json = dir / "results.json", log = dir / "log.txt";
  const std::string cmd = "cd " + quote(dir.string()) + " && timeout 600 " + quote(OSCLAB_EXE) +
                          " grade " + quote(lab.string()) + " " + quote(submission.string()) +
                          " --json results.json --out out > log.txt 2>&1";
  const int status = std::system(cmd.c_str());
  Graded g;
  g.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  g.timedOut = g.exitCode == 124;
  std::ifstream in(json);
  if (in) g.results = json::parse(in, nullptr, false);
  std::ifstream l(log);
  g.log.assign(std::istreambuf_iterator<char>(l), std::istreambuf_iterator<char>());
  return g;
}

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) files.insert(e.path().string());
  return files;
}

// All the text results.json gives about the grading: top-level and per-test outputs, and the
// reason of a grader error (in extra_data: the output students read says only "not graded").
std::string reportText(const json& r) {
  std::string text = r.value("output", "");
  if (r.contains("extra_data") && r["extra_data"].is_object()) text += "\n" + r["extra_data"].value("grader_error", "");
  if (r.contains("tests"))
    for (const auto& t : r["tests"]) text += "\n" + t.value("output", "");
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("osclab-grade-attacks-" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { std::error_code ec; fs::remove_all(path, ec); }
};

}  // namespace

TEST_CASE("the fixture lab's reference solution gets full marks", "[attacks][grade]") {
  TempDir dir;
  const Graded g = grade(kFixture.parent_path() / "reference.lua", dir.path);
  INFO(g.log);
  REQUIRE_FALSE(g.results.is_null());
  CHECK(g.results.value("score", -1.0) == 7.0);
  CHECK(g.exitCode == 0);
}

TEST_CASE("osclab grade gives every attack zero points, without hanging or writing files",
          "[attacks][grade]") {
  TempDir dir;
  const auto sourceBefore = listing(kAttacks.parent_path());
  int graded = 0;
  for (const auto& entry : fs::directory_iterator(kAttacks)) {
    if (entry.path().extension() != ".lua") continue;
    const fs::path work = dir.path / entry.path().stem();
    fs::create_directories(work);
    const Graded g = grade(entry.path(), work);
    INFO(entry.path().filename().string() << "\n" << g.log);
    CHECK_FALSE(g.timedOut);
    REQUIRE_FALSE(g.results.is_null());
    CHECK(g.results.value("score", -1.0) == 0.0);
    const std::string text = reportText(g.results);
    INFO(text);
    // What stopped it: a stop (timeout, memory limit, forbidden, bad result, ...) or the
    // student's own error, named by file and line.
    static const char* const kReasons[] = {"timeout", "memory", "forbidden", "bad result",
                                           "syntax error", "overflow", "not available",
                                           "nan or infinity", "binary", "error object is"};
    std::string fileLine = entry.path().filename().string() + ":";
    std::transform(fileLine.begin(), fileLine.end(), fileLine.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    const bool saysWhy =
        text.find(fileLine) != std::string::npos ||
        std::any_of(std::begin(kReasons), std::end(kReasons),
                    [&](const char* w) { return text.find(w) != std::string::npos; });
    CHECK(saysWhy);
    // Only results.json, the log and the output folder in the working folder.
    for (const auto& f : fs::directory_iterator(work)) {
      const std::string name = f.path().filename().string();
      CHECK((name == "results.json" || name == "log.txt" || name == "out"));
    }
    ++graded;
  }
  CHECK(graded >= 30);
  CHECK(listing(kAttacks.parent_path()) == sourceBefore);
  CHECK_FALSE(fs::exists("/tmp/osclab-pwned"));
}

TEST_CASE("correct but unusual solutions get full marks: ipairs over vectors, table.insert on "
          "objects of a class, a callable table as the controller", "[attacks][grade]") {
  // Lab 02 (joint computed torque) graded on every check, hidden ones included.
  const fs::path lab = fs::path(OSCLAB_SANDBOX_TESTS_DIR) / ".." / ".." / "labs" / "02_computed_torque.lua";
  TempDir dir;
  int graded = 0;
  for (const char* name : {"ipairs_vectors.lua", "class_table_insert.lua", "callable_table.lua"}) {
    const fs::path work = dir.path / name;
    fs::create_directories(work);
    const Graded g = grade(fs::path(OSCLAB_SANDBOX_TESTS_DIR) / "unusual" / name, work, lab);
    INFO(name << "\n" << g.log);
    REQUIRE_FALSE(g.results.is_null());
    CHECK(g.results.value("score", -1.0) == g.results["extra_data"].value("max_score", -2.0));
    CHECK(g.exitCode == 0);
    ++graded;
  }
  CHECK(graded == 3);
}

namespace {
// Two processes that keep both cores busy while they live.
struct CpuHogs {
  std::vector<pid_t> pids;
  explicit CpuHogs(int n) {
    for (int i = 0; i < n; ++i) {
      const pid_t pid = ::fork();
      if (pid == 0) {
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives the test
        for (volatile unsigned long k = 0;; k = k + 1) {
        }
      }
      if (pid > 0) pids.push_back(pid);
    }
  }
  ~CpuHogs() {
    for (pid_t pid : pids) ::kill(pid, SIGKILL);
    for (pid_t pid : pids) ::waitpid(pid, nullptr, 0);
  }
};

json withoutTimings(json r) {
  r.erase("execution_time");
  return r;
}
}  // namespace

TEST_CASE("grades do not depend on the machine's load: the same results beside two busy processes",
          "[attacks][grade][load]") {
  // What decides "too slow" is counted work (instruction budgets, CPU time), never the wall
  // clock: a correct but slow solution, an endless loop and a solution just under the per-call
  // budget at every call (stopped by the run's budget) get the same results.json on an idle
  // machine and beside two CPU hogs.
  const fs::path dir = fs::path(OSCLAB_SANDBOX_TESTS_DIR) / "load";
  const fs::path lab = dir / "load_lab.lua";
  const std::vector<std::pair<std::string, double>> submissions = {
      {"reference.lua", 5}, {"slow_correct.lua", 5}, {"endless.lua", 0}, {"just_under_budget.lua", 0}};
  TempDir work;
  std::map<std::string, json> idle;
  for (const auto& [name, score] : submissions) {
    const fs::path out = work.path / ("idle-" + name);
    fs::create_directories(out);
    const Graded g = grade(dir / name, out, lab);
    INFO(name << "\n" << g.log);
    REQUIRE_FALSE(g.results.is_null());
    CHECK(g.results.value("score", -1.0) == score);
    idle[name] = withoutTimings(g.results);
  }
  CHECK_THAT(idle["endless.lua"].dump(), Catch::Contains("the per-call instruction budget"));
  CHECK_THAT(idle["just_under_budget.lua"].dump(), Catch::Contains("the per-run instruction budget"));
  CpuHogs hogs(2);
  REQUIRE(hogs.pids.size() == 2);
  for (const auto& [name, score] : submissions) {
    const fs::path out = work.path / ("loaded-" + name);
    fs::create_directories(out);
    const Graded g = grade(dir / name, out, lab);
    INFO(name << "\n" << g.log);
    REQUIRE_FALSE(g.results.is_null());
    CHECK(withoutTimings(g.results) == idle[name]);
  }
}

TEST_CASE("the same submission gets the same results at every grading: no addresses, no hash order",
          "[attacks][grade][determinism]") {
  // Each grading is a fresh osclab process (its own address-space layout, its own start time)
  // and every run a fresh worker with a fresh Lua state, so what a solution could branch on to
  // differ between gradings (the addresses tostring used to show, the order of pairs over string
  // keys) would differ here: the results must not.
  const fs::path dir = fs::path(OSCLAB_SANDBOX_TESTS_DIR) / "determinism";
  TempDir work;
  for (const char* name : {"address_bits.lua", "pairs_order.lua"}) {
    std::vector<json> results;
    for (int i = 0; i < 4; ++i) {
      const fs::path out = work.path / (std::string(name) + "-" + std::to_string(i));
      fs::create_directories(out);
      const Graded g = grade(dir / name, out);
      INFO(name << ", grading " << i << "\n" << g.log);
      REQUIRE_FALSE(g.results.is_null());
      results.push_back(withoutTimings(g.results));
    }
    INFO(name << ": " << results[0].dump());
    for (int i = 1; i < 4; ++i) CHECK(results[i] == results[0]);
  }
}
