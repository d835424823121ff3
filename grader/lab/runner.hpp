// Running a lab's experiments: each run in a forked worker (grader/sandbox/worker.hpp) with the solution
// in a fresh sandboxed lua_State (grader/sandbox/student_state.hpp); the outcome comes back as JSON.
// The same code serves the practice run (`osclab LAB.lua`) and grading (`osclab grade`).
#pragma once

#include <functional>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "grader/lab/lab.hpp"

namespace osclab::grader {

/// A solution to run: a file and the name it is shown (and blamed) under.
struct Solution {
  std::string path;
  std::string display;           // "my03.lua": error messages name this file
  bool reference = false;        // the lab's reference solution
  /// The text as the grader read it, once, from the submission (readSubmission in
  /// grader/grading/submission.hpp): workers load this instead of opening `path` again.
  std::optional<std::string> source;
};

struct RunOptions {
  bool plots = false;            // run.plots: practice runs draw, grading does not
  bool grading = false;          // run.grading
  bool allowWrites = false;      // the worker may write files and start gnuplot (practice runs)
  bool quiet = true;             // the worker's stdout/stderr go to /dev/null
  /// Keep a decimated copy of every simulation the run makes, for report.html
  /// (report/animation.hpp): RunRecord::animation. Never changes the run or its verdict.
  bool animate = false;
  std::string outputDirectory;   // where relative output paths of the lab land
  /// Called before each run of runAll (index from 0, number of distinct runs): progress display.
  std::function<void(const RunKey&, std::size_t, std::size_t)> onRun;
};

/// One experiment run as the main process sees it.
struct RunRecord {
  bool ok = false;
  Json outcome;                  // ok: the plain outcome (Results replaced by summaries)
  std::string error;             // !ok: what went wrong, as shown to the student
  /// !ok: what stopped it. The solution's doing (studentFault): "syntax error", "runtime error",
  /// "timeout", "memory limit", "forbidden", "bad result", "missing", "crashed", ... Otherwise a
  /// grader fault: "lab error" (the lab's own code failed or looped), "grader error" (a worker
  /// that could not start or was killed from outside, an answer that could not be read); or
  /// "interrupted" (SIGINT/SIGTERM, interrupt.hpp: not run, or stopped).
  std::string kind;
  bool studentFault = false;     // the error came from the solution (or its sandbox)
  std::string traceback;         // lab errors: the lab's frames
  std::string printed;           // the solution's captured print output
  double seconds = 0;
  Json animation;                // RunOptions::animate: report::Capture::take() (null otherwise)

  /// Failed, and not because of the solution: the lab or the grader failed (never the student's score).
  bool graderFault() const { return !ok && !studentFault && kind != "interrupted"; }
  bool interrupted() const { return !ok && kind == "interrupted"; }

  Json toJson() const;
  static RunRecord fromJson(const Json& j);
  /// The Result summary that gives the experiment's table row: the outcome itself or outcome.result.
  const Json* rowSummary() const;
};

/// Runs `key` of `lab` with `solution` in a forked worker. Never throws for anything the
/// solution or the lab's experiment does. Whose fault a failure is (RunRecord::studentFault),
/// decided by where it came from and never by a message's text (docs/grading.md, "Whose
/// fault"): an error raised in the solution's code (a failed call into it that the lab did not
/// catch), a value it returned that a binding refused, or a worker stopped (timer, CPU limit) or crashed
/// while the solution's code ran, is the student's; an error of the lab's own code, the lab's
/// code running more than kLabInstructions VM instructions of its own, a worker that died
/// outside the solution's code or was killed from outside (SIGKILL not ours, SIGTERM, ...) are
/// grader faults. A stopped worker whose lab code was not looping is the student's: the run's
/// time was its simulation's, which the solution's controller drives. Nothing is run after an
/// interruption (interrupt.hpp): the record is "interrupted".
RunRecord runExperiment(const Lab& lab, const RunKey& key, const Solution& solution, const RunOptions& options);

/// The keys with the same RunKey::key() as an earlier one left out, in order (pointers into keys).
std::vector<const RunKey*> distinctRuns(const std::vector<RunKey>& keys);

/// Runs each distinct key once (in order), returning records by RunKey::key().
std::map<std::string, RunRecord> runAll(const Lab& lab, const std::vector<RunKey>& keys,
                                        const Solution& solution, const RunOptions& options);

/// One run to do: which run, with which solution, under which options (all outlive the call).
struct RunTask {
  const RunKey* key;
  const Solution* solution;
  const RunOptions* options;
};

/// The cores this process may run on (sched_getaffinity), at least 1: the default `jobs`.
int defaultJobs();

/// Runs `tasks`, each in its own worker (runExperiment), `jobs` at a time (0: defaultJobs(); at
/// most one per task): this process and jobs - 1 forked helper processes ("lanes") each take the
/// next task from a counter they share. Returns the records in the order of `tasks`: the same as
/// running them one after the other, apart from timings. `lanesUsed`: the lanes started.
/// Who holds what: tasks are taken in order, and this process takes in the helpers' records only
/// once its own lane is done; so when every reference run comes after every student run in
/// `tasks`, no student worker is forked from a process that holds a reference outcome.
/// onRun is called in the lane that takes the task. Never throws for anything a run does.
/// The helpers are fork()s of the caller: call it from a single-threaded process (worker.hpp,
/// THREADS), as the command and the batch's grading processes are.
std::vector<RunRecord> runConcurrently(const Lab& lab, const std::vector<RunTask>& tasks, int jobs,
                                       int* lanesUsed = nullptr);

/// VM instructions the lab's own Lua code may execute in one run (a count hook on the lab's
/// state in the worker; the solution's instructions are counted by its own sandbox), and in
/// one check function: beyond it the lab is taken to loop, a grader fault.
constexpr double kLabInstructions = 2e9;

/// A judged check.
struct CheckVerdict {
  int index = 0;                 // into lab.checks
  double score = 0, maxScore = 0;
  bool passed = false;
  bool graderProblem = false;    // the lab, the reference or the grader failed: not the student's doing
  std::string graderReason;      // graderProblem: what failed, for the submission's "not graded" reason
  std::string output;            // "Test Failed: ...\n<detail>" or the detail of a pass
};

/// Judges check `c` in the lab's state from the student's run and (if it uses one) the
/// reference's run. Never throws. A student run that failed by the student's doing fails the
/// check; a grader fault in either run, a check function that raises an error, loops (more than
/// kLabInstructions) or returns something other than a verdict is a graderProblem.
CheckVerdict judge(const Lab& lab, int checkIndex, const RunRecord& student, const RunRecord* reference);

/// Numbers for tables: "1.23e-03", "0.842", "nan" -> "-".
std::string formatNumber(double x);

}  // namespace osclab::grader
