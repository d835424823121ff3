// Grading one submission and a class of them, and the report formats (see grading.hpp).
#include "grader/grading/grading.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <iostream>
#include <set>
#include <sstream>

#include "engine/recording.hpp"
#include "grader/sandbox/interrupt.hpp"
#include "grader/sandbox/untrusted.hpp"
#include "grader/sandbox/worker.hpp"

namespace fs = std::filesystem;

namespace osclab::grader {

namespace {

std::string fmtPoints(double x) {
  char buf[32];
  if (std::abs(x - std::round(x)) < 1e-9)
    std::snprintf(buf, sizeof buf, "%.0f", x);
  else
    std::snprintf(buf, sizeof buf, "%.2f", x);
  return buf;
}

bool writeAll(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

// `text` with every line after the first indented by `pad`.
std::string continuationIndented(const std::string& text, const std::string& pad) {
  std::string out;
  for (char c : text) {
    out += c;
    if (c == '\n') out += pad;
  }
  return out;
}

std::string indent(const std::string& text, const std::string& pad) {
  std::string out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out += pad + line + "\n";
  return out;
}

}  // namespace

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

GradeReport gradeSubmission(const Lab& lab, const Solution& solution, const ReferenceProvider& references,
                            const std::string& outputDirectory, int jobs, bool animate) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<RunKey> studentKeys, referenceKeys;
  for (const Check& c : lab.checks) {
    RunKey k = lab.runOf(c);
    studentKeys.push_back(k);
    if (c.usesReference) referenceKeys.push_back(k);
  }
  RunOptions o;
  o.grading = true;
  o.outputDirectory = outputDirectory;
  RunOptions referenceOptions = o;  // the reference's runs are never animated
  o.animate = animate;

  // Each distinct run once: the student's first, then the reference's that checks read, when
  // this process computes them (computeReferences with a reference solution that exists).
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
  int lanes = 1;
  const std::vector<RunRecord> records = runConcurrently(lab, tasks, jobs, &lanes);

  std::map<std::string, RunRecord> runs, refs;
  for (std::size_t i = 0; i < studentRuns.size(); ++i) runs[studentRuns[i]->key()] = records[i];
  if (runReferencesHere) {
    for (std::size_t i = 0; i < referenceRuns.size(); ++i)
      refs[referenceRuns[i]->key()] = records[studentRuns.size() + i];
  } else {
    // A batch's cache, or the lab's reason why there is no reference: asked only now, after
    // every student run is done.
    refs = references(referenceKeys);
  }

