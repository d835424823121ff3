// The `osclab` command line (see command_line.hpp): engine-free, linked into the front end and
// the core alike, so both print the same help and the same usage errors.
#include "app/command_line.hpp"

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

namespace fs = std::filesystem;

namespace osclab::app {

namespace {

const char* kHelp = R"(osclab: operational space control labs over a Simbody plant, scripted in Lua

usage:
  osclab LAB.lua [--solution FILE] [--out DIR] [lab arguments]
      Practice run: runs every experiment of the lab with your solution (or, without
      --solution, the lab's reference solution), prints a table of their metrics and the
      visible checks with their points, and writes plots and CSVs to out/<lab id>/.
      Lab arguments are words after the lab (key=value reaches the script as
      osclab.args.key); put them after -- if they start with '-'.
  osclab grade LAB.lua SUBMISSION [--json FILE] [--junit FILE] [--out DIR] [--jobs N]
      Grades a solution file (or a folder holding one) on every check, hidden ones included,
      N runs at a time (default: one per core); --json writes Gradescope's results.json,
      --junit JUnit XML.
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

/// The parse answered the command line itself: help, version or a usage error, with this code.
ParsedCommandLine answered(int exitCode) { return {std::nullopt, exitCode}; }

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
    } else if (!a.empty() && a[0] == '-' && a != "-") {
      return answered(usageError("osclab", "unknown option '" + a +
                                               "' (expected --solution FILE, --out DIR, --help or --version; lab "
                                               "arguments that start with '-' go after --)"));
    } else if (c.lab.empty()) {
      c.lab = a;
    } else {
      c.labArgs.push_back(a);
    }
  }
  if (c.lab.empty()) return answered(usageError("osclab", "expected a lab script (LAB.lua), found none"));
  std::error_code ec;
  if (!fs::exists(c.lab, ec)) {
    std::string hint;
    for (const char* cmdName : {"grade", "gradescope", "new-lab"}) {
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
  app.add_option("--jobs,-j", c.jobs,
                 "With --gradebook: submissions graded at the same time (default 1); otherwise the "
                 "submission's runs done at the same time (default: one per core)")
      ->check(CLI::Range(1, 256));
  app.add_flag("--no-progress", c.noProgress, "No progress bar or lines on stderr");
  if (auto code = parseSubcommand(app, argc, argv, "osclab grade")) return answered(*code);
  return {c, kDone};
}

ParsedCommandLine parseGradescope(int argc, char** argv) {
  CLI::App app{"Write a Gradescope autograder zip for a lab.", "osclab gradescope"};
  GradescopeCommand c;
  app.add_option("LAB.lua", c.lab, "The lab script")->required();
  app.add_option("-o,--output", c.zip, "The zip to write (default out/<lab id>/autograder.zip)");
  if (auto code = parseSubcommand(app, argc, argv, "osclab gradescope")) return answered(*code);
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

}  // namespace

int usageError(const std::string& command, const std::string& message) {
  std::cerr << command << ": " << message << "\nRun '" << command << " --help' for usage.\n";
  return kUsage;
}

ParsedCommandLine parseCommandLine(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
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
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::cout << kHelp;
      return answered(kDone);
    }
  return parsePractice(args);
}

}  // namespace osclab::app
