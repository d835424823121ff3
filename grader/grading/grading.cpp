// Grading one submission: its runs, the reference's, the checks judged into a GradeReport, and
// the reports of a submission that could not be graded (see grading.hpp). The report formats
// are text_report.cpp, results_json.cpp, junit.cpp and gradebook.cpp; a class at once, batch.cpp.
#include "grader/grading/grading.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>

#include "grader/grading/report_text.hpp"
#include "grader/sandbox/interrupt.hpp"
#include "grader/sandbox/untrusted.hpp"

namespace fs = std::filesystem;

namespace osclab::grader {

bool GradeReport::fullMarks() const { return graded && std::abs(score - maxScore) < 1e-9; }

Json GradeReport::toJson() const {
  Json checksJson = Json::array();
  for (const CheckReport& c : checks)
    checksJson.push_back(Json{{"name", c.name},       {"number", c.number},   {"visibility", c.visibility},
                              {"experiment", c.experiment}, {"output", c.output}, {"tags", c.tags},
                              {"score", c.score},     {"max_score", c.maxScore}, {"passed", c.passed},
                              {"grader_problem", c.graderProblem}, {"seconds", c.seconds},
                              {"printed", c.printed}});
  return Json{{"lab", labId},   {"title", title},   {"submission", submission}, {"graded", graded},
              {"grader_error", graderError}, {"interrupted", interrupted}, {"status", status},
              {"problem", problem}, {"shown_problem", shownProblem}, {"checks", checksJson}, {"score", score}, {"max_score", maxScore},
              {"visibility", visibility},
              {"execution_seconds", executionSeconds}};
}

GradeReport GradeReport::fromJson(const Json& j) {
  GradeReport r;
  r.labId = j.value("lab", "");
  r.title = j.value("title", "");
  r.submission = j.value("submission", "");
  r.graded = j.value("graded", false);
  r.graderError = j.value("grader_error", false);
  r.interrupted = j.value("interrupted", false);
  r.status = j.value("status", "not_graded");
  r.visibility = j.value("visibility", "visible");
  r.problem = j.value("problem", "");
  r.shownProblem = j.value("shown_problem", "");
  r.score = j.value("score", 0.0);
  r.maxScore = j.value("max_score", 0.0);
  r.executionSeconds = j.value("execution_seconds", 0.0);
  for (const Json& c : j.value("checks", Json::array())) {
    CheckReport k;
    k.name = c.value("name", "");
    k.number = c.value("number", "");
    k.visibility = c.value("visibility", "visible");
    k.experiment = c.value("experiment", "");
    k.output = c.value("output", "");
    k.tags = c.value("tags", std::vector<std::string>{});
    k.score = c.value("score", 0.0);
    k.maxScore = c.value("max_score", 0.0);
    k.passed = c.value("passed", false);
    k.graderProblem = c.value("grader_problem", false);
    k.seconds = c.value("seconds", 0.0);
    k.printed = c.value("printed", "");
    r.checks.push_back(std::move(k));
  }
  return r;
}

namespace {

// The provider computeReferences returns. gradeSubmission recognises it (std::function::target)
// and runs its reference runs on its lanes beside the student's runs, instead of after them.
struct ComputedReferences {
  const Lab* lab;
  std::string outputDirectory;

  // The reference solution to run, or nothing (with the reason) when the lab has none.
  bool solution(Solution& s, std::string& missing) const {
    if (lab->solution.empty()) {
      missing = "the lab declares no reference solution (osclab.lab{ solution = ... })";
      return false;
    }
    std::error_code ec;
    if (!fs::exists(lab->solution, ec)) {
      missing = "the reference solution " + displayPath(lab->solution) + " does not exist";
      return false;
    }
    s = Solution{lab->solution, fs::path(lab->solution).filename().string(), true, {}};
    return true;
  }

