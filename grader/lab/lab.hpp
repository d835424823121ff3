// A lab script loaded into its own lua_State: the declarations of osclab.lab{} checked and held
// as C++ data, the experiment and check functions as registry references (docs/authoring.md).
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "grader/lab/value.hpp"

extern "C" {
#include <lauxlib.h>
#include <lua.h>
}

namespace osclab::grader {

/// An error in a lab script (loading it, or a malformed declaration): exit code 2.
/// what() is "file:line: message" followed by a traceback of the lab's own code.
class LabError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A script that ran to its end and returned nothing (no `return osclab.lab{...}`): a scratch
/// script. `osclab script.lua` is then done (exit 0); where a lab is needed (grading) it is the
/// LabError it derives from.
class ScratchScript : public LabError {
 public:
  using LabError::LabError;
};

struct StudentFunction {
  std::string name, receives, returns;
  /// The kind of value it must return ("number", "vector", "matrix", "table", "boolean",
  /// "string"), or "" when the lab does not say: checked on every call, so a wrong kind is
  /// reported as the student's ("damped_inverse (my04.lua:7) returned a table; expected a matrix").
  std::string result;
  double points = -1;  // < 0: not declared
};

struct Experiment {
  std::string name, controller, task;
  std::vector<std::string> uses;
  Json params = Json::object();
  double seconds = 0;  // wall-clock limit of one run; 0: the lab's limit
  int runRef = LUA_NOREF;
};

enum class Visibility { Visible, Hidden, AfterDueDate, AfterPublished };
const char* visibilityName(Visibility v);  // Gradescope's spelling: "visible", "hidden", ...

struct Check {
  std::string name, experiment, message;
  int experimentIndex = -1;
  double points = 0;
  Visibility visibility = Visibility::Visible;
  double tolerance = 0;
  bool hasTolerance = false;
  Json params = Json::object();  // the check's own params (merged over the experiment's)
  bool usesReference = false;    // the check function reads a second parameter (checkUsesReference)
  int checkRef = LUA_NOREF;      // the check function
  int tableRef = LUA_NOREF;      // the check's table (passed as `c`)
};

struct LabLimits {
  double seconds = 60;       // one experiment run
  double callSeconds = 2;    // one call into the student's code
  double memoryMb = 64;      // the student state's memory
};

/// One run of an experiment: the experiment with merged params. Checks on the same experiment
/// with equal merged params share a run.
struct RunKey {
  int experiment = -1;
  Json params;        // merged
  std::string name;   // experiment name, or name_hiddenK / name_variantK for other params
  std::string key() const;  // experiment index + canonical params
};

/// A mutant of the reference solution that no check can kill because it computes the same thing
/// (`osclab mutants`, grader/mutation/mutation_analysis.hpp): declared in the lab, reported apart, not scored.
struct EquivalentMutant {
  std::string rule;      // a rule of mutationRules()
  int line = 0;          // in the reference solution
  std::string mutant;    // optional: text the mutated line must contain (one of several on a line)
  std::string reason;    // why it is equivalent
  std::string where;     // "equivalent_mutants[2]", for messages
};

class Lab {
 public:
  /// Loads and runs the script in a new state with the osclab API, strict globals and
  /// `osclab.args` from `labArguments`; checks what osclab.lab{} declared. Throws LabError.
  /// `outputDirectory`: where the script's own plots and CSVs go while it loads (a scratch
  /// script's only run); empty: out/<script name>/.
  static std::unique_ptr<Lab> load(const std::string& path, const std::vector<std::string>& labArguments = {},
                                   const std::string& outputDirectory = "");
  ~Lab();

  lua_State* L() const { return L_; }
  const std::string& path() const { return path_; }
  const std::string& dir() const { return dir_; }

  std::string id, title, handout, starter, solution;  // paths resolved against dir()
  std::vector<StudentFunction> functions;
  std::vector<Experiment> experiments;
  std::vector<Check> checks;
  LabLimits limits;
  /// `visibility` of osclab.lab{}: results.json's top-level visibility on Gradescope (when the
  /// student sees the whole result: "visible", "hidden", "after_due_date", "after_published").
  Visibility resultsVisibility = Visibility::Visible;
  std::vector<EquivalentMutant> equivalentMutants;
  int summaryRef = LUA_NOREF;
  /// The files the script opened with dofile, loadfile or require while it loaded (its shared
  /// helpers), absolute: what a Gradescope bundle ships beside the declared files.
  std::vector<std::string> loadedFiles;

  int experimentIndex(const std::string& name) const;  // -1 if none
  /// The run a check judges (merged params), and the default run of an experiment.
  RunKey runOf(const Check& c) const;
  RunKey defaultRun(int experiment) const;
  double totalPoints() const;

 private:
  Lab() = default;
  lua_State* L_ = nullptr;
  std::string path_, dir_;
};

/// Pushes osclab.expect, osclab.lab and strict globals into a lab state (done by Lab::load;
/// exposed for tests of the helpers).
void openLabHelpers(lua_State* L);

/// How many errors the lab's own pcall, xpcall and coroutine.resume have caught in this state
/// (openLabHelpers counts them): an error the solution raised and the lab then caught is the
/// lab's to handle, never the solution's fault for what the lab does next (grader/lab/runner.cpp).
std::int64_t caughtErrors(lua_State* L);

/// The message handler used for every pcall into lab code: "msg" + a traceback of Lua frames
/// only (no [C] frames of the bindings).
int labMessageHandler(lua_State* L);

/// Runs the function at the top (with nargs below it... standard pcall layout) under the lab
/// message handler; on error, returns false with the message (traceback included) in `error`.
bool protectedCall(lua_State* L, int nargs, int nresults, std::string& error);

/// Whether a check function with these parameter names (and `...` or not) reads the reference
/// solution's outcome, so that its run must be computed: a second parameter is declared and is
/// not named `_` or `_something` (Lua's convention for an unused parameter), or `...` is.
/// `function(out, _, c)` and `function(out)` cost one run; `function(out, ref, c)` two.
bool checkUsesReference(const std::vector<std::string>& parameters, bool vararg);

/// `path` as the user typed it, relative to the current directory when inside it.
std::string displayPath(const std::string& path);

}  // namespace osclab::grader
