// `osclab-core`: the full `osclab` program (practice runs of a lab, grading, Gradescope bundles,
// new-lab skeletons). Users run the front end `osclab` (front_end.cpp), which answers --help,
// --version and bad command lines itself and executes this program for everything else, with
// the same arguments; the command line is parsed by the same code here (command_line.cpp).
//
//   osclab LAB.lua [--solution FILE] [--out DIR] [lab arguments]
//   osclab grade LAB.lua SUBMISSION [--json FILE] [--junit FILE] [--out DIR] [--jobs N]
//   osclab grade LAB.lua FOLDER --gradebook grades.csv [--jobs N]
//   osclab gradescope LAB.lua [-o autograder.zip]
//   osclab new-lab NAME [--dir DIR] [--title TITLE]
//   osclab mutants LAB.lua [--solution FILE] [--jobs N] [--json FILE] [--min-score S]
//   osclab repl [--out DIR]
//
// Exit codes (command_line.hpp): 0 done (every check passed), 1 a check failed, 2 bad usage or
// a script error, 3 a grader error (not graded because the lab or the grader failed), 130
// interrupted.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <iostream>
#include <string>
#include <variant>
#include <vector>

#include "app/command_line.hpp"
#include "app/new_lab.hpp"
#include "app/repl.hpp"
#include "engine/recording.hpp"
#include "grader/grading/gradescope.hpp"
#include "grader/grading/grading.hpp"
#include "grader/sandbox/interrupt.hpp"
#include "grader/lab/lab.hpp"
#include "grader/mutation/mutation_analysis.hpp"
#include "grader/practice/practice.hpp"
#include "lua_bindings/osclab_lua.hpp"
#include "report/animation.hpp"

namespace fs = std::filesystem;
using namespace osclab;
using namespace osclab::app;
using namespace osclab::grader;

static_assert(kInterrupted == kInterruptedExitCode && kGraderError == kPracticeGraderError,
              "the command's exit codes are the grader's");

namespace {

/// The folder every temporary file of this command and its processes goes into: $TMPDIR is
/// pointed at it (gnuplot's folders, a batch's reference results, ...), and it is removed with
/// everything in it when the command ends, however it ends short of SIGKILL.
class TemporaryRoot {
 public:
  TemporaryRoot() {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/osclab-XXXXXX";
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (!::mkdtemp(buf.data()))
      throw std::runtime_error("cannot create a temporary folder from '" + pattern + "': " + std::strerror(errno));
    path_ = buf.data();
    ::setenv("TMPDIR", path_.c_str(), 1);
  }
  ~TemporaryRoot() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TemporaryRoot(const TemporaryRoot&) = delete;
  TemporaryRoot& operator=(const TemporaryRoot&) = delete;

 private:
  std::string path_;
};

/// Says that a file cannot be written before anything ran: exit code kGraderError.
int outputProblem(const std::string& command, const std::string& option, const std::string& message) {
  std::cerr << command << ": grader error: " << option << ": " << message << "; nothing was run\n";
  return kGraderError;
}

bool colourOut() { return isatty(STDOUT_FILENO) && !std::getenv("NO_COLOR"); }

void writeOutput(const std::string& path, const std::string& content) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  writeFileAtomically(path, content);
}

std::string sourceDir() {
  if (const char* env = std::getenv("OSCLAB_SOURCE_DIR")) return env;
  std::error_code ec;
  if (fs::exists(fs::path(OSCLAB_SOURCE_DIR) / "CMakeLists.txt", ec)) return OSCLAB_SOURCE_DIR;
  return OSCLAB_INSTALLED_SOURCE_DIR;
}

// ---- osclab LAB.lua ---------------------------------------------------------------------------