  std::map<std::string, RunRecord> operator()(const std::vector<RunKey>& keys) const {
    std::map<std::string, RunRecord> out;
    if (keys.empty()) return out;
    Solution ref;
    std::string missing;
    if (!solution(ref, missing)) {
      for (const RunKey& k : keys) {
        RunRecord r;
        r.kind = "lab error";
        r.error = missing;
        out[k.key()] = r;
      }
      return out;
    }
    RunOptions o;
    o.grading = true;
    o.outputDirectory = outputDirectory;
    return runAll(*lab, keys, ref, o);
  }
};

}  // namespace

ReferenceProvider computeReferences(const Lab& lab, const std::string& outputDirectory) {
  return ComputedReferences{&lab, outputDirectory};
}

int defaultGradingJobs() { return defaultJobs(); }

GradeReport ungradedReport(const Lab& lab, const std::string& submission, const std::string& reason) {
  GradeReport r;
  r.labId = lab.id;
  r.title = lab.title;
  r.visibility = visibilityName(lab.resultsVisibility);
  r.submission = submission;
  r.graded = false;
  r.problem = reason;
  r.shownProblem = reason;  // no run was made: the reason is about the submitted files
  std::map<int, int> perExperiment;
  for (const Check& c : lab.checks) {
    CheckReport k;
    k.name = c.name;
    k.number = std::to_string(c.experimentIndex + 1) + "." + std::to_string(++perExperiment[c.experimentIndex]);
    k.visibility = visibilityName(c.visibility);
    k.experiment = c.experiment;
    k.tags = lab.experiments[static_cast<std::size_t>(c.experimentIndex)].uses;
    k.maxScore = c.points;
    k.output = "Test Failed: not graded: " + reason;
    r.maxScore += c.points;
    r.checks.push_back(std::move(k));
  }
  r.status = "not_graded";
  return r;
}

GradeReport graderErrorReport(const Lab& lab, const std::string& submission, const std::string& reason,
                              const std::string& shownReason) {
  GradeReport r = ungradedReport(lab, submission, reason);
  r.graderError = true;
  r.status = "grader_error";
  r.shownProblem = shownReason;
  for (CheckReport& c : r.checks) {
    c.graderProblem = true;
    c.output = "Not graded: grader error" + (shownReason.empty() ? std::string() : ": " + shownReason);
  }
  return r;
}

GradeReport interruptedReport(const Lab& lab, const std::string& submission, const std::string& reason) {
  GradeReport r = ungradedReport(lab, submission, reason);
  r.interrupted = true;
  r.status = "interrupted";
  r.shownProblem = reason;  // a signal's name
  for (CheckReport& c : r.checks) c.output = "Not graded: " + reason;
  return r;
}

std::string submissionStatus(const std::vector<const RunRecord*>& studentRuns) {
  // The order of the statuses is the order of precedence: the first that some run ended in.
  auto statusOf = [](const std::string& kind) -> std::string {
    if (kind == "syntax error") return "syntax_error";
    if (kind == "forbidden") return "forbidden";
    if (kind == "crashed") return "crashed";
    if (kind == "timeout") return "timeout";
    if (kind == "memory limit" || kind == "output too large") return "memory";
    return "runtime_error";  // runtime error, bad result, missing function, an error via the bindings
  };
  const std::vector<std::string> order = {"syntax_error", "forbidden", "crashed", "timeout", "memory", "runtime_error"};
  std::size_t worst = order.size();
  for (const RunRecord* run : studentRuns) {
    if (run->ok || !run->studentFault) continue;
    const std::size_t k = static_cast<std::size_t>(
        std::find(order.begin(), order.end(), statusOf(run->kind)) - order.begin());
    worst = std::min(worst, k);
  }
  return worst < order.size() ? order[worst] : "graded";
}

namespace {

void addOnce(std::vector<std::string>& list, const std::string& s) {
  if (std::find(list.begin(), list.end(), s) == list.end()) list.push_back(s);
}

std::string joined(const std::vector<std::string>& parts, const std::string& separator) {
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : separator) + p;
  return out;
}

// What a student may read of why check `c` could not be judged: a visible check's reason (its
// run's inputs are the student's to see), a hidden check's name only (its reason may quote its
// inputs or its expected values).
std::string shownGraderReason(const Check& c, const CheckVerdict& v) {
  return c.visibility == Visibility::Visible ? v.graderReason
                                             : "hidden check '" + c.name + "' could not be judged";
}

// The errors of the solution's runs as a student may read them (GradeReport::shownProblem): a
// run that a visible check judges with its error, one that only hidden checks judge by its kind
// (the error is the solution's own text, which may carry the hidden inputs it was given).
std::string shownRunProblems(const Lab& lab, const std::vector<RunKey>& keys, const std::map<std::string, RunRecord>& runs) {
  std::set<std::string> visibleRuns;
  for (std::size_t i = 0; i < lab.checks.size(); ++i)
    if (lab.checks[i].visibility == Visibility::Visible) visibleRuns.insert(keys[i].key());
  std::vector<std::string> problems;
  for (std::size_t i = 0; i < lab.checks.size(); ++i) {
    const RunRecord& run = runs.at(keys[i].key());
    if (run.ok) continue;
    if (visibleRuns.count(keys[i].key()))
      addOnce(problems, continuationIndented(run.error, "    "));
    else
      addOnce(problems, "a hidden check's run failed (" + (run.kind.empty() ? std::string("error") : run.kind) +
                            "); what it said is for your instructor");
  }
  return joined(problems, "\n");
}

}  // namespace

