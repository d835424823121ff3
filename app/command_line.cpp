// The `osclab` command line (see command_line.hpp): engine-free, linked into the front end and
// the core alike, so both print the same help and the same usage errors.
#include "app/command_line.hpp"

#include <CLI/CLI.hpp>
#include <unistd.h>
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

namespace fs = std::filesystem;

namespace osclab::app {

namespace {

const char* kHelp = R"(osclab: operational space control labs over a Simbody plant, scripted in Lua

usage:
  osclab LAB.lua [--solution FILE] [--out DIR] [--no-report] [--verbose] [--view [--view-speed X]] [lab arguments]
      Practice run: runs every experiment of the lab with your solution (or, without
      --solution, the lab's reference solution), prints a table of their metrics and the
      visible checks with their points, and writes plots, CSVs and report.html (one page
      with all of it and an animation of every run; --no-report: none) to out/<lab id>/.
      --verbose adds the lab's own traceback to an error in the lab's code.
      --view then plays the runs in Simbody's visualizer window (X times real time).
      Lab arguments are words after the lab (key=value reaches the script as
      osclab.args.key); put them after -- if they start with '-'.
  osclab grade LAB.lua SUBMISSION [--json FILE] [--junit FILE] [--out DIR] [--no-report] [--jobs N]
      Grades a solution file (or a folder holding one) on every check, hidden ones included,
      N runs at a time (default: one per core); --json writes Gradescope's results.json,
      --junit JUnit XML; with --out, DIR/report.html (the verdicts and the visible checks'
      runs animated; --no-report: none).
  osclab grade LAB.lua FOLDER --gradebook grades.csv [--json-dir DIR] [--junit-dir DIR] [--jobs N]
      Grades each submission in FOLDER (each subfolder, and each .lua file, is one student),
      N at a time, and writes one gradebook row per student; --json-dir and --junit-dir
      write each student's results.json (DIR/<student>.json) and JUnit XML (DIR/<student>.xml).
  osclab gradescope LAB.lua [-o autograder.zip]
      Writes a Gradescope autograder (setup.sh, run_autograder, osclab's sources, the lab).
  osclab new-lab NAME [--dir DIR] [--title TITLE]
      Writes a working skeleton: labs/NAME.lua, docs/labs/NAME.md, starters/NAME.lua,
      solutions/NAME.lua.
  osclab mutants LAB.lua [--solution FILE] [--jobs N] [--json FILE] [--min-score S]
      How strong the lab's checks are: grades small mistakes made in the reference solution
      (or FILE), N at a time (default: one per core), hidden checks included, and reports
      which checks kill each and which survive; --min-score S exits 1 below S percent.
  osclab repl [--out DIR]      (or osclab alone, at a terminal)
      An interactive Lua prompt with the whole API loaded, as a scratch script has it: an
      expression prints its value (arm:model{0.3, 1.2}.M, or = expr), a chunk that is not
      complete continues on the next line, errors are printed and the prompt goes on; exit
      or Ctrl-D leaves. Plots and CSVs go to DIR (default out/repl/).
  osclab --help | --version

exit codes:
  0    done: every check that ran passed
  1    some check failed (or an experiment failed; mutants: the score is below --min-score)
  2    bad usage, or an error in the lab script
  3    grader error: not graded because the lab's code, its reference solution or the grader
       failed (an experiment's own code, a file that cannot be written, a killed worker)
  130  interrupted (Ctrl-C or SIGTERM): runs stopped, temporary files removed

Writing labs: docs/authoring.md. The Lua API: docs/lua_api.md. Grading: docs/grading.md.
)";

/// The parse answered the command line itself: help, version or a usage error, with this code.
ParsedCommandLine answered(int exitCode) { return {std::nullopt, exitCode}; }

/// What to say when a folder is given where a lab script belongs: what a lab script is, and the
/// lab scripts in the folder (or its labs/), if any.
std::string notALabScript(const std::string& folder) {
  std::vector<std::string> labs;
  std::error_code ec;
  for (const fs::path& dir : {fs::path(folder) / "labs", fs::path(folder)}) {
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.path().extension() == ".lua" && e.is_regular_file(ec)) labs.push_back(e.path().lexically_normal().string());
    if (!labs.empty()) break;
  }
  std::sort(labs.begin(), labs.end());
  std::string m = "'" + folder + "' is a folder; expected a lab script: a .lua file that returns osclab.lab{...}, "
                  "e.g. osclab labs/03_jacobian_transpose.lua";
  if (!labs.empty()) {
    m += "\nlab scripts there:";
    for (std::size_t i = 0; i < labs.size() && i < 12; ++i) m += "\n  " + labs[i];
    if (labs.size() > 12) m += "\n  ...";
  }
  return m;
}

/// --jobs N: a whole number from 1 to 256, or a message naming what was given.
std::optional<int> parseJobs(const std::string& text, std::string& error) {
  std::size_t used = 0;
  long n = -1;
  try {
    n = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || n < 1) {
    error = "--jobs: expected a whole number of at least 1, got '" + text + "'";
    return std::nullopt;
  }
  if (n > 256) {
    error = "--jobs: expected at most 256, got '" + text + "'";
    return std::nullopt;
  }
  return static_cast<int>(n);
}

// ---- osclab LAB.lua ---------------------------------------------------------------------------

ParsedCommandLine parsePractice(const std::vector<std::string>& args) {
  PracticeCommand c;
  bool rest = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (rest) { c.labArgs.push_back(a); continue; }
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
      if (!value("--solution", c.solution)) return answered(kUsage);
    } else if (a == "--out" || a.rfind("--out=", 0) == 0) {
      if (!value("--out", c.out)) return answered(kUsage);
    } else if (a == "--no-report") {
      c.noReport = true;
    } else if (a == "--verbose") {
      c.verbose = true;
    } else if (a == "--view") {
      c.view = true;
    } else if (a == "--view-speed" || a.rfind("--view-speed=", 0) == 0) {
      std::string text;
      if (a == "--view-speed") {
        if (i + 1 >= args.size())
          return answered(usageError("osclab", "--view-speed: expected a number after it (1: real time, 0.25: slower), found nothing"));
        text = args[++i];
      } else {
        text = a.substr(std::strlen("--view-speed="));
      }
      char* end = nullptr;
      const double x = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !(x > 0 && x <= 10))
        return answered(usageError("osclab", "--view-speed: expected a number above 0 and at most 10 (1: real time, "
                                             "0.25: four times slower), got '" + text + "'"));
      c.viewSpeed = x;
    } else if (!a.empty() && a[0] == '-' && a != "-") {
      return answered(usageError("osclab", "unknown option '" + a +
                                               "' (expected --solution FILE, --out DIR, --no-report, --verbose, --view, --view-speed X, --help or --version; lab "
                                               "arguments that start with '-' go after --)"));
    } else if (c.lab.empty()) {
      c.lab = a;
    } else if (a.find('=') == std::string::npos && a.size() > 4 && a.compare(a.size() - 4, 4, ".lua") == 0) {
      // A lab argument is key=value: a bare script after the lab is a solution without --solution.
      return answered(usageError("osclab", "'" + a + "' after the lab: did you mean --solution " + a +
                                               "? (words after the lab are lab arguments, key=value)"));
    } else {
      c.labArgs.push_back(a);
    }
  }
  if (c.lab.empty()) return answered(usageError("osclab", "expected a lab script (LAB.lua), found none"));
  std::error_code ec;
  if (fs::is_directory(c.lab, ec)) return answered(usageError("osclab", notALabScript(c.lab)));
  if (!fs::exists(c.lab, ec)) {
    std::string hint;
    for (const char* cmdName : {"grade", "gradescope", "new-lab", "mutants", "repl"}) {
      const std::string cmd = cmdName;
      if (c.lab.size() + 1 >= cmd.size() && c.lab.size() <= cmd.size() + 1 && c.lab[0] == cmd[0] &&
          c.lab.find('.') == std::string::npos)
        hint = " (did you mean 'osclab " + cmd + "'?)";
    }
    return answered(usageError("osclab", "expected a lab script (LAB.lua), found no file '" + c.lab + "'" + hint));
  }
  return {c, kDone};
}