int run(const PracticeCommand& c) {
  std::unique_ptr<Lab> loaded;
  // A scratch script's own runs, for --view (a lab's runs are captured by its workers instead).
  report::Capture scratchRuns;
  if (c.view)
    lua::setSimulationObserver([&scratchRuns](const lua::LuaResult& r) { scratchRuns.add(r.plant, r.result, r.label); });
  try {
    loaded = Lab::load(c.lab, c.labArgs, c.out);
    lua::setSimulationObserver({});
  } catch (const ScratchScript&) {
    // A script with no lab in it (an example, an exploration) has run: that was all of it, but
    // for showing its runs.
    lua::setSimulationObserver({});
    std::fflush(stdout);
    if (c.view) {
      const std::string name = fs::path(c.lab).stem().string();
      playInView(report::viewRunsOf(name, scratchRuns.take()), c.viewSpeed,
                 "what the script wrote is in " + (c.out.empty() ? "out/" + name : c.out) + "/", std::cout, std::cerr);
    }
    return kDone;
  } catch (const LabError& e) {
    lua::setSimulationObserver({});
    std::cerr << e.what() << "\n";
    return kUsage;
  }
  const std::string outDir = c.out.empty() ? "out/" + loaded->id : c.out;
  try {
    checkOutputFolder(outDir);  // plots and CSVs go there: a folder we cannot write is found before any run
  } catch (const std::exception& e) {
    return outputProblem("osclab", c.out.empty() ? "the output folder" : "--out", e.what());
  }
  PracticeOptions o;
  o.solution = c.solution;
  o.outputDirectory = c.out;
  o.colour = colourOut();
  o.report = !c.noReport;
  o.verbose = c.verbose;
  o.view = c.view;
  o.viewSpeed = c.viewSpeed;
  return practiceRun(*loaded, o, std::cout, std::cerr);
}

// ---- osclab repl ---------------------------------------------------------------------------------

int run(const ReplCommand& c) {
  ::signal(SIGINT, SIG_DFL);  // Ctrl-C leaves the prompt (there are no workers to stop)
  ::signal(SIGTERM, SIG_DFL);
  ReplOptions o;
  o.outputDirectory = c.out;
  o.interactive = isatty(STDIN_FILENO) != 0;
  return runRepl(o, stdin, std::cerr);
}

// ---- osclab grade --------------------------------------------------------------------------------

/// Checks, before any run, that every file `c` names can be written (their folders created).
/// On a problem: says so, writes a results.json saying the grader failed if --json can be, and
/// returns kGraderError.
std::optional<int> checkOutputs(const GradeCommand& c) {
  std::vector<std::pair<std::string, std::string>> files = {{"--json", c.json}, {"--junit", c.junit}, {"--gradebook", c.gradebook}};
  std::vector<std::pair<std::string, std::string>> folders = {{"--json-dir", c.jsonDir}, {"--junit-dir", c.junitDir}, {"--out", c.out}};
  std::string option, problem;
  bool jsonWritable = false;
  for (const auto& [name, path] : files) {
    if (path.empty()) continue;
    try {
      checkOutputFile(path);
      if (name == "--json") jsonWritable = true;
    } catch (const std::exception& e) {
      if (problem.empty()) option = name, problem = e.what();
    }
  }
  for (const auto& [name, path] : folders) {
    if (path.empty()) continue;
    try {
      checkOutputFolder(path);
    } catch (const std::exception& e) {
      if (problem.empty()) option = name, problem = e.what();
    }
  }
  if (problem.empty()) return std::nullopt;
  if (jsonWritable) {
    try {
      writeFileAtomically(c.json, failureResultsJson(option + ": " + problem));
    } catch (const std::exception&) {
    }
  }
  return outputProblem("osclab grade", option, problem);
}

