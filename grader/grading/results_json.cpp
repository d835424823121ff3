// Gradescope's results.json of one submission, and of a submission the grader could not grade
// (resultsJson, graderErrorResultsJson, grading.hpp; the format is docs/grading.md's).
#include <cmath>

#include "grader/grading/grading.hpp"
#include "grader/grading/report_text.hpp"
#include "grader/sandbox/untrusted.hpp"

namespace osclab::grader {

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

}  // namespace osclab::grader
