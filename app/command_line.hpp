// The `osclab` command line: what each command takes, the help text, the version, and every
// usage error the command line alone decides. Shared by the two programs of the command
// (docs/architecture.md):
//   - the front end `osclab` (front_end.cpp), which links none of the engine, so that --help,
//     --version and a bad command line answer in about a millisecond; for anything else it
//     executes the core;
//   - the core `osclab-core` (main.cpp), the full program, which parses the same command line
//     with the same code and runs it.
// So nothing here may need the engine, Simbody or Lua: only the C++ library and CLI11.
#pragma once

#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace osclab::app {

/// Exit codes: 0 done (every check passed), 1 a check failed, 2 bad usage or a script error
/// (the lab does not load), 3 a grader error: not graded because the lab's code, its reference
/// solution or the grader failed (a run, a write, a worker killed from outside), 130
/// interrupted (SIGINT or SIGTERM).
constexpr int kDone = 0, kChecksFailed = 1, kUsage = 2, kGraderError = 3, kInterrupted = 130;

/// `osclab LAB.lua [--solution FILE] [--out DIR] [lab arguments]`
struct PracticeCommand {
  std::string lab, solution, out;
  bool noReport = false;  // --no-report: no report.html
  bool verbose = false;  // --verbose: the lab's own traceback under a lab error
  bool view = false;      // --view: play the runs in Simbody's visualizer
  double viewSpeed = 1;   // --view-speed X (0 < X <= 10)
  std::vector<std::string> labArgs;
};

/// `osclab grade LAB.lua SUBMISSION [--json FILE] [--junit FILE] [--out DIR] [--jobs N]`
/// `osclab grade LAB.lua FOLDER --gradebook CSV [--json-dir DIR] [--junit-dir DIR] [--jobs N]`
struct GradeCommand {
  std::string lab, submission, json, junit, gradebook, out, jsonDir, junitDir;
  int jobs = 0;  // 0: not given (a class: 1 submission at a time; one submission: one run per core)
  bool noProgress = false;
  bool noReport = false;  // --no-report: no report.html in --out
};

/// `osclab gradescope LAB.lua [-o autograder.zip]`
struct GradescopeCommand {
  std::string lab, zip;
};

/// `osclab new-lab NAME [--dir DIR] [--title TITLE]`
struct NewLabCommand {
  std::string name, dir = ".", title;
};

/// `osclab mutants LAB.lua [--solution FILE] [--jobs N] [--json FILE] [--min-score S]`
struct MutantsCommand {
  std::string lab, solution, json;
  int jobs = 0;            // 0: not given (one per core)
  double minScore = -1;    // percent; < 0: not given
  bool noProgress = false;
};

/// `osclab repl [--out DIR]`, and `osclab` alone when stdin is a terminal
struct ReplCommand {
  std::string out = "out/repl";
};

using Command = std::variant<PracticeCommand, GradeCommand, GradescopeCommand, NewLabCommand, MutantsCommand, ReplCommand>;

/// What the command line asks for. Without a command, parsing alone answered it (--help,
/// --version, a usage error), has printed the answer to stdout or stderr, and `exitCode` is the
/// program's exit code.
struct ParsedCommandLine {
  std::optional<Command> command;
  int exitCode = kDone;
};

/// Parses `osclab`'s argv. Reads the file system only to say whether the lab script exists.
ParsedCommandLine parseCommandLine(int argc, char** argv);

/// Prints "COMMAND: MESSAGE" and where to find the usage to stderr; returns kUsage.
int usageError(const std::string& command, const std::string& message);

}  // namespace osclab::app