// ---- osclab grade, gradescope, new-lab (CLI11) -----------------------------------------------------

/// Parses a subcommand's argv (argv[0] is the subcommand's name): --help prints the app's help.
std::optional<int> parseSubcommand(CLI::App& app, int argc, char** argv, const std::string& name) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usageError(name, e.what());
  }
  return std::nullopt;
}

ParsedCommandLine parseGrade(int argc, char** argv) {
  CLI::App app{"Grade a submission (or, with --gradebook, a folder of them) on every check of a lab.",
               "osclab grade"};
  GradeCommand c;
  app.add_option("LAB.lua", c.lab, "The lab script")->required();
  app.add_option("SUBMISSION", c.submission, "A solution file, a folder holding one, or (with --gradebook) a folder of submissions")
      ->required();
  app.add_option("--json", c.json, "Write Gradescope's results.json to FILE");
  app.add_option("--junit", c.junit, "Write JUnit XML to FILE");
  app.add_option("--out", c.out, "Folder for the lab's output files (default out/<lab id>)");
  app.add_option("--gradebook", c.gradebook, "Grade every submission in SUBMISSION and write one CSV row per student");
  app.add_option("--json-dir", c.jsonDir, "With --gradebook: write each student's results.json to DIR/<student>.json");
  app.add_option("--junit-dir", c.junitDir, "With --gradebook: write each student's JUnit XML to DIR/<student>.xml");
  std::string jobs;
  app.add_option("--jobs,-j", jobs,
                 "With --gradebook: submissions graded at the same time (default 1); otherwise the "
                 "submission's runs done at the same time (default: one per core)");
  app.add_flag("--no-progress", c.noProgress, "No progress bar or lines on stderr");
  app.add_flag("--no-report", c.noReport, "With --out: no report.html there");
  if (auto code = parseSubcommand(app, argc, argv, "osclab grade")) return answered(*code);
  std::string error;
  if (!jobs.empty() || app.count("--jobs") > 0) {
    const std::optional<int> n = parseJobs(jobs, error);
    if (!n) return answered(usageError("osclab grade", error));
    c.jobs = *n;
  }
  if (!c.gradebook.empty() && !c.json.empty())
    return answered(usageError("osclab grade", "--json '" + c.json + "' names one results.json, for one submission; with "
                                               "--gradebook use --json-dir DIR (one results.json per student)"));
  if (!c.gradebook.empty() && !c.junit.empty())
    return answered(usageError("osclab grade", "--junit '" + c.junit + "' names one JUnit file, for one submission; "
                                               "with --gradebook use --junit-dir DIR (one file per student)"));
  for (const auto& [name, value] : {std::pair<const char*, std::string>{"--json-dir", c.jsonDir}, {"--junit-dir", c.junitDir}})
    if (c.gradebook.empty() && !value.empty())
      return answered(usageError("osclab grade", std::string(name) + " '" + value +
                                                     "' is for a class (with --gradebook); for one submission use " +
                                                     (std::string(name) == "--json-dir" ? "--json FILE" : "--junit FILE")));
  std::error_code ec;
  if (fs::is_directory(c.lab, ec)) return answered(usageError("osclab grade", notALabScript(c.lab)));
  return {c, kDone};
}

