// The `osclab` command: practice runs of a lab, grading, Gradescope bundles, new-lab skeletons.
//
//   osclab LAB.lua [--solution FILE] [--out DIR] [lab arguments]
//   osclab grade LAB.lua SUBMISSION [--json FILE] [--junit FILE] [--out DIR]
//   osclab grade LAB.lua FOLDER --gradebook grades.csv [--jobs N]
//   osclab gradescope LAB.lua [-o autograder.zip]
//   osclab new-lab NAME [--dir DIR] [--title TITLE]
//
// Exit codes: 0 done (every check passed), 1 a check failed, 2 bad usage or a script error.
// Start-up does no engine work: --help and --version return before anything is loaded.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "app/new_lab.hpp"
#include "engine/recording.hpp"
#include "grader/gradescope.hpp"
#include "grader/grading.hpp"
#include "grader/lab.hpp"
#include "grader/practice.hpp"

namespace fs = std::filesystem;
using namespace osclab;
using namespace osclab::grader;

namespace {

constexpr int kDone = 0, kChecksFailed = 1, kUsage = 2;

const char* kHelp = R"(osclab: operational space control labs over a Simbody plant, scripted in Lua

usage:
  osclab LAB.lua [--solution FILE] [--out DIR] [lab arguments]
      Practice run: runs every experiment of the lab with your solution (or, without
      --solution, the lab's reference solution), prints a table of their metrics and the
      visible checks with their points, and writes plots and CSVs to out/<lab id>/.
      Lab arguments are words after the lab (key=value reaches the script as
      osclab.args.key); put them after -- if they start with '-'.
  osclab grade LAB.lua SUBMISSION [--json FILE] [--junit FILE] [--out DIR]
      Grades a solution file (or a folder holding one) on every check, hidden ones included;
      --json writes Gradescope's results.json, --junit JUnit XML.
  osclab grade LAB.lua FOLDER --gradebook grades.csv [--jobs N]
      Grades each submission in FOLDER (each subfolder, and each .lua file, is one student),
      N at a time, and writes one gradebook row per student.
  osclab gradescope LAB.lua [-o autograder.zip]
      Writes a Gradescope autograder (setup.sh, run_autograder, osclab's sources, the lab).
  osclab new-lab NAME [--dir DIR] [--title TITLE]
      Writes a working skeleton: labs/NAME.lua, docs/labs/NAME.md, starters/NAME.lua,
      solutions/NAME.lua.
  osclab --help | --version

exit codes:
  0  done: every check that ran passed
  1  some check failed (or an experiment failed)
  2  bad usage, or an error in the lab script

Writing labs: docs/authoring.md. The Lua API: docs/lua_api.md. Grading: docs/grading.md.
)";

bool colourOut() { return isatty(STDOUT_FILENO) && !std::getenv("NO_COLOR"); }

int usageError(const std::string& command, const std::string& message) {
  std::cerr << command << ": " << message << "\nRun '" << command << " --help' for usage.\n";
  return kUsage;
}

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

int practiceCommand(const std::vector<std::string>& args) {
  std::string lab, solution, out;
  std::vector<std::string> labArgs;
  bool rest = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (rest) { labArgs.push_back(a); continue; }
    auto value = [&](const std::string& name, std::string& into) -> bool {
      if (a == name) {
        if (i + 1 >= args.size() || args[i + 1].empty() || args[i + 1][0] == '-') {
          std::cerr << "osclab: " << name << ": expected " << (name == "--out" ? "a folder" : "a file")
                    << " after it, found " << (i + 1 >= args.size() ? "nothing" : "'" + args[i + 1] + "'")
                    << "\nRun 'osclab --help' for usage.\n";
          return false;
        }
        into = args[++i];
        return true;
      }
      into = a.substr(name.size() + 1);
      return true;
    };
    if (a == "--") {
      rest = true;
    } else if (a == "--solution" || a.rfind("--solution=", 0) == 0) {
      if (!value("--solution", solution)) return kUsage;
    } else if (a == "--out" || a.rfind("--out=", 0) == 0) {
      if (!value("--out", out)) return kUsage;
    } else if (!a.empty() && a[0] == '-' && a != "-") {
      return usageError("osclab", "unknown option '" + a +
                                      "' (expected --solution FILE, --out DIR, --help or --version; lab arguments "
                                      "that start with '-' go after --)");
    } else if (lab.empty()) {
      lab = a;
    } else {
      labArgs.push_back(a);
    }
  }
  if (lab.empty()) return usageError("osclab", "expected a lab script (LAB.lua), found none");
  std::error_code ec;
  if (!fs::exists(lab, ec)) {
    std::string hint;
    for (const char* c : {"grade", "gradescope", "new-lab"}) {
      const std::string cmd = c;
      if (lab.size() + 1 >= cmd.size() && lab.size() <= cmd.size() + 1 && lab[0] == cmd[0] && lab.find('.') == std::string::npos)
        hint = " (did you mean 'osclab " + cmd + "'?)";
    }
    return usageError("osclab", "expected a lab script (LAB.lua), found no file '" + lab + "'" + hint);
  }
  std::unique_ptr<Lab> loaded;
  try {
    loaded = Lab::load(lab, labArgs);
  } catch (const LabError& e) {
    std::cerr << e.what() << "\n";
    return kUsage;
  }
  PracticeOptions o;
  o.solution = solution;
  o.outputDirectory = out;
  o.colour = colourOut();
  return practiceRun(*loaded, o, std::cout, std::cerr);
}

// ---- osclab grade --------------------------------------------------------------------------------

int gradeCommand(int argc, char** argv) {
  CLI::App app{"Grade a submission (or, with --gradebook, a folder of them) on every check of a lab.",
               "osclab grade"};
  std::string labPath, submission, json, junit, gradebook, out;
  int jobs = 1;
  bool noProgress = false;
  app.add_option("LAB.lua", labPath, "The lab script")->required();
  app.add_option("SUBMISSION", submission, "A solution file, a folder holding one, or (with --gradebook) a folder of submissions")
      ->required();
  app.add_option("--json", json, "Write Gradescope's results.json to FILE");
  app.add_option("--junit", junit, "Write JUnit XML to FILE");
  app.add_option("--out", out, "Folder for the lab's output files (default out/<lab id>)");
  app.add_option("--gradebook", gradebook, "Grade every submission in SUBMISSION and write one CSV row per student");
  app.add_option("--jobs,-j", jobs, "Submissions graded at the same time (with --gradebook)")->check(CLI::Range(1, 256));
  app.add_flag("--no-progress", noProgress, "No progress bar or lines on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usageError("osclab grade", e.what());
  }

  std::unique_ptr<Lab> lab;
  try {
    lab = Lab::load(labPath);
  } catch (const LabError& e) {
    std::cerr << e.what() << "\n";
    if (!json.empty()) writeOutput(json, failureResultsJson(std::string("the lab script failed to load: ") + e.what()));
    return kUsage;
  }
  const std::string outDir = out.empty() ? "out/" + lab->id : out;

  if (!gradebook.empty()) {
    std::error_code ec;
    if (!fs::is_directory(submission, ec))
      return usageError("osclab grade", "--gradebook: expected SUBMISSION to be a folder of submissions, found " +
                                            std::string(fs::exists(submission, ec) ? "a file" : "nothing") + " at '" +
                                            submission + "'");
    BatchOptions b;
    b.jobs = jobs;
    b.gradebook = gradebook;
    b.outputDirectory = outDir;
    b.progress = !noProgress;
    const fs::path parent = fs::path(gradebook).parent_path();
    if (!parent.empty()) fs::create_directories(parent);
    auto rows = gradeBatch(*lab, submission, b);
    int graded = 0;
    for (const auto& r : rows) graded += r.status == "graded";
    std::cout << "graded " << graded << " of " << rows.size() << " submissions";
    if (graded < static_cast<int>(rows.size())) std::cout << " (the others' rows say why)";
    std::cout << "\ngradebook: " << displayPath(gradebook) << "\n";
    return kDone;
  }

  GradeReport report;
  int code = kDone;
  std::string file;
  try {
    file = findSolutionFile(*lab, submission);
  } catch (const std::exception& e) {
    report = ungradedReport(*lab, displayPath(submission), e.what());
    std::error_code ec;
    code = fs::exists(submission, ec) ? kChecksFailed : kUsage;
  }
  if (!file.empty()) {
    Solution s{file, fs::path(file).filename().string(), false};
    report = gradeSubmission(*lab, s, computeReferences(*lab, outDir), outDir);
    report.submission = displayPath(file);
    code = report.fullMarks() ? kDone : kChecksFailed;
  }
  std::cout << textReport(report, colourOut());
  if (!json.empty()) {
    writeOutput(json, resultsJson(report));
    std::cout << "results.json: " << displayPath(json) << "\n";
  }
  if (!junit.empty()) {
    writeOutput(junit, junitXml(report));
    std::cout << "JUnit XML: " << displayPath(junit) << "\n";
  }
  return code;
}

// ---- osclab gradescope ----------------------------------------------------------------------------

int gradescopeCommand(int argc, char** argv) {
  CLI::App app{"Write a Gradescope autograder zip for a lab.", "osclab gradescope"};
  std::string labPath, zip;
  app.add_option("LAB.lua", labPath, "The lab script")->required();
  app.add_option("-o,--output", zip, "The zip to write (default out/<lab id>/autograder.zip)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usageError("osclab gradescope", e.what());
  }
  std::unique_ptr<Lab> lab;
  try {
    lab = Lab::load(labPath);
  } catch (const LabError& e) {
    std::cerr << e.what() << "\n";
    return kUsage;
  }
  if (zip.empty()) zip = "out/" + lab->id + "/autograder.zip";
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

int newLabCommand(int argc, char** argv) {
  CLI::App app{"Write a working skeleton of a new lab (script, handout, starter, reference solution).",
               "osclab new-lab"};
  std::string name, dir = ".", title;
  app.add_option("NAME", name, "The lab's id, e.g. 09_impedance")->required();
  app.add_option("--dir", dir, "The course folder to write into (default: the current folder)");
  app.add_option("--title", title, "The lab's title (default: Lab NAME)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usageError("osclab new-lab", e.what());
  }
  if (title.empty()) title = "Lab " + name;
  try {
    auto files = app::writeLabSkeleton(dir, name, title);
    std::cout << "new lab '" << name << "':\n";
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
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::cerr << "osclab: expected a lab script or a command\n\n" << kHelp;
    return kUsage;
  }
  const std::string& first = args[0];
  if (first == "--help" || first == "-h" || first == "help") {
    std::cout << kHelp;
    return kDone;
  }
  if (first == "--version" || first == "-V") {
    std::cout << "osclab " << OSCLAB_VERSION << "\n";
    return kDone;
  }
  if (first == "grade") return gradeCommand(argc - 1, argv + 1);
  if (first == "gradescope") return gradescopeCommand(argc - 1, argv + 1);
  if (first == "new-lab") return newLabCommand(argc - 1, argv + 1);
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::cout << kHelp;
      return kDone;
    }
  return practiceCommand(args);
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
