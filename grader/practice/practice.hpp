// The practice run, `osclab LAB.lua [--solution FILE]`: every experiment with its own params, a
// table of their metrics, the visible checks with their points, the files written. The runs go
// through the same workers and sandbox as grading, so a practice run behaves as a graded one.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "engine/view.hpp"
#include "grader/lab/lab.hpp"

namespace osclab::grader {

struct PracticeOptions {
  std::string solution;         // --solution FILE; empty: the lab's reference solution
  std::string outputDirectory;  // --out DIR; empty: out/<lab id>
  bool colour = false;
  bool verbose = false;         // --verbose: the lab's traceback under a lab error
  int jobs = 0;                 // runs at a time (0: one per core, defaultJobs()); same output for any
  bool report = true;           // write report.html into the output folder (--no-report: false)
  bool view = false;            // --view: then play the runs in Simbody's visualizer (engine/view.hpp)
  double viewSpeed = 1;         // --view-speed: 1 real time, 0.25 four times slower
};

/// Exit code of a practice run some of whose checks were not graded because the lab or the
/// grader failed (the command's kGraderError, app/command_line.hpp).
constexpr int kPracticeGraderError = 3;

/// Runs the practice run, printing to `out` (and problems to `err`). Returns the exit code:
/// 0 every visible check passed, 1 some failed (or an experiment failed by the solution's
/// doing), 2 no solution to run, kPracticeGraderError a grader fault (a check or experiment
/// not graded because the lab's code, the reference or the grader failed: a plot that cannot be
/// written, ...), kInterruptedExitCode (interrupt.hpp) interrupted. Temporary files the
/// workers left in the output folder (`*.tmp.<pid>` of a killed worker) are removed.
int practiceRun(const Lab& lab, const PracticeOptions& options, std::ostream& out, std::ostream& err);

/// `--view`: plays `runs` in Simbody's visualizer at `speed` (engine/view.hpp) until every run
/// was shown and the window's menu says quit, or Ctrl-C. No display or no visualizer is said on
/// `err`, followed by `elsewhere` (where else the runs can be seen); it never changes an exit
/// code. $OSCLAB_VIEW_ONCE: each run once, then return (tests).
void playInView(const std::vector<ViewRun>& runs, double speed, const std::string& elsewhere, std::ostream& out,
                std::ostream& err);

}  // namespace osclab::grader