  GradeReport r;
  r.labId = lab.id;
  r.visibility = visibilityName(lab.resultsVisibility);
  r.title = lab.title;
  r.submission = solution.display;
  r.graded = true;
  r.lanes = lanes;
  std::map<int, int> perExperiment;
  std::vector<std::string> problems, graderReasons, shownGraderReasons;
  bool interrupted = false;
  for (std::size_t i = 0; i < lab.checks.size(); ++i) {
    const Check& c = lab.checks[i];
    const RunKey& k = studentKeys[i];
    const RunRecord& run = runs.at(k.key());
    const auto ref = refs.find(k.key());
    CheckVerdict v = judge(lab, static_cast<int>(i), run, ref == refs.end() ? nullptr : &ref->second);
    if (run.interrupted() || (ref != refs.end() && ref->second.interrupted())) interrupted = true;
    if (v.graderProblem && std::find(graderReasons.begin(), graderReasons.end(), v.graderReason) == graderReasons.end())
      graderReasons.push_back(v.graderReason);
    if (v.graderProblem) addOnce(shownGraderReasons, shownGraderReason(c, v));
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
    r.score += v.score;
    r.maxScore += v.maxScore;
    if (!run.ok) {
      // Hidden checks' runs must not leak their inputs: name only visible experiments.
      std::string p = run.error;
      if (std::find(problems.begin(), problems.end(), p) == problems.end()) problems.push_back(p);
    }
    r.checks.push_back(std::move(cr));
    if (animate && c.visibility == Visibility::Visible &&
        std::none_of(r.animations.begin(), r.animations.end(), [&](const report::ExperimentView& a) { return a.name == k.name; }))
      r.animations.push_back(report::ExperimentView{k.name, lab.experiments[static_cast<std::size_t>(c.experimentIndex)].task,
                                                    run.ok ? "" : (run.kind.empty() ? "" : run.kind + ": ") + run.error,
                                                    run.animation});
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // A grader fault anywhere: the submission is not graded (its score would not be its own).
  if (interrupted || !graderReasons.empty()) {
    std::string reason;
    for (const std::string& g : graderReasons) reason += (reason.empty() ? "" : "; ") + g;
    GradeReport n = interrupted ? interruptedReport(lab, solution.display,
                                                    std::string("grading was interrupted (") +
                                                        interruptSignalName(interruptSignal()) + ")")
                                : graderErrorReport(lab, solution.display, reason, joined(shownGraderReasons, "; "));
    n.lanes = lanes;
    n.executionSeconds = seconds;
    return n;
  }
  std::vector<const RunRecord*> studentRecords;
  for (const auto& [key, run] : runs) studentRecords.push_back(&run);
  r.status = submissionStatus(studentRecords);
  // One problem a line; a message's own further lines indented, so they never pass for another.
  for (const std::string& p : problems) r.problem += (r.problem.empty() ? "" : "\n") + continuationIndented(p, "    ");
  r.shownProblem = shownRunProblems(lab, studentKeys, runs);
  r.executionSeconds = seconds;
  return r;
}

// ---- Formats ---------------------------------------------------------------------------------------

std::string textReport(const GradeReport& r, bool colour) {
  const char* green = colour ? "\033[32m" : "";
  const char* red = colour ? "\033[31m" : "";
  const char* yellow = colour ? "\033[33m" : "";
  const char* off = colour ? "\033[0m" : "";
  std::ostringstream os;
  // Every field escaped (grader/sandbox/untrusted.hpp): names on one line, messages and printed output
  // with their lines indented, so nothing a student wrote can start a line of the report.
  os << escapeName(r.title) << "\n";
  os << "submission: " << escapeName(r.submission) << "\n";
  std::size_t width = 10;
  for (const CheckReport& c : r.checks) width = std::max(width, escapeName(c.name).size());
  // Further lines deeper than the verdicts' column: a lab's message may quote a solution's text.
  const std::string problem = continuationIndented(escapeText(r.problem), "    ");
  if (r.graderError || r.interrupted) {
    // No check was judged: none is shown as failed.
    os << "\n" << yellow << (r.graderError ? "not graded: grader error: " : "not graded: ") << off << problem << "\n";
    if (r.graderError) os << "(not a verdict on the submission: the lab or the grader failed)\n";
    os << "\n";
    for (const CheckReport& c : r.checks) {
      const std::string pts = "-/" + fmtPoints(c.maxScore), name = escapeName(c.name);
      os << "  ----  " << pts << std::string(pts.size() < 7 ? 7 - pts.size() : 1, ' ') << name
         << std::string(width - name.size() + 2, ' ') << "[" << escapeName(c.visibility) << "]\n";
    }
    os << "\nscore: not graded (" << (r.graderError ? "grader error" : "interrupted") << ")\n";
    return os.str();
  }
  if (!r.graded) os << "\n" << red << "not graded: " << off << problem << "\n";
  os << "\n";
  for (const CheckReport& c : r.checks) {
    const bool partial = !c.passed && c.score > 0;
    const char* mark = c.passed ? "PASS" : partial ? "PART" : "FAIL";
    const char* col = c.passed ? green : partial ? yellow : red;
    std::string pts = fmtPoints(c.score) + "/" + fmtPoints(c.maxScore);
    const std::string name = escapeName(c.name);
    os << "  " << col << mark << off << "  " << pts << std::string(pts.size() < 7 ? 7 - pts.size() : 1, ' ')
       << name << std::string(width - name.size() + 2, ' ') << "[" << escapeName(c.visibility) << "]\n";
    if (!c.passed && !c.output.empty()) os << indent(escapeText(c.output), "        ");
  }
  os << "\nscore: " << fmtPoints(r.score) << "/" << fmtPoints(r.maxScore) << "\n";
  return os.str();
}

namespace {

// A test's status as Gradescope reads it: "passed" for full marks, "failed" for none, and left
// out for partial credit, so that Gradescope shows the score it got rather than a red failure.
// A 0-point test always has one (Gradescope counts a 0-point test without it as passed).
void setTestStatus(Json& t, const CheckReport& c) {
  const bool partial = c.maxScore > 0 && c.score > 0 && c.score < c.maxScore;
  if (!partial) t["status"] = c.passed ? "passed" : "failed";
}

}  // namespace

std::string resultsJson(const GradeReport& r) {
  if (r.graderError || r.interrupted)
    return graderErrorResultsJson(r.interrupted ? r.shownProblem + " (the grader was stopped)"
                                  : r.shownProblem.empty() ? "see the grader's log (osclab's stderr)"
                                                           : r.shownProblem,
                                  r.labId, r.maxScore, r.executionSeconds);
  Json tests = Json::array();
  // Not graded (nothing to grade, a refused submission): no check was judged; the top-level
  // output says why once, rather than one identical failed test per check.
  for (const CheckReport& c : r.graded ? r.checks : std::vector<CheckReport>{}) {
    Json t;
    t["score"] = c.score;
    t["max_score"] = c.maxScore;
    setTestStatus(t, c);
    t["name"] = escapeName(c.name);
    t["number"] = escapeName(c.number);
    t["output"] = escapeText(c.output);
    t["output_format"] = "text";
    Json tags = Json::array();
    for (const std::string& tag : c.tags) tags.push_back(escapeName(tag));
    t["tags"] = std::move(tags);
    t["visibility"] = escapeName(c.visibility);
    t["extra_data"] = Json{{"experiment", escapeName(c.experiment)}, {"grader_problem", c.graderProblem}};
    tests.push_back(std::move(t));
  }
  std::string output = escapeName(r.title) + "\nSubmission: " + escapeName(r.submission) + "\nScore: " +
                       fmtPoints(r.score) + "/" + fmtPoints(r.maxScore) + "\n";
  if (!r.shownProblem.empty())
    output += (r.graded ? "\nProblems in your code:\n" : "\nNot graded: ") + escapeText(r.shownProblem) + "\n";
  Json j;
  j["score"] = r.score;
  j["execution_time"] = std::round(r.executionSeconds * 1000) / 1000;
  j["output"] = output;
  j["output_format"] = "text";
  j["test_output_format"] = "text";
  j["visibility"] = escapeName(r.visibility);
  j["stdout_visibility"] = "hidden";
  j["extra_data"] = Json{{"lab", escapeName(r.labId)}, {"max_score", r.maxScore}, {"graded", r.graded},
                         {"status", escapeName(r.status)}, {"grader", "osclab"}};
  j["tests"] = std::move(tests);
  j["leaderboard"] = Json::array();
  return dumpJson(j, 2) + "\n";
}

std::string graderErrorResultsJson(const std::string& reason, const std::string& labId, double maxScore,
                                   double executionSeconds) {
  Json j;
  j["score"] = 0;
  j["execution_time"] = std::round(executionSeconds * 1000) / 1000;
  // Why is not said here: the reason may be about a hidden check (extra_data keeps a reason that
  // says nothing hidden; the instructor's log, osclab's stderr, has the full one).
  j["output"] = "Not graded: grader error. The autograder could not grade this submission because the lab or the "
                "grader failed, not because of your code; please tell your instructor.\n";
  j["output_format"] = "text";
  j["test_output_format"] = "text";
  j["visibility"] = "visible";
  j["stdout_visibility"] = "hidden";
  Json extra{{"grader", "osclab"}, {"graded", false}, {"status", "grader_error"}, {"grader_error", escapeText(reason)}};
  if (!labId.empty()) extra["lab"] = labId;
  if (maxScore >= 0) extra["max_score"] = maxScore;
  j["extra_data"] = std::move(extra);
  j["tests"] = Json::array();  // no check was judged, so none is shown as failed
  j["leaderboard"] = Json::array();
  return dumpJson(j, 2) + "\n";
}

std::string failureResultsJson(const std::string& reason) { return graderErrorResultsJson(reason); }

namespace {

// XML's five entities over text already escaped (escapeText or escapeName: valid UTF-8, no
// control character but newline and tab, so nothing XML 1.0 forbids).
std::string xmlEntities(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += ch;
    }
  }
  return out;
}

std::string xmlEscape(const std::string& s) { return xmlEntities(escapeText(s)); }       // element text
std::string xmlAttribute(const std::string& s) { return xmlEntities(escapeName(s)); }    // one line

// JUnit reaches students (a CI run, an LMS plug-in): a check that is not visible appears there by
// name and points only, as on Gradescope; its message, what it expected and what the solution
// printed (which may quote the hidden inputs it was given) are the instructor's (results.json's
// hidden tests, the terminal report).
bool shownToStudents(const CheckReport& c) { return c.visibility == "visible"; }

std::string shownOutput(const CheckReport& c) {
  if (shownToStudents(c) || c.graderProblem) return c.output;  // a grader problem's is shownProblem's
  return "Test Failed (a hidden check: what it expected and what it saw are for your instructor)";
}

std::string seconds3(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", s);
  return buf;
}

}  // namespace