int gradeClass(const Lab& lab, const GradeCommand& c, const std::string& outDir) {
  std::error_code ec;
  if (!fs::is_directory(c.submission, ec))
    return usageError("osclab grade", "--gradebook: expected SUBMISSION to be a folder of submissions, found " +
                                          std::string(fs::exists(c.submission, ec) ? "a file" : "nothing") + " at '" +
                                          c.submission + "'");
  BatchOptions b;
  b.jobs = c.jobs > 0 ? c.jobs : 1;
  b.gradebook = c.gradebook;
  b.jsonDirectory = c.jsonDir;
  b.junitDirectory = c.junitDir;
  b.outputDirectory = outDir;
  b.progress = !c.noProgress;
  std::vector<BatchRow> rows;
  try {
    rows = gradeBatch(lab, c.submission, b);
  } catch (const WriteError& e) {  // its message says exactly which files were written
    std::cerr << "osclab grade: grader error: " << e.what() << "\n";
    return kGraderError;
  } catch (const std::exception& e) {
    std::cerr << "osclab grade: grader error: " << e.what() << "; no gradebook was written\n";
    return kGraderError;
  }
  std::map<std::string, int> count;
  for (const auto& r : rows) ++count[r.status];
  const int notFinished = count["interrupted"], graderErrors = count["grader_error"];
  const int finished = static_cast<int>(rows.size()) - notFinished;
  std::cout << "graded " << finished - graderErrors - count["not_graded"] << " of " << rows.size() << " submissions";
  if (finished - graderErrors - count["not_graded"] < static_cast<int>(rows.size())) std::cout << " (the others' rows say why)";
  std::cout << "\ngradebook: " << displayPath(c.gradebook) << "\n";
  if (!c.jsonDir.empty()) std::cout << "results.json per student: " << displayPath(c.jsonDir) << "/<student>.json\n";
  if (!c.junitDir.empty()) std::cout << "JUnit XML per student: " << displayPath(c.junitDir) << "/<student>.xml\n";
  if (const int sig = interruptSignal()) {
    std::cerr << "osclab grade: interrupted (" << interruptSignalName(sig) << "): " << finished << " of " << rows.size()
              << " submissions finished; the gradebook lists the other " << notFinished << " as interrupted\n";
    return kInterrupted;
  }
  if (graderErrors > 0) {
    std::cerr << "osclab grade: grader error: " << graderErrors << " submission" << (graderErrors > 1 ? "s were" : " was")
              << " not graded because the lab or the grader failed (status grader_error; the reason column says what)\n";
    return kGraderError;
  }
  return kDone;
}