ParsedCommandLine parseGradescope(int argc, char** argv) {
  CLI::App app{"Write a Gradescope autograder zip for a lab.", "osclab gradescope"};
  GradescopeCommand c;
  app.add_option("LAB.lua", c.lab, "The lab script")->required();
  app.add_option("-o,--output", c.zip, "The zip to write (default out/<lab id>/autograder.zip)");
  if (auto code = parseSubcommand(app, argc, argv, "osclab gradescope")) return answered(*code);
  std::error_code ec;
  if (fs::is_directory(c.lab, ec)) return answered(usageError("osclab gradescope", notALabScript(c.lab)));
  return {c, kDone};
}

ParsedCommandLine parseNewLab(int argc, char** argv) {
  CLI::App app{"Write a working skeleton of a new lab (script, handout, starter, reference solution).",
               "osclab new-lab"};
  NewLabCommand c;
  app.add_option("NAME", c.name, "The lab's id, e.g. 09_impedance")->required();
  app.add_option("--dir", c.dir, "The course folder to write into (default: the current folder)");
  app.add_option("--title", c.title, "The lab's title (default: Lab NAME)");
  if (auto code = parseSubcommand(app, argc, argv, "osclab new-lab")) return answered(*code);
  if (c.title.empty()) c.title = "Lab " + c.name;
  return {c, kDone};
}

