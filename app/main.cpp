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
//
// Exit codes: 0 done (every check passed), 1 a check failed, 2 bad usage or a script error.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <variant>
#include <vector>

#include "app/command_line.hpp"
#include "app/new_lab.hpp"
#include "engine/recording.hpp"
#include "grader/gradescope.hpp"
#include "grader/grading.hpp"
#include "grader/lab.hpp"
#include "grader/practice.hpp"

namespace fs = std::filesystem;
using namespace osclab;
using namespace osclab::app;
using namespace osclab::grader;

namespace {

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
  try {
    loaded = Lab::load(c.lab, c.labArgs);
  } catch (const LabError& e) {
    std::cerr << e.what() << "\n";
    return kUsage;
  }
  PracticeOptions o;
  o.solution = c.solution;
  o.outputDirectory = c.out;
  o.colour = colourOut();
  return practiceRun(*loaded, o, std::cout, std::cerr);
}

// ---- osclab grade --------------------------------------------------------------------------------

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

  if (!c.gradebook.empty()) {
    std::error_code ec;
    if (!fs::is_directory(c.submission, ec))
      return usageError("osclab grade", "--gradebook: expected SUBMISSION to be a folder of submissions, found " +
                                            std::string(fs::exists(c.submission, ec) ? "a file" : "nothing") + " at '" +
                                            c.submission + "'");
    BatchOptions b;
    b.jobs = c.jobs > 0 ? c.jobs : 1;
    b.gradebook = c.gradebook;
    b.outputDirectory = outDir;
    b.progress = !c.noProgress;
    const fs::path parent = fs::path(c.gradebook).parent_path();
    if (!parent.empty()) fs::create_directories(parent);
    auto rows = gradeBatch(*lab, c.submission, b);
    int graded = 0;
    for (const auto& r : rows) graded += r.status == "graded";
    std::cout << "graded " << graded << " of " << rows.size() << " submissions";
    if (graded < static_cast<int>(rows.size())) std::cout << " (the others' rows say why)";
    std::cout << "\ngradebook: " << displayPath(c.gradebook) << "\n";
    return kDone;
  }

  GradeReport report;
  int code = kDone;
  std::string file;
  try {
    file = findSolutionFile(*lab, c.submission);
  } catch (const std::exception& e) {
    report = ungradedReport(*lab, displayPath(c.submission), e.what());
    std::error_code ec;
    code = fs::exists(c.submission, ec) ? kChecksFailed : kUsage;
  }
  if (!file.empty()) {
    Solution s{file, fs::path(file).filename().string(), false};
    report = gradeSubmission(*lab, s, computeReferences(*lab, outDir), outDir, c.jobs);  // 0: one per core
    report.submission = displayPath(file);
    code = report.fullMarks() ? kDone : kChecksFailed;
  }
  std::cout << textReport(report, colourOut());
  if (!c.json.empty()) {
    writeOutput(c.json, resultsJson(report));
    std::cout << "results.json: " << displayPath(c.json) << "\n";
  }
  if (!c.junit.empty()) {
    writeOutput(c.junit, junitXml(report));
    std::cout << "JUnit XML: " << displayPath(c.junit) << "\n";
  }
  return code;
}

// ---- osclab gradescope ----------------------------------------------------------------------------

int run(const GradescopeCommand& c) {
  std::unique_ptr<Lab> lab;
  try {
    lab = Lab::load(c.lab);
  } catch (const LabError& e) {
    std::cerr << e.what() << "\n";
    return kUsage;
  }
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

int run(int argc, char** argv) {
  const ParsedCommandLine parsed = parseCommandLine(argc, argv);
  if (!parsed.command) return parsed.exitCode;
  return std::visit([](const auto& command) { return run(command); }, *parsed.command);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "osclab: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "osclab: unexpected error\n";
  }
  return kUsage;
}