std::string junitXml(const GradeReport& r) {
  int failures = 0, errors = 0;
  double time = 0;
  for (const CheckReport& c : r.checks) {
    if (!c.passed) (c.graderProblem ? errors : failures)++;
    time += c.seconds;
  }
  std::ostringstream os;
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  os << "<testsuites name=\"osclab\" tests=\"" << r.checks.size() << "\" failures=\"" << failures << "\" errors=\""
     << errors << "\" time=\"" << seconds3(time) << "\">\n";
  os << "  <testsuite name=\"" << xmlAttribute(r.labId) << "\" tests=\"" << r.checks.size() << "\" failures=\""
     << failures << "\" errors=\"" << errors << "\" time=\"" << seconds3(time) << "\">\n";
  os << "    <properties>\n";
  os << "      <property name=\"title\" value=\"" << xmlAttribute(r.title) << "\"/>\n";
  os << "      <property name=\"submission\" value=\"" << xmlAttribute(r.submission) << "\"/>\n";
  os << "      <property name=\"score\" value=\"" << fmtPoints(r.score) << "\"/>\n";
  os << "      <property name=\"max_score\" value=\"" << fmtPoints(r.maxScore) << "\"/>\n";
  os << "    </properties>\n";
  for (const CheckReport& c : r.checks) {
    os << "    <testcase name=\"" << xmlAttribute(c.name) << "\" classname=\"" << xmlAttribute(r.labId + "." + c.experiment)
       << "\" time=\"" << seconds3(c.seconds) << "\">\n";
    os << "      <properties>\n";
    os << "        <property name=\"number\" value=\"" << xmlAttribute(c.number) << "\"/>\n";
    os << "        <property name=\"points\" value=\"" << fmtPoints(c.score) << "\"/>\n";
    os << "        <property name=\"max_points\" value=\"" << fmtPoints(c.maxScore) << "\"/>\n";
    os << "        <property name=\"visibility\" value=\"" << xmlAttribute(c.visibility) << "\"/>\n";
    os << "      </properties>\n";
    if (!c.passed) {
      const std::string output = shownOutput(c);
      const std::string first = output.substr(0, output.find('\n'));
      os << "      <" << (c.graderProblem ? "error" : "failure") << " message=\"" << xmlAttribute(first) << "\" type=\""
         << (c.graderProblem ? "grader" : "check") << "\">" << xmlEscape(output) << "</"
         << (c.graderProblem ? "error" : "failure") << ">\n";
    }
    if (!c.printed.empty() && shownToStudents(c))
      os << "      <system-out>" << xmlEscape(c.printed) << "</system-out>\n";
    os << "    </testcase>\n";
  }
  os << "  </testsuite>\n</testsuites>\n";
  return os.str();
}

