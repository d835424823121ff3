// Grading: one submission (every check, hidden ones included), a class of them, and the
// reports users' tools read: the terminal report, Gradescope's results.json, JUnit XML, a
// gradebook CSV (formats in /work/shared/notes/grading.md and docs/grading.md).
#pragma once

#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "grader/lab/runner.hpp"
#include "grader/grading/submission.hpp"  // findSolutionFile, readSubmission
#include "report/page.hpp"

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
  bool graderError = false;              // not graded because the lab or the grader failed
  bool interrupted = false;              // not graded: grading was interrupted (SIGINT/SIGTERM)
  std::string status = "not_graded";     // the gradebook's status (docs/grading.md): submissionStatus()
  std::string visibility = "visible";    // results.json's top level: the lab's `visibility`
  std::string problem;                   // why not graded, or the errors of the solution (the instructor's)
  /// What a student may read of `problem` (results.json's visible output, JUnit, report.html):
  /// the errors of the runs that visible checks judge, and of a hidden check's run only that it
  /// failed; for a grader error, the reasons of visible checks only ("" says only "not graded").
  /// Nothing of a hidden check's inputs or expected values (docs/grading.md, "What a student sees").
  std::string shownProblem;
  std::vector<CheckReport> checks;
  double score = 0, maxScore = 0;
  double executionSeconds = 0;
  int lanes = 1;                         // processes that did the runs at once (gradeSubmission's jobs,
                                         // at most the number of runs); not in any report
  /// gradeSubmission(..., animate = true): the submission's runs that visible checks judge, each
  /// once, with what they simulated, for report.html (no hidden check's run: its inputs stay
  /// hidden). Not in any other report.
  std::vector<report::ExperimentView> animations;

  bool fullMarks() const;
  Json toJson() const;                   // internal transport (batch workers)
  static GradeReport fromJson(const Json& j);
};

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
                            const std::string& outputDirectory, int jobs, bool animate = false);
/// The same with jobs = 0 (one run per core).
GradeReport gradeSubmission(const Lab& lab, const Solution& solution, const ReferenceProvider& references,
                            const std::string& outputDirectory);

/// Grades the submission at `submission` (a solution file or a folder holding one): its
/// solution is found and read once (readSubmission), then graded by gradeSubmission, and the
/// report names it as shownPath does. A submission without one solution is not graded; one that
/// is or holds a symbolic link, a FIFO, a socket or a device is refused (not graded, status
/// "forbidden"), with the reason naming it. Never throws.
GradeReport gradeOneSubmission(const Lab& lab, const std::string& submission, const ReferenceProvider& references,
                               const std::string& outputDirectory, int jobs, bool animate = false);

/// report.html of a graded submission (`osclab grade ... --out DIR`): the lab, the submission,
/// every check as the terminal report shows it, and the animations of r.animations.
report::ReportPage gradePage(const Lab& lab, const GradeReport& r, const std::string& outputDirectory);

/// The reference provider that runs the lab's reference solution (in workers).
ReferenceProvider computeReferences(const Lab& lab, const std::string& outputDirectory);

/// Runs at a time when grading one submission and no --jobs is given: the cores this process
/// may run on (sched_getaffinity), at least 1.
int defaultGradingJobs();

/// A report for a submission that could not be graded: every check 0 with the reason.
GradeReport ungradedReport(const Lab& lab, const std::string& submission, const std::string& reason);
/// A report for a submission not graded because the lab or the grader failed (`reason` says
/// what): graderError, status "grader_error", score 0, every check a grader problem.
/// `shownReason` is what a student may read of it (GradeReport::shownProblem; "" for nothing).
GradeReport graderErrorReport(const Lab& lab, const std::string& submission, const std::string& reason,
                              const std::string& shownReason = "");
/// A report for a submission whose grading was interrupted: status "interrupted".
GradeReport interruptedReport(const Lab& lab, const std::string& submission, const std::string& reason);

