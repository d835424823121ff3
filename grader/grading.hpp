// Grading: one submission (every check, hidden ones included), a class of them, and the
// reports users' tools read: the terminal report, Gradescope's results.json, JUnit XML, a
// gradebook CSV (formats in /work/shared/notes/grading.md and docs/grading.md).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "grader/runner.hpp"

namespace osclab::grader {

struct CheckReport {
  std::string name, number, visibility, experiment, output;
  std::vector<std::string> tags;
  double score = 0, maxScore = 0;
  bool passed = false;
  bool graderProblem = false;
  double seconds = 0;  // of the run it judged (JUnit time; not in results.json)
  std::string printed;
};

struct GradeReport {
  std::string labId, title, submission;  // submission: the file graded, as displayed
  bool graded = false;                   // false: the submission could not be graded at all
  std::string problem;                   // why not graded, or the errors of the solution
  std::vector<CheckReport> checks;
  double score = 0, maxScore = 0;
  double executionSeconds = 0;
  int lanes = 1;                         // processes that did the runs at once (gradeSubmission's jobs,
                                         // at most the number of runs); not in any report

  bool fullMarks() const;
  Json toJson() const;                   // internal transport (batch workers)
  static GradeReport fromJson(const Json& j);
};

/// The solution file of a submission: the file itself, or in a folder the only .lua file, or
/// the one named after the lab id or the starter. Throws std::runtime_error saying what was
/// found otherwise.
std::string findSolutionFile(const Lab& lab, const std::string& submission);

/// How the reference runs needed by the checks are obtained: computed (one submission), or read
/// from a batch's cache. Called after the student's runs are done.
using ReferenceProvider = std::function<std::map<std::string, RunRecord>(const std::vector<RunKey>&)>;

/// Grades `solution` on every check of `lab`. Never throws for anything the solution does.
/// Each distinct run is done once, in its own worker, `jobs` runs at a time (0: one per core,
/// defaultGradingJobs()). With `references` from computeReferences(lab, ...), the reference
/// runs the checks read are done on the same `jobs` lanes as the student's, after them in
/// order; otherwise `references` is asked once the student's runs are done. The report is the
/// same for every `jobs` apart from timings.
GradeReport gradeSubmission(const Lab& lab, const Solution& solution, const ReferenceProvider& references,
                            const std::string& outputDirectory, int jobs);
/// The same with jobs = 0 (one run per core).
GradeReport gradeSubmission(const Lab& lab, const Solution& solution, const ReferenceProvider& references,
                            const std::string& outputDirectory);

/// The reference provider that runs the lab's reference solution (in workers).
ReferenceProvider computeReferences(const Lab& lab, const std::string& outputDirectory);

/// Runs at a time when grading one submission and no --jobs is given: the cores this process
/// may run on (sched_getaffinity), at least 1.
int defaultGradingJobs();

/// A report for a submission that could not be graded: every check 0 with the reason.
GradeReport ungradedReport(const Lab& lab, const std::string& submission, const std::string& reason);

// ---- Output formats ----------------------------------------------------------------------------
std::string textReport(const GradeReport& r, bool colour);
std::string resultsJson(const GradeReport& r);   // Gradescope's results.json
std::string junitXml(const GradeReport& r);
/// results.json for when the grader itself failed (no lab loaded): score 0 and the reason.
std::string failureResultsJson(const std::string& reason);

// ---- A class at once -----------------------------------------------------------------------------
struct BatchOptions {
  int jobs = 1;
  std::string gradebook;       // CSV path
  std::string outputDirectory;
  bool progress = true;        // progress bar (TTY) or plain lines on stderr
  double submissionSeconds = 0;  // kill timer per submission; 0: from the lab's limits
};

struct BatchRow {
  std::string student, file;
  GradeReport report;
  std::string status;   // "graded", "not graded", "timeout", "crashed"
  std::string reason;
};

/// Grades every submission under `folder` (each subfolder, and each .lua file directly in it,
/// is one student), `jobs` at a time, each in its own process. Writes the gradebook.
std::vector<BatchRow> gradeBatch(const Lab& lab, const std::string& folder, const BatchOptions& options);
std::string gradebookCsv(const Lab& lab, const std::vector<BatchRow>& rows);

}  // namespace osclab::grader