ParsedCommandLine parseRepl(int argc, char** argv) {
  CLI::App app{"An interactive Lua prompt with the whole osclab API loaded.", "osclab repl"};
  ReplCommand c;
  app.add_option("--out", c.out, "The folder plots and CSVs go to (default out/repl)");
  if (auto code = parseSubcommand(app, argc, argv, "osclab repl")) return answered(*code);
  return {c, kDone};
}

ParsedCommandLine parseMutants(int argc, char** argv) {
  CLI::App app{"Mutation analysis of a lab's checks: grade small mistakes made in its reference solution.",
               "osclab mutants"};
  MutantsCommand c;
  app.add_option("LAB.lua", c.lab, "The lab script")->required();
  app.add_option("--solution", c.solution, "The solution to mutate (default: the lab's reference solution)");
  app.add_option("--json", c.json, "Write the report as JSON to FILE (whole, or not at all)");
  std::string jobs, minScore;
  app.add_option("--jobs,-j", jobs, "Mutants graded at the same time (default: one per core)");
  app.add_option("--min-score", minScore, "Exit with 1 if the mutation score is below S percent (0 to 100)");
  app.add_flag("--no-progress", c.noProgress, "No progress bar on stderr");
  if (auto code = parseSubcommand(app, argc, argv, "osclab mutants")) return answered(*code);
  std::string error;
  if (!jobs.empty() || app.count("--jobs") > 0) {
    const std::optional<int> n = parseJobs(jobs, error);
    if (!n) return answered(usageError("osclab mutants", error));
    c.jobs = *n;
  }
  if (app.count("--min-score") > 0) {
    std::string text = minScore;
    if (!text.empty() && text.back() == '%') text.pop_back();
    std::size_t used = 0;
    double s = -1;
    try {
      s = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (text.empty() || used != text.size() || !(s >= 0 && s <= 100))
      return answered(usageError("osclab mutants", "--min-score: expected a percentage from 0 to 100, got '" + minScore + "'"));
    c.minScore = s;
  }
  std::error_code ec;
  if (fs::is_directory(c.lab, ec)) return answered(usageError("osclab mutants", notALabScript(c.lab)));
  if (!fs::exists(c.lab, ec)) return answered(usageError("osclab mutants", "expected a lab script (LAB.lua), found no file '" + c.lab + "'"));
  if (!c.solution.empty() && !fs::is_regular_file(c.solution, ec))
    return answered(usageError("osclab mutants", "--solution: expected a solution file, found " +
                                                    std::string(fs::exists(c.solution, ec) ? "a folder" : "nothing") + " at '" +
                                                    c.solution + "'"));
  return {c, kDone};
}

}  // namespace

int usageError(const std::string& command, const std::string& message) {
  std::cerr << command << ": " << message << "\nRun '" << command << " --help' for usage.\n";
  return kUsage;
}

ParsedCommandLine parseCommandLine(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    if (isatty(STDIN_FILENO)) return {ReplCommand{}, kDone};  // someone at a terminal: the prompt
    std::cerr << "osclab: expected a lab script or a command\n\n" << kHelp;
    return answered(kUsage);
  }
  const std::string& first = args[0];
  if (first == "--help" || first == "-h" || first == "help") {
    std::cout << kHelp;
    return answered(kDone);
  }
  if (first == "--version" || first == "-V") {
    std::cout << "osclab " << OSCLAB_VERSION << "\n";
    return answered(kDone);
  }
  if (first == "grade") return parseGrade(argc - 1, argv + 1);
  if (first == "gradescope") return parseGradescope(argc - 1, argv + 1);
  if (first == "new-lab") return parseNewLab(argc - 1, argv + 1);
  if (first == "mutants") return parseMutants(argc - 1, argv + 1);
  if (first == "repl") return parseRepl(argc - 1, argv + 1);
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::cout << kHelp;
      return answered(kDone);
    }
  return parsePractice(args);
}

}  // namespace osclab::app