GradeReport gradeOneSubmission(const Lab& lab, const std::string& submission, const ReferenceProvider& references,
                               const std::string& outputDirectory, int jobs, bool animate) {
  Solution solution;
  try {
    solution = readSubmission(lab, submission);
  } catch (const RefusedSubmission& e) {
    GradeReport r = ungradedReport(lab, shownPath(submission), e.what());
    r.status = "forbidden";  // the student's doing: a link to someone's files, a FIFO
    return r;
  } catch (const std::exception& e) {
    return ungradedReport(lab, shownPath(submission), e.what());
  }
  GradeReport r;
  try {
    r = gradeSubmission(lab, solution, references, outputDirectory, jobs, animate);
  } catch (const std::exception& e) {
    r = graderErrorReport(lab, shownPath(solution.path), e.what());
  }
  r.submission = shownPath(solution.path);
  return r;
}

GradeReport gradeSubmission(const Lab& lab, const Solution& solution, const ReferenceProvider& references,
                            const std::string& outputDirectory) {
  return gradeSubmission(lab, solution, references, outputDirectory, 0);
}

namespace {

// The records of one submission's runs, and of the reference's runs that its checks read.
struct SubmissionRuns {
  std::map<std::string, RunRecord> runs, refs;
  int lanes = 1;
};

// Each distinct run once: the student's first, then the reference's that checks read, when
// this process computes them (computeReferences with a reference solution that exists) on the
// same lanes; otherwise the references are asked of `references` only after every student run.
SubmissionRuns runSubmission(const Lab& lab, const Solution& solution, const ReferenceProvider& references,
                             const std::vector<RunKey>& studentKeys, const std::vector<RunKey>& referenceKeys,
                             const std::string& outputDirectory, int jobs, bool animate) {
  RunOptions o;
  o.grading = true;
  o.outputDirectory = outputDirectory;
  RunOptions referenceOptions = o;  // the reference's runs are never animated
  o.animate = animate;
  const std::vector<const RunKey*> studentRuns = distinctRuns(studentKeys), referenceRuns = distinctRuns(referenceKeys);
  const ComputedReferences* computed = references.target<ComputedReferences>();
  Solution referenceSolution;
  std::string missing;
  const bool runReferencesHere = computed && computed->lab == &lab && !referenceRuns.empty() &&
                                 computed->solution(referenceSolution, missing);
  std::vector<RunTask> tasks;
  for (const RunKey* k : studentRuns) tasks.push_back(RunTask{k, &solution, &o});
  if (runReferencesHere)
    for (const RunKey* k : referenceRuns) tasks.push_back(RunTask{k, &referenceSolution, &referenceOptions});
  SubmissionRuns out;
  const std::vector<RunRecord> records = runConcurrently(lab, tasks, jobs, &out.lanes);
  for (std::size_t i = 0; i < studentRuns.size(); ++i) out.runs[studentRuns[i]->key()] = records[i];
  if (runReferencesHere) {
    for (std::size_t i = 0; i < referenceRuns.size(); ++i)
      out.refs[referenceRuns[i]->key()] = records[studentRuns.size() + i];
  } else {
    // A batch's cache, or the lab's reason why there is no reference: asked only now, after
    // every student run is done.
    out.refs = references(referenceKeys);
  }
  return out;
}

// Check `c`'s line of the report from its verdict and its run.
CheckReport checkReport(const Lab& lab, const Check& c, const CheckVerdict& v, const RunRecord& run,
                        std::map<int, int>& perExperiment) {
  CheckReport cr;
  cr.name = c.name;
  cr.number = std::to_string(c.experimentIndex + 1) + "." + std::to_string(++perExperiment[c.experimentIndex]);
  cr.visibility = visibilityName(c.visibility);
  cr.experiment = c.experiment;
  cr.tags = lab.experiments[static_cast<std::size_t>(c.experimentIndex)].uses;
  cr.score = v.score;
  cr.maxScore = v.maxScore;
  cr.passed = v.passed;
  cr.graderProblem = v.graderProblem;
  cr.output = v.output;
  cr.seconds = run.seconds;
  cr.printed = run.printed;
  return cr;
}

// What judging every check found beside the verdicts: the runs' errors, the grader's reasons
// (each once), and whether grading was interrupted.
struct JudgedProblems {
  std::vector<std::string> problems, graderReasons, shownGraderReasons;
  bool interrupted = false;
};

// Judges every check into `r` (its lines, its score); a visible check's run is animated once.
JudgedProblems judgeChecks(const Lab& lab, const std::vector<RunKey>& studentKeys, const SubmissionRuns& sr,
                           bool animate, GradeReport& r) {
  JudgedProblems p;
  std::map<int, int> perExperiment;
  for (std::size_t i = 0; i < lab.checks.size(); ++i) {
    const Check& c = lab.checks[i];
    const RunKey& k = studentKeys[i];
    const RunRecord& run = sr.runs.at(k.key());
    const auto ref = sr.refs.find(k.key());
    CheckVerdict v = judge(lab, static_cast<int>(i), run, ref == sr.refs.end() ? nullptr : &ref->second);
    if (run.interrupted() || (ref != sr.refs.end() && ref->second.interrupted())) p.interrupted = true;
    if (v.graderProblem) addOnce(p.graderReasons, v.graderReason);
    if (v.graderProblem) addOnce(p.shownGraderReasons, shownGraderReason(c, v));
    r.score += v.score;
    r.maxScore += v.maxScore;
    // Hidden checks' runs must not leak their inputs: name only visible experiments.
    if (!run.ok) addOnce(p.problems, run.error);
    r.checks.push_back(checkReport(lab, c, v, run, perExperiment));
    if (animate && c.visibility == Visibility::Visible &&
        std::none_of(r.animations.begin(), r.animations.end(), [&](const report::ExperimentView& a) { return a.name == k.name; }))
      r.animations.push_back(report::ExperimentView{k.name, lab.experiments[static_cast<std::size_t>(c.experimentIndex)].task,
                                                    run.ok ? "" : (run.kind.empty() ? "" : run.kind + ": ") + run.error,
                                                    run.animation});
  }
  return p;
}

// The report of a submission some check of which the lab or the grader kept from being judged
// (or whose grading was interrupted): not graded, since its score would not be its own.
GradeReport notJudgedReport(const Lab& lab, const Solution& solution, const JudgedProblems& p) {
  if (p.interrupted)
    return interruptedReport(lab, solution.display,
                             std::string("grading was interrupted (") + interruptSignalName(interruptSignal()) + ")");
  std::string reason;
  for (const std::string& g : p.graderReasons) reason += (reason.empty() ? "" : "; ") + g;
  return graderErrorReport(lab, solution.display, reason, joined(p.shownGraderReasons, "; "));
}

}  // namespace