int run(const GradeCommand& c) {
  std::unique_ptr<Lab> lab;
  try {
    lab = Lab::load(c.lab);
  } catch (const LabError& e) {
    std::cerr << e.what() << "\n";
    if (!c.json.empty()) writeOutput(c.json, failureResultsJson(std::string("the lab script failed to load: ") + e.what()));
    return kUsage;
  }
  const std::string outDir = c.out.empty() ? "out/" + lab->id : c.out;
  if (auto code = checkOutputs(c)) return *code;
  if (!c.gradebook.empty()) return gradeClass(*lab, c, outDir);

  // jobs 0: one run per core. A submission refused for what it holds (a link, a FIFO) lost its
  // points (1); one that does not exist is bad usage (2).
  // --out: report.html there too (unless --no-report), with the visible checks' runs animated.
  const bool page = !c.out.empty() && !c.noReport;
  const GradeReport report = gradeOneSubmission(*lab, c.submission, computeReferences(*lab, outDir), outDir, c.jobs, page);
  std::error_code ec;
  const bool exists = fs::symlink_status(c.submission, ec).type() != fs::file_type::not_found;
  const int code = report.graderError ? kGraderError : report.fullMarks() ? kDone : exists ? kChecksFailed : kUsage;
  if (const int sig = interruptSignal()) {
    // No verdict. A results.json saying so, for a Gradescope run stopped by its own timeout.
    const std::string why = std::string("grading was interrupted (") + interruptSignalName(sig) + ") before it finished";
    if (!c.json.empty()) {
      try {
        writeFileAtomically(c.json, failureResultsJson(why));
      } catch (const std::exception&) {
      }
    }
    std::cerr << "osclab grade: interrupted (" << interruptSignalName(sig) << "): the runs were stopped; no verdict"
              << (c.json.empty() ? "" : "; results.json says not graded") << "\n";
    return kInterrupted;
  }
  std::cout << textReport(report, colourOut());
  // The reports are written whole, all or none.
  std::vector<std::pair<std::string, std::string>> files;
  if (!c.json.empty()) files.emplace_back(c.json, resultsJson(report));
  if (!c.junit.empty()) files.emplace_back(c.junit, junitXml(report));
  std::string pageProblem;
  if (page) {
    // Drawn in its own protection: the page is a view of the verdict, never a reason to lose it.
    try {
      files.emplace_back((fs::path(outDir) / "report.html").string(), report::renderHtml(gradePage(*lab, report, outDir)));
    } catch (const std::exception& e) {
      pageProblem = e.what();
    }
  }
  try {
    writeFilesWhole(files);
  } catch (const std::exception& e) {
    std::cerr << "osclab grade: grader error: " << e.what() << "\n";  // WriteError: says what was written
    if (!c.json.empty()) {
      try {  // a shorter results.json, saying the grader failed, may still fit
        writeFileAtomically(c.json, failureResultsJson(std::string("the results could not be written: ") + e.what()));
        std::cerr << "osclab grade: written instead: " << displayPath(c.json) << ", a short results.json saying the "
                  << "grader failed\n";
      } catch (const std::exception&) {
      }
    }
    return kGraderError;
  }
  if (!c.json.empty()) std::cout << "results.json: " << displayPath(c.json) << "\n";
  if (!c.junit.empty()) std::cout << "JUnit XML: " << displayPath(c.junit) << "\n";
  if (page && pageProblem.empty()) std::cout << "report: " << displayPath((fs::path(outDir) / "report.html").string()) << "\n";
  if (!pageProblem.empty())
    std::cerr << "osclab grade: report.html was left out (the page could not be drawn: " << pageProblem
              << "); the verdict and the other reports are complete\n";
  if (report.graderError)
    std::cerr << "osclab grade: grader error: the submission was not graded because the lab or the grader failed: "
              << report.problem << "\n";
  return code;
}

// The lab at `path`, or nullptr after printing why it failed to load (a usage error).
std::unique_ptr<Lab> loadLabOrSay(const std::string& path) {
  try {
    return Lab::load(path);
  } catch (const LabError& e) {
    std::cerr << e.what() << "\n";
    return nullptr;
  }
}

// ---- osclab gradescope ----------------------------------------------------------------------------

int run(const GradescopeCommand& c) {
  std::unique_ptr<Lab> lab = loadLabOrSay(c.lab);
  if (!lab) return kUsage;
  const std::string zip = c.zip.empty() ? "out/" + lab->id + "/autograder.zip" : c.zip;
  try {
    const fs::path parent = fs::path(zip).parent_path();
    if (!parent.empty()) fs::create_directories(parent);
    auto names = writeGradescopeZip(*lab, sourceDir(), zip);
    std::size_t courseFiles = 0;
    for (const auto& n : names) courseFiles += n.rfind("course/", 0) == 0;
    std::cout << "autograder: " << displayPath(zip) << " (" << names.size() << " files: setup.sh, run_autograder, "
              << courseFiles << " lab files, osclab's sources)\n"
              << "Upload it as the assignment's autograder on Gradescope (Configure Autograder > Zip file upload).\n";
  } catch (const std::exception& e) {
    std::cerr << "osclab gradescope: " << e.what() << "\n";
    return kUsage;
  }
  return kDone;
}

// ---- osclab new-lab --------------------------------------------------------------------------------