/// The gradebook status of a graded submission from its runs (the student's, failed or not):
/// "graded" when every run completed, else the first of syntax_error, forbidden, crashed,
/// timeout, memory, runtime_error that some run ended in (docs/grading.md).
std::string submissionStatus(const std::vector<const RunRecord*>& studentRuns);

// ---- Output formats ----------------------------------------------------------------------------
std::string textReport(const GradeReport& r, bool colour);
std::string resultsJson(const GradeReport& r);   // Gradescope's results.json
std::string junitXml(const GradeReport& r);
/// results.json for when the grader itself failed (no lab loaded): score 0 and the reason, the
/// same wording as a report with graderError (see graderErrorResultsJson).
std::string failureResultsJson(const std::string& reason);
/// results.json of a submission not graded because the lab or the grader failed: score 0 (the
/// format has no "no score"), no tests (none failed), the visible output saying only that it was
/// not graded because of a grader error (never why: a reason may name a hidden check's values),
/// extra_data {graded: false, status: "grader_error", grader_error: reason, ...}: `reason` must
/// hold nothing hidden (GradeReport::shownProblem; the full reason goes to the instructor's log,
/// osclab's stderr). `labId` empty and `maxScore` < 0 leave those keys out.
std::string graderErrorResultsJson(const std::string& reason, const std::string& labId = "", double maxScore = -1,
                                   double executionSeconds = 0);

// ---- A class at once -----------------------------------------------------------------------------
struct BatchOptions {
  int jobs = 1;
  std::string gradebook;       // CSV path
  std::string jsonDirectory;   // if set: one results.json per student, <student>.json
  std::string junitDirectory;  // if set: one JUnit XML per student, <student>.xml
  std::string outputDirectory;
  bool progress = true;        // progress bar (TTY) or plain lines on stderr
  double submissionSeconds = 0;  // kill timer per submission; 0: from the lab's limits
};

struct BatchRow {
  std::string student, file;
  GradeReport report;
  std::string status;   // docs/grading.md: graded, syntax_error, runtime_error, timeout, memory, forbidden,
                        // crashed, not_graded, grader_error, interrupted
  std::string reason;
};

/// Grades every submission under `folder` (each subfolder, and each .lua file directly in it,
/// is one student), `jobs` at a time, each in its own process. Writes the gradebook (and the
/// per-student files) whole; throws std::runtime_error if it cannot. After an interruption
/// (interrupt.hpp) the rows not finished are "interrupted" and the gradebook is still written.
std::vector<BatchRow> gradeBatch(const Lab& lab, const std::string& folder, const BatchOptions& options);
std::string gradebookCsv(const Lab& lab, const std::vector<BatchRow>& rows);

// ---- Writing outputs -------------------------------------------------------------------------------
/// A result file that could not be written; what() says which, why, and exactly which of the
/// files asked for were written ("...; none of the 3 files was written", "...; written before it:
/// 'json/ann.json'; not written: 'json/bob.json', 'g.csv'").
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes each (path, content) whole: all to temporary files beside them (`<path>.tmp.<pid>`)
/// first, then renamed in order. Two entries with one path are refused before anything is
/// written. On any failure the temporary files left are removed and WriteError says which file,
/// why, and what was written ("cannot write 'g.csv': File too large; none of the 3 files was
/// written"): nothing, if a file could not be staged.
void writeFilesWhole(const std::vector<std::pair<std::string, std::string>>& files);

/// Checks, before anything runs, that files can be written into folder `dir` (creating it if
/// missing): throws std::runtime_error naming the folder and what is wrong (a file is there, no
/// permission, a read-only file system, ...). A probe file is created and removed.
void checkOutputFolder(const std::string& dir);
/// The same for the folder an output file `path` goes into, and that `path` is not a folder.
void checkOutputFile(const std::string& path);

}  // namespace osclab::grader
