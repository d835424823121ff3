// A grader fault is never a student's score (issue 11): lab errors, a missing reference, write
// failures under a file-size limit, unwritable outputs, SIGINT mid-batch; and the command
// line's messages for a bare solution, a bad --jobs, a folder as the lab.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "run.hpp"
#include "support/xml.hpp"

using namespace osclab::test;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

const std::string kMiniLab = fixture("mini_lab.lua");
const std::string kReference = fixture("mini_solution.lua");
// Its looping runs cannot end by themselves (the fixture's header): for the tests that interrupt.
const std::string kInterruptibleLab = fixture("interruptible_lab.lua");

std::string faultLab(const std::string& name) { return fixture("faults/" + name + ".lua"); }

/// What a results.json of a grader fault must say (docs/grading.md): not graded, the grader
/// failed, no test shown as failed; the reason in extra_data, never in the output students read.
void checkGraderErrorJson(const std::string& path, const std::string& reasonPart) {
  INFO(path);
  const std::string text = readText(path);
  REQUIRE(!text.empty());
  const auto j = nlohmann::json::parse(text);
  CHECK(j["score"] == 0);
  CHECK_THAT(j["output"].get<std::string>(), StartsWith("Not graded: grader error"));
  CHECK(j["output"].get<std::string>().find(reasonPart) == std::string::npos);
  CHECK(j["extra_data"]["graded"] == false);
  CHECK(j["extra_data"]["status"] == "grader_error");
  CHECK_THAT(j["extra_data"]["grader_error"].get<std::string>(), Contains(reasonPart));
  CHECK(j["tests"].empty());  // no check was judged: none looks failed by the student
}

/// Files under `dir` whose name looks temporary (writeFileAtomically's .tmp.<pid>, probes).
std::vector<std::string> temporaryFiles(const std::string& dir) {
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& f : std::filesystem::recursive_directory_iterator(dir, ec)) {
    const std::string name = f.path().filename().string();
    if (std::regex_search(name, std::regex("\\.tmp\\.[0-9]+$")) || name.rfind(".osclab-probe", 0) == 0)
      found.push_back(f.path().string());
  }
  return found;
}

std::vector<std::string> entriesOf(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) names.push_back(e.path().filename().string());
  return names;
}

/// A folder that cannot be written into, even by root: /sys refuses new files to everyone;
/// for others, a folder without write permission.
std::string unwritableFolder(const TempDir& dir) {
  if (::geteuid() == 0) return "/sys/osclab-test-out";
  std::filesystem::create_directories(dir / "locked");
  std::filesystem::permissions(dir / "locked", std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  return dir / "locked/out";
}

std::vector<std::vector<std::string>> parseCsv(const std::string& text, bool& wellFormed) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') { field += '"'; ++i; }
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field); field.clear();
    } else if (c == '\n') {
      rows.back().push_back(field); field.clear(); rows.emplace_back();
    } else {
      field += c;
    }
  }
  wellFormed = !quoted && (text.empty() || text.back() == '\n');
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