GradeReport gradeSubmission(const Lab& lab, const Solution& solution, const ReferenceProvider& references,
                            const std::string& outputDirectory, int jobs, bool animate) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<RunKey> studentKeys, referenceKeys;
  for (const Check& c : lab.checks) {
    RunKey k = lab.runOf(c);
    studentKeys.push_back(k);
    if (c.usesReference) referenceKeys.push_back(k);
  }
  const SubmissionRuns sr =
      runSubmission(lab, solution, references, studentKeys, referenceKeys, outputDirectory, jobs, animate);

  GradeReport r;
  r.labId = lab.id;
  r.visibility = visibilityName(lab.resultsVisibility);
  r.title = lab.title;
  r.submission = solution.display;
  r.graded = true;
  r.lanes = sr.lanes;
  const JudgedProblems p = judgeChecks(lab, studentKeys, sr, animate, r);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (p.interrupted || !p.graderReasons.empty()) {
    GradeReport n = notJudgedReport(lab, solution, p);
    n.lanes = sr.lanes;
    n.executionSeconds = seconds;
    return n;
  }
  std::vector<const RunRecord*> studentRecords;
  for (const auto& [key, run] : sr.runs) studentRecords.push_back(&run);
  r.status = submissionStatus(studentRecords);
  // One problem a line; a message's own further lines indented, so they never pass for another.
  for (const std::string& q : p.problems) r.problem += (r.problem.empty() ? "" : "\n") + continuationIndented(q, "    ");
  r.shownProblem = shownRunProblems(lab, studentKeys, sr.runs);
  r.executionSeconds = seconds;
  return r;
}

}  // namespace osclab::grader