// ---- A class at once -----------------------------------------------------------------------------

namespace {

std::string csvQuoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string csvField(const std::string& s) {
  return s.find_first_of(",\"\n\r") == std::string::npos ? s : csvQuoted(s);
}

// A gradebook's text cell (student, file, status, reason, headers): escaped as a name, then
// guarded against formula injection (OWASP, "CSV Injection"): a spreadsheet takes a cell that
// starts with = + - @ (or tab or CR, or those after spaces) for a formula, so such a cell gets a
// leading ' and quotes, which spreadsheets show as text. Numeric cells (scores, points) are
// written as numbers and never pass through here, so a negative score still reads as a number.
std::string csvText(const std::string& s) {
  const std::string cell = escapeName(s);
  const std::size_t first = cell.find_first_not_of(' ');
  const bool formula = first != std::string::npos && std::strchr("=+-@\t\r", cell[first]) != nullptr;
  return formula ? csvQuoted("'" + cell) : csvField(cell);
}

// The reason of a row on one line: lines joined with spaces, at most 300 bytes, cut between
// characters (the text is escaped, so valid UTF-8).
std::string oneLine(const std::string& text) {
  std::string s = escapeText(text);
  std::replace(s.begin(), s.end(), '\n', ' ');
  if (s.size() <= 300) return s;
  std::size_t cut = 297;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xc0) == 0x80) --cut;
  return s.substr(0, cut) + "...";
}

std::string duration(double s) {
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dh%02dm", int(s) / 3600, (int(s) % 3600) / 60);
  return buf;
}

}  // namespace