int run(const NewLabCommand& c) {
  try {
    auto files = app::writeLabSkeleton(c.dir, c.name, c.title);
    std::cout << "new lab '" << c.name << "':\n";
    for (const auto& f : files) std::cout << "  " << displayPath(f) << "\n";
    std::cout << "next:\n  osclab " << displayPath(files[0]) << "                 # the reference passes\n"
              << "  osclab grade " << displayPath(files[0]) << " " << displayPath(files[2]) << "   # the starter gets 0\n"
              << "then edit the four files (docs/authoring.md).\n";
  } catch (const std::invalid_argument& e) {
    return usageError("osclab new-lab", e.what());
  } catch (const std::exception& e) {
    std::cerr << "osclab new-lab: " << e.what() << "\n";
    return kUsage;
  }
  return kDone;
}

// ---- osclab mutants ----------------------------------------------------------------------------------

int run(const MutantsCommand& c) {
  std::unique_ptr<Lab> lab = loadLabOrSay(c.lab);
  if (!lab) return kUsage;
  if (!c.json.empty()) {
    try {
      checkOutputFile(c.json);  // before the minutes of grading, not after
    } catch (const std::exception& e) {
      return outputProblem("osclab mutants", "--json", e.what());
    }
  }
  MutationOptions o;
  o.solution = c.solution;
  o.jobs = c.jobs > 0 ? c.jobs : defaultGradingJobs();
  o.progress = !c.noProgress && isatty(STDERR_FILENO);
  MutationReport report;
  try {
    report = analyseMutants(*lab, o);
  } catch (const MutationSetupError& e) {
    std::cerr << "osclab mutants: " << e.what() << "\n";
    return kUsage;
  } catch (const std::exception& e) {
    if (const int sig = interruptSignal()) {
      std::cerr << "osclab mutants: interrupted (" << interruptSignalName(sig) << "); no report\n";
      return kInterrupted;
    }
    std::cerr << "osclab mutants: grader error: " << e.what() << "\n";
    return kGraderError;
  }
  if (const int sig = interruptSignal()) {
    std::cerr << "osclab mutants: interrupted (" << interruptSignalName(sig) << "); no report\n";
    return kInterrupted;
  }
  std::cout << mutationTextReport(report);
  const std::size_t graded = report.results.size() + 1;
  std::printf("graded %zu mutants and the solution in %.1f s (%.2f s each, %d at a time)\n", report.results.size(),
              report.seconds, report.seconds * report.jobs / double(graded), report.jobs);
  std::fflush(stdout);
  if (!c.json.empty()) {
    try {
      writeFilesWhole({{c.json, mutationJson(report)}});
    } catch (const std::exception& e) {
      std::cerr << "osclab mutants: grader error: " << e.what() << "; the report was not saved\n";
      return kGraderError;
    }
    std::cout << "JSON: " << displayPath(c.json) << "\n";
  }
  if (report.total.errors > 0) {
    std::cerr << "osclab mutants: grader error: " << report.total.errors
              << " mutant(s) could not be graded because the lab or the grader failed (listed above as not graded)\n";
    return kGraderError;
  }
  if (c.minScore >= 0 && report.total.percent() < c.minScore - 1e-9) {
    std::cerr << "osclab mutants: the mutation score " << report.total.percent() << " % is below --min-score "
              << c.minScore << " %\n";
    return kChecksFailed;
  }
  return kDone;
}

int run(int argc, char** argv) {
  const ParsedCommandLine parsed = parseCommandLine(argc, argv);
  if (!parsed.command) return parsed.exitCode;
  // A write past a file-size limit fails with EFBIG (reported as a write error) instead of
  // killing osclab with SIGXFSZ halfway through a file.
  ::signal(SIGXFSZ, SIG_IGN);
  installInterruptHandlers();
  std::optional<TemporaryRoot> temporaries;
  if (std::holds_alternative<PracticeCommand>(*parsed.command) || std::holds_alternative<GradeCommand>(*parsed.command) ||
      std::holds_alternative<MutantsCommand>(*parsed.command))
    temporaries.emplace();
  return std::visit([](const auto& command) { return run(command); }, *parsed.command);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "osclab: grader error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "osclab: grader error: unexpected error\n";
  }
  return kGraderError;
}