/// Starts `osclab ARGS...` (stdout, stderr to files) with TMPDIR set; returns its pid.
pid_t startOsclab(const std::vector<std::string>& args, const std::string& tmpdir, const std::string& out,
                  const std::string& err) {
  std::vector<std::string> all = {OSCLAB_EXE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> env = {"TMPDIR=" + tmpdir, "PATH=" + std::string(std::getenv("PATH") ? std::getenv("PATH") : "/usr/bin:/bin")};
  std::vector<char*> envp;
  for (std::string& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  pid_t pid = -1;
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);  // its own group, as a shell's job
  posix_spawnattr_setpgroup(&attr, 0);
  REQUIRE(posix_spawn(&pid, OSCLAB_EXE, &actions, &attr, argv.data(), envp.data()) == 0);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  return pid;
}

/// Waits (at most `seconds`) until `file` contains `text`; false if it never did.
bool waitFor(const std::string& file, const std::string& text, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (readText(file).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

int exitCodeOf(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

TEST_CASE("a lab whose experiment errors or loops: not graded, exit 3, results.json says grader error",
          "[app][faults]") {
  for (const std::string& lab : {"experiment_error", "experiment_loop", "check_error"}) {
    INFO(lab);
    // The reference solution, and a wrong one: neither is scored by the lab's fault.
    std::vector<std::string> solutions = {kReference};
    if (lab != "experiment_loop") solutions.push_back(fixture("mini_starter.lua"));  // its loop needs a correct add
    for (const std::string& solution : solutions) {
      INFO(solution);
      TempDir dir;
      Result r = runOsclab("grade " + faultLab(lab) + " " + solution + " --json " + (dir / "results.json") +
                           " --junit " + (dir / "junit.xml"));
      INFO(r.out << r.err);
      CHECK(r.code == 3);
      CHECK_THAT(r.out, Contains("not graded: grader error") && Contains("score: not graded (grader error)"));
      CHECK_THAT(r.out, !Contains("FAIL"));
      CHECK_THAT(r.err, Contains("grader error"));
      const std::string reason = lab == "experiment_error" ? "experiment_error.lua:14: attempt to index a nil value"
                                 : lab == "experiment_loop" ? "endless loop in the lab"
                                                            : "check 'adds' raised an error";
      checkGraderErrorJson(dir / "results.json", reason);
      // JUnit: errors of the grader, no failures of the submission.
      const std::string junit = readText(dir / "junit.xml");
      CHECK_THAT(junit, Contains("failures=\"0\"") && Contains("type=\"grader\""));
      CHECK(strictXmlProblem(junit) == "");
    }
  }
}

TEST_CASE("a lab copied away from its reference solution: the checks that read it are not graded",
          "[app][faults]") {
  TempDir dir;
  writeText(dir / "course/mini_lab.lua", readText(kMiniLab));  // without mini_solution.lua beside it
  Result r = runOsclab("grade " + (dir / "course/mini_lab.lua") + " " + kReference + " --json " + (dir / "r.json"));
  INFO(r.out << r.err);
  CHECK(r.code == 3);
  checkGraderErrorJson(dir / "r.json", "mini_solution.lua does not exist");
  // The practice run of a student's solution there says the same of the checks that need it.
  Result p = runOsclab((dir / "course/mini_lab.lua") + " --solution " + kReference + " --out " + (dir / "out"));
  INFO(p.out << p.err);
  CHECK(p.code == 3);
  CHECK_THAT(p.out, Contains("----  -/2    scales like the reference") && Contains("not graded: grader error"));
  CHECK_THAT(p.out, Contains("PASS  2/2    adds"));
}

TEST_CASE("a practice run whose experiment errors says not graded, never a failed check of the student",
          "[app][faults][practice]") {
  TempDir dir;
  Result r = runOsclab(faultLab("experiment_error") + " --solution " + kReference + " --out " + (dir / "out"));
  INFO(r.out << r.err);
  CHECK(r.code == 3);
  CHECK_THAT(r.out, Contains("----  -/2    adds") && Contains("attempt to index a nil value"));
  CHECK_THAT(r.out, Contains("PASS  1/1    adds small numbers"));
  CHECK_THAT(r.out, Contains("visible score: 1/1 of the checks graded; 2 points not graded: grader error"));
  CHECK_THAT(r.err, Contains("grader error"));
}

TEST_CASE("an --out that is a file or cannot be written is found before any run", "[app][faults][outputs]") {
  TempDir dir;
  writeText(dir / "a_file", "x");
  for (const std::string& out : {dir / "a_file", unwritableFolder(dir)}) {
    INFO(out);
    Result practice = runOsclab(kMiniLab + " --out " + out);
    CHECK(practice.code == 3);
    CHECK_THAT(practice.err, Contains("--out") && Contains("nothing was run"));
    CHECK_THAT(practice.out, !Contains("visible score"));  // no run, no verdict

    Result grade = runOsclab("grade " + kMiniLab + " " + kReference + " --out " + out + " --json " + (dir / "r.json"));
    CHECK(grade.code == 3);
    CHECK_THAT(grade.err, Contains("--out") && Contains("nothing was run"));
    CHECK_THAT(grade.out, !Contains("score:"));
    checkGraderErrorJson(dir / "r.json", "--out");
  }
  // Reports into a folder that cannot be written, or onto a folder.
  Result json = runOsclab("grade " + kMiniLab + " " + kReference + " --json " + unwritableFolder(dir) + "/r.json");
  CHECK(json.code == 3);
  CHECK_THAT(json.err, Contains("--json") && Contains("nothing was run"));
  Result onFolder = runOsclab("grade " + kMiniLab + " " + fixture("subs") + " --gradebook " + dir.path.string());
  CHECK(onFolder.code == 3);
  CHECK_THAT(onFolder.err, Contains("--gradebook") && Contains("is a folder"));
  CHECK(temporaryFiles(dir.path.string()).empty());
  // A temporary folder that cannot be made: a grader error before anything runs.
  Result tmp = runOsclab("grade " + kMiniLab + " " + kReference, "", "TMPDIR=" + unwritableFolder(dir));
  CHECK(tmp.code == 3);
  CHECK_THAT(tmp.err, Contains("grader error: cannot create a temporary folder"));
  CHECK_THAT(tmp.out, !Contains("score:"));
}

TEST_CASE("writes that fail under a file-size limit are grader errors, never lower scores", "[app][faults][ulimit]") {
  // `ulimit -f` stands in for a full disk: osclab ignores SIGXFSZ and reports the failed write.
  TempDir dir;
  TempDir tmp;
  const std::string env = "TMPDIR='" + tmp.path.string() + "' ";

  SECTION("one submission's results.json: no SIGXFSZ death, no temporary file, exit 3") {
    const int code = shell("cd '" + dir.path.string() + "' && " + env + "sh -c 'ulimit -f 1; exec \"" OSCLAB_EXE
                           "\" grade \"" + kMiniLab + "\" \"" + kReference + "\" --json fsz.json --junit fsz.xml' >out.txt 2>err.txt");
    INFO(readText(dir / "out.txt") << readText(dir / "err.txt"));
    CHECK(code == 3);
    CHECK_THAT(readText(dir / "err.txt"), Contains("cannot write") && Contains("File too large"));
    CHECK(!std::filesystem::exists(dir / "fsz.xml"));  // all reports or none
    if (std::filesystem::exists(dir / "fsz.json")) checkGraderErrorJson(dir / "fsz.json", "File too large");
    CHECK(temporaryFiles(dir.path.string()).empty());
    CHECK(entriesOf(tmp.path.string()).empty());
  }
  SECTION("a class: the class's reference results cannot be saved, so nobody is graded") {
    // The case: lab 04's reference results (some KB) do not fit under `ulimit -f 8`,
    // and its reference solution got 7/10, "graded".
    const std::string source = std::string(OSCLAB_FIXTURES) + "/../../..";
    writeText(dir / "class/ann/a.lua", readText(source + "/solutions/04_inverse_jacobian.lua"));
    writeText(dir / "class/ben/b.lua", readText(source + "/starters/04_inverse_jacobian.lua"));
    const int code = shell("cd '" + dir.path.string() + "' && " + env + "sh -c 'ulimit -f 8; exec \"" OSCLAB_EXE
                           "\" grade \"" + source + "/labs/04_inverse_jacobian.lua\" class --gradebook g.csv --no-progress' >out.txt 2>err.txt");
    INFO(readText(dir / "out.txt") << readText(dir / "err.txt"));
    CHECK(code == 3);
    bool wellFormed = false;
    const auto csv = parseCsv(readText(dir / "g.csv"), wellFormed);
    CHECK(wellFormed);
    REQUIRE(csv.size() == 3);
    for (std::size_t i = 1; i < csv.size(); ++i) {
      INFO(csv[i][0]);
      CHECK(csv[i][4] == "grader_error");
      CHECK_THAT(csv[i][5], Contains("reference results could not be saved") && Contains("File too large"));
    }
    CHECK(temporaryFiles(dir.path.string()).empty());
    CHECK(entriesOf(tmp.path.string()).empty());
  }
  SECTION("a practice run whose plots cannot be written: not graded, exit 3, no temporary file") {
    const int code = shell("cd '" + dir.path.string() + "' && " + env + "sh -c 'ulimit -f 2; exec \"" OSCLAB_EXE
                           "\" \"" + kMiniLab + "\" --out out' >out.txt 2>err.txt");
    INFO(readText(dir / "out.txt") << readText(dir / "err.txt"));
    CHECK(code == 3);
    CHECK_THAT(readText(dir / "out.txt"), Contains("File too large"));
    CHECK_THAT(readText(dir / "out.txt"), !Contains("FAIL"));
    CHECK(temporaryFiles(dir.path.string()).empty());
    CHECK(entriesOf(tmp.path.string()).empty());
  }
}

TEST_CASE("SIGINT mid-batch: finished rows kept, the rest interrupted, no temporary file, exit 130",
          "[app][faults][interrupt]") {
  TempDir dir;
  TempDir tmp;
  // On the interruptible lab, hangs.lua's runs cannot end by themselves: once the reference's
  // row is graded, the signal certainly finds the six others unfinished, on any machine.
  writeText(dir / "class/a_first.lua", readText(kReference));
  for (const char* name : {"b", "c", "d", "e", "f", "g"}) writeText(dir / ("class/" + std::string(name) + ".lua"), readText(fixture("subs/hangs.lua")));
  const pid_t pid = startOsclab({"grade", kInterruptibleLab, dir / "class", "--gradebook", dir / "g.csv", "--jobs", "2"},
                                tmp.path.string(), dir / "out.txt", dir / "err.txt");
  const bool started = waitFor(dir / "err.txt", "graded 1/7", 120);
  ::kill(pid, SIGINT);
  const int code = exitCodeOf(pid);
  INFO(readText(dir / "out.txt") << readText(dir / "err.txt"));
  REQUIRE(started);
  CHECK(code == 130);
  CHECK_THAT(readText(dir / "err.txt"), Contains("interrupted (SIGINT)") && Contains("as interrupted"));
  bool wellFormed = false;
  const auto csv = parseCsv(readText(dir / "g.csv"), wellFormed);
  CHECK(wellFormed);
  REQUIRE(csv.size() == 8);
  for (std::size_t i = 1; i < csv.size(); ++i) {
    INFO(csv[i][0]);
    CHECK(csv[i].size() == csv[0].size());
    if (csv[i][0] == "a_first") {
      CHECK(csv[i][4] == "graded");
      CHECK(csv[i][2] == "4");
    } else {
      CHECK(csv[i][4] == "interrupted");
      CHECK_THAT(csv[i][5], Contains("interrupted (SIGINT)"));
      CHECK(csv[i][2].empty());  // no verdict: no score, never a 0 an import would record
      for (std::size_t k = 6; k < csv[i].size(); ++k) CHECK(csv[i][k].empty());
    }
  }
  CHECK(entriesOf(tmp.path.string()).empty());  // no /tmp/osclab-grade-*, no references.json
  CHECK(temporaryFiles(dir.path.string()).empty());
}

namespace {
/// The pids of `pid`'s children now.
std::vector<pid_t> childrenOf(pid_t pid) {
  std::vector<pid_t> pids;
  std::istringstream in(readText("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children"));
  for (long child = 0; in >> child;) pids.push_back(static_cast<pid_t>(child));
  return pids;
}

/// Whether `pid` (a child of the test) has ended; its exit code in `code` if so.
bool endedWith(pid_t pid, int& code) {
  int status = 0;
  const pid_t r = ::waitpid(pid, &status, WNOHANG);
  if (r != pid) return false;
  code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return true;
}
}  // namespace

TEST_CASE("a worker killed from outside while the solution runs: a grader error, not the student's crash",
          "[app][faults]") {
  TempDir dir;
  TempDir tmp;
  // hangs.lua's add never returns on the interruptible lab: its run's worker lives until killed.
  // Every worker found is killed, as the OOM killer would (one may end by itself between the
  // look and the kill; the endless one cannot), until osclab ends.
  const pid_t pid = startOsclab({"grade", kInterruptibleLab, fixture("subs/hangs.lua"), "--jobs", "1", "--json", dir / "r.json"},
                                tmp.path.string(), dir / "out.txt", dir / "err.txt");
  int code = -1;
  int killed = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);  // a hang guard
  while (!endedWith(pid, code) && std::chrono::steady_clock::now() < end) {
    for (pid_t worker : childrenOf(pid)) killed += ::kill(worker, SIGKILL) == 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (code == -1) code = exitCodeOf(pid);
  INFO(readText(dir / "out.txt") << readText(dir / "err.txt"));
  REQUIRE(killed > 0);
  CHECK(code == 3);
  CHECK_THAT(readText(dir / "out.txt"), Contains("not graded: grader error") && Contains("was killed from outside"));
  checkGraderErrorJson(dir / "r.json", "killed from outside (SIGKILL");
}

TEST_CASE("SIGTERM while one submission is graded: no verdict, a results.json that says not graded, exit 130",
          "[app][faults][interrupt]") {
  TempDir dir;
  TempDir tmp;
  // On the interruptible lab hangs.lua's grading cannot end by itself: once a worker exists, the
  // signal certainly finds it unfinished.
  const pid_t pid = startOsclab({"grade", kInterruptibleLab, fixture("subs/hangs.lua"), "--json", dir / "r.json", "--jobs", "1"},
                                tmp.path.string(), dir / "out.txt", dir / "err.txt");
  bool running = false;  // a worker exists: the runs have begun
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);  // a hang guard
  while (!running && std::chrono::steady_clock::now() < end) {
    running = !childrenOf(pid).empty();
    if (!running) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGTERM);
  const int code = exitCodeOf(pid);
  INFO(readText(dir / "out.txt") << readText(dir / "err.txt"));
  REQUIRE(running);
  CHECK(code == 130);
  CHECK_THAT(readText(dir / "err.txt"), Contains("interrupted (SIGTERM)"));
  CHECK_THAT(readText(dir / "out.txt"), !Contains("score:"));
  checkGraderErrorJson(dir / "r.json", "grading was interrupted (SIGTERM)");
  CHECK(entriesOf(tmp.path.string()).empty());
  CHECK(temporaryFiles(dir.path.string()).empty());
}

TEST_CASE("SIGINT during a practice run: stopped, no plot folder or temporary file left, exit 130",
          "[app][faults][interrupt]") {
  TempDir dir;
  TempDir tmp;
  // The interruptible lab's first run writes control.csv and its plot; its second, hangs.lua's
  // add, cannot end by itself. The CSV is the sign that the runs are under way, and the signal
  // certainly finds the second one still running.
  const pid_t pid = startOsclab({kInterruptibleLab, "--solution", fixture("subs/hangs.lua"), "--out", dir / "out"},
                                tmp.path.string(), dir / "out.txt", dir / "err.txt");
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);  // a hang guard
  bool started = false;
  int code = -1;
  while (!started && !endedWith(pid, code) && std::chrono::steady_clock::now() < end) {
    started = std::filesystem::exists(dir / "out/control_q.png");
    if (!started) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (code == -1) {
    ::kill(pid, SIGINT);
    code = exitCodeOf(pid);
  }
  INFO(readText(dir / "out.txt") << readText(dir / "err.txt"));
  REQUIRE(started);
  CHECK(code == 130);
  CHECK_THAT(readText(dir / "err.txt"), Contains("interrupted (SIGINT)"));
  CHECK_THAT(readText(dir / "out.txt"), !Contains("visible score"));
  CHECK(entriesOf(tmp.path.string()).empty());  // no osclab-plot-* folder
  CHECK(temporaryFiles(dir.path.string()).empty());
}

TEST_CASE("the command line: a bare solution after the lab, --jobs, a folder as the lab", "[app][errors]") {
  Result bare = runOsclab(kMiniLab + " my04.lua");
  CHECK(bare.code == 2);
  CHECK_THAT(bare.err, Contains("did you mean --solution my04.lua?"));
  CHECK_THAT(bare.out, !Contains("score"));  // nothing ran

  for (const std::string& value : {"abc", "0", "-3", "2.5", ""}) {
    INFO("'" << value << "'");
    Result jobs = runOsclab("grade " + kMiniLab + " " + kReference + " --jobs '" + value + "'");
    CHECK(jobs.code == 2);
    CHECK_THAT(jobs.err, Contains("--jobs: expected a whole number of at least 1, got '" + value + "'"));
  }
  Result many = runOsclab("grade " + kMiniLab + " " + kReference + " --jobs 1000");
  CHECK(many.code == 2);
  CHECK_THAT(many.err, Contains("--jobs: expected at most 256, got '1000'"));

  TempDir dir;
  writeText(dir / "labs/01_x.lua", "return 1\n");
  Result folder = runOsclab(".", dir.path.string());
  CHECK(folder.code == 2);
  CHECK_THAT(folder.err, Contains("'.' is a folder; expected a lab script") && Contains("osclab.lab{") &&
                             Contains("e.g. osclab labs/03_jacobian_transpose.lua") && Contains("labs/01_x.lua"));
  Result gradeFolder = runOsclab("grade . x.lua", dir.path.string());
  CHECK(gradeFolder.code == 2);
  CHECK_THAT(gradeFolder.err, Contains("is a folder; expected a lab script"));
}

TEST_CASE("one results.json or JUnit file beside a gradebook is a usage error, and a folder of them has one per student",
          "[app][grade][batch]") {
  TempDir dir;
  writeText(dir / "class/ann/a.lua", readText(kReference));
  writeText(dir / "class/ben.lua", readText(fixture("subs/missing_scale.lua")));
  writeText(dir / "class/cid/c.lua", readText(fixture("subs/syntax_error.lua")));
  Result json = runOsclab("grade " + kMiniLab + " " + (dir / "class") + " --gradebook " + (dir / "g.csv") +
                          " --json " + (dir / "r.json"));
  CHECK(json.code == 2);
  CHECK_THAT(json.err, Contains("--json '" + (dir / "r.json") + "'") && Contains("--json-dir DIR"));
  Result junit = runOsclab("grade " + kMiniLab + " " + (dir / "class") + " --gradebook " + (dir / "g.csv") +
                           " --junit " + (dir / "j.xml"));
  CHECK(junit.code == 2);
  CHECK_THAT(junit.err, Contains("--junit-dir DIR"));
  Result alone = runOsclab("grade " + kMiniLab + " " + kReference + " --json-dir " + (dir / "r"));
  CHECK(alone.code == 2);
  CHECK_THAT(alone.err, Contains("--json-dir") && Contains("--json FILE"));

  Result r = runOsclab("grade " + kMiniLab + " " + (dir / "class") + " --gradebook " + (dir / "g.csv") + " --json-dir " +
                       (dir / "results") + " --junit-dir " + (dir / "junit") + " --no-progress --jobs 2");
  INFO(r.out << r.err);
  CHECK(r.code == 0);
  bool wellFormed = false;
  const auto csv = parseCsv(readText(dir / "g.csv"), wellFormed);
  REQUIRE(csv.size() == 4);
  for (std::size_t i = 1; i < csv.size(); ++i) {
    INFO(csv[i][0]);
    const auto j = nlohmann::json::parse(readText(dir / ("results/" + csv[i][0] + ".json")));
    CHECK(j["score"].get<double>() == std::stod(csv[i][2]));  // the same grade as its gradebook row
    CHECK(j["extra_data"]["status"] == csv[i][4]);
    CHECK_THAT(readText(dir / ("junit/" + csv[i][0] + ".xml")), Contains("<testsuites"));
    CHECK(strictXmlProblem(readText(dir / ("junit/" + csv[i][0] + ".xml"))) == "");
  }
  CHECK(csv[1][4] == "graded");
  CHECK(csv[2][4] == "runtime_error");  // ben: scale is missing
  CHECK(csv[3][4] == "syntax_error");
}