std::string gradebookCsv(const Lab& lab, const std::vector<BatchRow>& rows) {
  std::ostringstream os;
  os << "student,file,score,max_score,status,reason";
  for (const Check& c : lab.checks) os << "," << csvText(c.name + " (" + fmtPoints(c.points) + ")");
  os << "\n";
  for (const BatchRow& r : rows) {
    // No verdict (not graded, a grader error, interrupted): empty cells, never zeros an import
    // would record as the student's score.
    const bool verdict = r.status != "not_graded" && r.status != "grader_error" && r.status != "interrupted";
    os << csvText(r.student) << "," << csvText(r.file) << "," << (verdict ? fmtPoints(r.report.score) : "") << ","
       << fmtPoints(lab.totalPoints()) << "," << csvText(r.status) << "," << csvText(oneLine(r.reason));
    for (std::size_t i = 0; i < lab.checks.size(); ++i)
      os << "," << (!verdict ? "" : i < r.report.checks.size() ? fmtPoints(r.report.checks[i].score) : "0");
    os << "\n";
  }
  return os.str();
}

namespace {

// What the class's reference process could not do (a write of its results file that failed),
// in a page shared with the submission processes forked after it: they read it once it exited.
struct ReferenceFailure {
  char message[1024];
};

void copyMessage(ReferenceFailure* f, const std::string& m) {
  if (!f) return;
  const std::size_t n = std::min(m.size(), sizeof f->message - 1);
  std::memcpy(f->message, m.data(), n);
  f->message[n] = '\0';
}

// The temporary folder of a batch, in $TMPDIR (the command points it at its own folder).
std::string makeBatchFolder() {
  const char* base = std::getenv("TMPDIR");
  std::string pattern = std::string(base && *base ? base : "/tmp") + "/osclab-grade-XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data()))
    throw std::runtime_error("cannot create a temporary folder from '" + pattern + "': " + std::strerror(errno));
  return buf.data();
}

}  // namespace

void checkOutputFolder(const std::string& dir) {
  const std::string shown = displayPath(dir);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw std::runtime_error("'" + shown + "' is a file, expected a folder to write into");
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create the folder '" + shown + "': " + ec.message());
  const std::string probe = (fs::path(dir) / (".osclab-probe." + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) throw std::runtime_error("cannot write into the folder '" + shown + "': " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

void checkOutputFile(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw std::runtime_error("'" + displayPath(path) + "' is a folder, expected the name of a file to write");
  const fs::path parent = fs::path(path).parent_path();
  checkOutputFolder(parent.empty() ? "." : parent.string());
}

namespace {

// "'a', 'b'" (at most 5 named, then "and N more").
std::string quotedPaths(const std::vector<std::pair<std::string, std::string>>& files, std::size_t from,
                        std::size_t to) {
  std::string s;
  for (std::size_t i = from; i < to && i < from + 5; ++i) s += (i == from ? "'" : ", '") + displayPath(files[i].first) + "'";
  if (to - from > 5) s += " and " + std::to_string(to - from - 5) + " more";
  return s;
}

// Two entries with one path would share a temporary file and overwrite each other's result.
void refuseSharedPaths(const std::vector<std::pair<std::string, std::string>>& files) {
  std::set<std::string> seen;
  for (const auto& f : files)
    if (!seen.insert(fs::path(f.first).lexically_normal().string()).second)
      throw WriteError("two results would be written to '" + displayPath(f.first) +
                       "' (one would overwrite the other); nothing was written");
}

}  // namespace

void writeFilesWhole(const std::vector<std::pair<std::string, std::string>>& files) {
  refuseSharedPaths(files);
  std::vector<std::string> staged;
  auto unstage = [&](std::size_t from) {
    for (std::size_t i = from; i < staged.size(); ++i) std::remove(staged[i].c_str());
  };
  const std::string suffix = ".tmp." + std::to_string(::getpid());
  const std::string none = files.size() == 1 ? "; it was not written" : "; none of the " + std::to_string(files.size()) +
                                                                            " files was written";
  for (const auto& [path, content] : files) {
    const std::string tmp = path + suffix;
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) {
      const std::string why = std::strerror(errno);
      unstage(0);
      throw WriteError("cannot write '" + displayPath(path) + "': " + why + none);
    }
    staged.push_back(tmp);
    const bool written = std::fwrite(content.data(), 1, content.size(), f) == content.size();
    const int writeErrno = errno;
    const bool closed = std::fclose(f) == 0;
    if (!written || !closed) {
      const std::string why = std::strerror(!written ? writeErrno : errno);
      unstage(0);
      throw WriteError("cannot write '" + displayPath(path) + "': " + why + none);
    }
  }
  // Every file is staged whole: now the renames, which leave each file old or new, never half.
  for (std::size_t i = 0; i < files.size(); ++i)
    if (std::rename(staged[i].c_str(), files[i].first.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      unstage(i);
      throw WriteError("cannot write '" + displayPath(files[i].first) + "': " + why +
                       (i == 0 ? none
                               : "; written before it: " + quotedPaths(files, 0, i) + "; not written: " +
                                     quotedPaths(files, i, files.size())));
    }
}

std::vector<BatchRow> gradeBatch(const Lab& lab, const std::string& folder, const BatchOptions& options) {
  const std::vector<ClassEntry> entries = listClass(folder);
  std::vector<BatchRow> rows(entries.size());
  std::vector<bool> finished(entries.size(), false);
  for (const std::string& dir : {options.jsonDirectory, options.junitDirectory})
    if (!dir.empty()) checkOutputFolder(dir);  // before any run

  // Reference runs once for the whole class, computed by a separate process into a private
  // file: neither this process nor the graders' workers hold them while students' code runs.
  std::vector<RunKey> referenceKeys;
  double perSubmission = 0;
  for (const Check& c : lab.checks) {
    RunKey k = lab.runOf(c);
    if (c.usesReference) referenceKeys.push_back(k);
    const Experiment& e = lab.experiments[static_cast<std::size_t>(c.experimentIndex)];
    perSubmission += e.seconds > 0 ? e.seconds : lab.limits.seconds;
  }
  const std::string tmpdir = makeBatchFolder();
  struct RemoveFolder {
    std::string path;
    ~RemoveFolder() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  } removeTmp{tmpdir};
  const std::string refFile = tmpdir + "/references.json";
  void* page = ::mmap(nullptr, sizeof(ReferenceFailure), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  ReferenceFailure* refFailure = page == MAP_FAILED ? nullptr : new (page) ReferenceFailure{};
  struct Unmap {
    void* page;
    ~Unmap() {
      if (page != MAP_FAILED) ::munmap(page, sizeof(ReferenceFailure));
    }
  } unmap{page};
  // The reference process takes one of the `jobs` slots and runs beside the first submissions:
  // they need its runs only after their own. It holds the write end of `refDone`; its exit (end
  // of file there) tells the submission processes started before then that the file is complete.
  int refDone[2];
  if (::pipe(refDone) != 0) throw std::runtime_error(std::string("pipe failed: ") + std::strerror(errno));
  std::cout.flush();
  std::fflush(nullptr);
  const pid_t parent = ::getpid();
  pid_t refPid = fork();
  if (refPid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (refPid == 0) {
    ::close(refDone[0]);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) std::_Exit(1);
    int code = 0;
    try {
      auto refs = computeReferences(lab, options.outputDirectory)(referenceKeys);
      Json j = Json::object();
      for (const auto& [k, rec] : refs) j[k] = rec.toJson();
      writeFileAtomically(refFile, dumpJson(j));  // whole or not at all: readers see no half file
    } catch (const std::exception& e) {
      copyMessage(refFailure, e.what());
      code = 1;
    } catch (...) {
      copyMessage(refFailure, "unknown error");
      code = 1;
    }
    std::_Exit(code);
  }
  ::close(refDone[1]);
  int refFd = refDone[0];  // open while the reference process runs; -1 once it has been reaped
  std::string refProblem;  // set once the reference process failed: every later submission is not graded

  // In a submission's process, after its own runs: wait for the reference process (if it was
  // still running when this submission started), then read its file.
  ReferenceProvider fromFile = [&](const std::vector<RunKey>& keys) {
    std::map<std::string, RunRecord> out;
    if (refFd >= 0) {
      char c;
      while (::read(refFd, &c, 1) < 0 && errno == EINTR) {
      }
    }
    Json j;
    {
      std::ifstream in(refFile);
      if (in) j = Json::parse(in, nullptr, false);
    }
    const std::string failure = refFailure ? refFailure->message : "";
    for (const RunKey& k : keys) {
      if (j.is_object() && j.contains(k.key())) {
        out[k.key()] = RunRecord::fromJson(j[k.key()]);
      } else {
        RunRecord r;
        r.kind = "grader error";
        r.error = failure.empty() ? "the class's reference results could not be computed"
                                  : "the class's reference results could not be saved: " + failure;
        out[k.key()] = r;
      }
    }
    return out;
  };

  // A hang guard above every worker's own (kWallGuardFactor times its CPU limit).
  const double limit = options.submissionSeconds > 0 ? options.submissionSeconds
                                                     : perSubmission * kWallGuardFactor + 30;
  const bool tty = options.progress && isatty(STDERR_FILENO);
  const auto start = std::chrono::steady_clock::now();
  std::size_t next = 0, done = 0;

  struct Slot {
    pid_t pid;
    int fd;
    std::size_t entry;
    std::string data;
    std::chrono::steady_clock::time_point started;
    bool killed = false;
  };
  std::vector<Slot> running;
  const int jobs = std::max(1, options.jobs);

  auto progress = [&](const BatchRow& row) {
    if (!options.progress) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double eta = done ? elapsed / double(done) * double(entries.size() - done) : 0;
    if (tty) {
      const int width = 30;
      const int fill = entries.empty() ? width : int(width * done / entries.size());
      std::fprintf(stderr, "\r  grading [%s%s] %zu/%zu  elapsed %s  ETA %s   ", std::string(fill, '#').c_str(),
                   std::string(width - fill, '.').c_str(), done, entries.size(), duration(elapsed).c_str(),
                   duration(eta).c_str());
      if (done == entries.size()) std::fprintf(stderr, "\n");
    } else {
      std::fprintf(stderr, "graded %zu/%zu %s: %s/%s %s (ETA %s)\n", done, entries.size(), row.student.c_str(),
                   fmtPoints(row.report.score).c_str(), fmtPoints(lab.totalPoints()).c_str(), row.status.c_str(),
                   duration(eta).c_str());
    }
    std::fflush(stderr);
  };

  auto setRow = [&](std::size_t i, GradeReport report, const std::string& status, const std::string& reason) {
    BatchRow& row = rows[i];
    row.student = entries[i].student;
    row.report = std::move(report);
    row.status = status;
    row.reason = reason;
    row.file = row.report.submission.empty() ? shownPath(entries[i].path) : row.report.submission;
    finished[i] = true;
    ++done;
    progress(row);
  };

  auto launch = [&](std::size_t i) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error(std::string("pipe failed: ") + std::strerror(errno));
    std::cout.flush();
    std::fflush(nullptr);
    pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
    if (pid == 0) {
      ::close(fds[0]);
      for (const Slot& s : running) ::close(s.fd);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // the batch died: so does this grader (and its workers)
      if (::getppid() != parent) std::_Exit(1);
      int devnull = ::open("/dev/null", O_WRONLY);
      if (devnull >= 0) {
        dup2(devnull, STDOUT_FILENO);
        dup2(devnull, STDERR_FILENO);
      }
      const std::string out = options.outputDirectory.empty() ? "" : options.outputDirectory + "/graded/" + entries[i].name;
      const GradeReport report = gradeOneSubmission(lab, entries[i].path, fromFile, out, 1);
      writeAll(fds[1], dumpJson(report.toJson()));
      ::close(fds[1]);
      std::_Exit(0);
    }
    ::close(fds[1]);
    running.push_back(Slot{pid, fds[0], i, {}, std::chrono::steady_clock::now()});
  };

  auto finish = [&](Slot& s, int status) {
    const std::string path = shownPath(entries[s.entry].path);
    Json j = Json::parse(s.data, nullptr, false);
    if (s.killed) {
      // Every run has its own limit: a submission's grading that outlives all of them together is
      // the grader's or the machine's problem, never the student's score.
      const std::string reason = "grading took longer than " + duration(limit) +
                                 " (its runs' limits together, twice, plus 30 s) and was stopped";
      setRow(s.entry, graderErrorReport(lab, path, reason), "grader_error", reason);
    } else if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && j.is_object()) {
      GradeReport report = GradeReport::fromJson(j);
      const std::string st = report.status, reason = report.problem;
      setRow(s.entry, std::move(report), st, reason);
    } else {
      const std::string reason = WIFSIGNALED(status)
                                     ? "the grading process died of signal " + std::to_string(WTERMSIG(status))
                                     : "the grading process failed without a report";
      setRow(s.entry, graderErrorReport(lab, path, reason), "grader_error", reason);
    }
  };

  auto reapReference = [&] {
    int status = 0;
    while (waitpid(refPid, &status, 0) < 0 && errno == EINTR) {
    }
    ::close(refFd);
    refFd = -1;
    if (!referenceKeys.empty() && !(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
      const std::string failure = refFailure ? refFailure->message : "";
      refProblem = failure.empty() ? "the class's reference results could not be computed"
                                   : "the class's reference results could not be saved: " + failure;
    }
  };

  while ((next < entries.size() || !running.empty() || refFd >= 0) && !interruptSignal()) {
    const int busy = static_cast<int>(running.size()) + (refFd >= 0 ? 1 : 0);
    for (int free = jobs - busy; free > 0 && next < entries.size() && !interruptSignal(); --free) {
      if (!entries[next].refusal.empty()) {  // two submissions under one name: the instructor's call
        const std::size_t i = next++;
        setRow(i, ungradedReport(lab, shownPath(entries[i].path), entries[i].refusal), "not_graded",
               entries[i].refusal);
        ++free;
        continue;
      }
      if (!refProblem.empty()) {
        // Without the class's reference results no check that reads them can be judged.
        const std::size_t i = next++;
        std::string file = entries[i].path;
        try {
          file = findSolutionFile(lab, file);
        } catch (const std::exception&) {
        }
        setRow(i, graderErrorReport(lab, shownPath(file), refProblem), "grader_error", refProblem);
        ++free;
        continue;
      }
      launch(next++);
    }
    if (interruptSignal()) break;
    std::vector<pollfd> pfds;
    for (const Slot& s : running) pfds.push_back(pollfd{s.fd, POLLIN, 0});
    if (refFd >= 0) pfds.push_back(pollfd{refFd, POLLIN, 0});
    if (pfds.empty()) continue;
    if (::poll(pfds.data(), pfds.size(), 200) < 0 && errno == EINTR) continue;
    if (refFd >= 0 && (pfds.back().revents & (POLLIN | POLLHUP | POLLERR))) {
      // The reference process exited: its slot is free (later submissions find the file complete).
      reapReference();
    }
    if (refFd < 0 && pfds.size() > running.size()) pfds.pop_back();
    const auto now = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < running.size();) {
      Slot& s = running[k];
      bool eof = false;
      if (pfds[k].revents & (POLLIN | POLLHUP | POLLERR)) {
        char buf[65536];
        ssize_t n = ::read(s.fd, buf, sizeof buf);
        if (n > 0)
          s.data.append(buf, static_cast<std::size_t>(n));
        else if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN))
          eof = true;
      }
      if (!eof && !s.killed && std::chrono::duration<double>(now - s.started).count() > limit) {
        ::kill(s.pid, SIGKILL);
        s.killed = true;
      }
      if (eof || s.killed) {
        int status = 0;
        while (waitpid(s.pid, &status, 0) < 0 && errno == EINTR) {
        }
        ::close(s.fd);
        s.fd = -1;
        if (interruptSignal()) break;  // what it sent after the signal is not a finished grade
        finish(s, status);
        running.erase(running.begin() + static_cast<long>(k));
        pfds.erase(pfds.begin() + static_cast<long>(k));
        continue;
      }
      ++k;
    }
  }

  if (const int sig = interruptSignal()) {
    if (tty && done < entries.size()) std::fprintf(stderr, "\n");  // end the progress bar's line
    // Stopped: the signal handler has killed every child; reap them, keep the finished rows.
    for (const Slot& s : running) {
      ::kill(s.pid, SIGKILL);
      int status = 0;
      while (waitpid(s.pid, &status, 0) < 0 && errno == EINTR) {
      }
      if (s.fd >= 0) ::close(s.fd);
    }
    running.clear();
    if (refFd >= 0) {
      ::kill(refPid, SIGKILL);
      reapReference();
    }
    const std::string reason = std::string("grading was interrupted (") + interruptSignalName(sig) +
                               ") before this submission was finished";
    for (std::size_t i = 0; i < entries.size(); ++i)
      if (!finished[i]) {
        BatchRow& row = rows[i];
        row.student = entries[i].student;
        row.report = interruptedReport(lab, shownPath(entries[i].path), reason);
        row.status = "interrupted";
        row.reason = reason;
        row.file = shownPath(entries[i].path);
      }
  }

  // The per-student files and the gradebook: all staged whole, then renamed, the gradebook last
  // (a failure on the way leaves no gradebook that lists a file not written).
  std::vector<std::pair<std::string, std::string>> files;
  for (const BatchRow& row : rows) {
    if (row.status == "interrupted") continue;
    if (!options.jsonDirectory.empty())
      files.emplace_back((fs::path(options.jsonDirectory) / (row.student + ".json")).string(), resultsJson(row.report));
    if (!options.junitDirectory.empty())
      files.emplace_back((fs::path(options.junitDirectory) / (row.student + ".xml")).string(), junitXml(row.report));
  }
  if (!options.gradebook.empty()) files.emplace_back(options.gradebook, gradebookCsv(lab, rows));
  writeFilesWhole(files);
  return rows;
}

}  // namespace osclab::grader
