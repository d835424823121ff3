// report.html of a graded submission (grading.hpp, gradePage): the verdicts as the terminal
// report gives them, and the visible checks' runs animated.
#include <cmath>
#include <cstdio>

#include "grader/grading/grading.hpp"
#include "grader/lab/lab.hpp"

namespace osclab::grader {

namespace {

std::string points(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, std::abs(x - std::round(x)) < 1e-9 ? "%.0f" : "%.2f", x);
  return buf;
}

}  // namespace

report::ReportPage gradePage(const Lab& lab, const GradeReport& r, const std::string& outputDirectory) {
  report::ReportPage p;
  p.title = r.title.empty() ? lab.title : r.title;
  if (!lab.handout.empty())
    p.handoutHref = report::relativeHref(lab.handout, outputDirectory), p.handoutName = displayPath(lab.handout);
  p.solution = r.submission;
  p.solutionNote = "(graded: every check, hidden ones included)";
  for (const StudentFunction& f : lab.functions)
    p.functions.push_back(f.name + "(" + f.receives + ")" + (f.returns.empty() ? "" : " -> " + f.returns) +
                          (f.points >= 0 ? "  [" + points(f.points) + (points(f.points) == "1" ? " point]" : " points]") : ""));
  // The page may reach the student: what it says of problems and checks is what results.json shows
  // them (GradeReport::shownProblem; a hidden check by name and points only).
  const bool judged = !r.graderError && !r.interrupted;
  if (r.graderError)
    p.notes.push_back("not graded: grader error" + (r.shownProblem.empty() ? std::string() : ": " + r.shownProblem));
  else if (!r.shownProblem.empty())
    p.notes.push_back(std::string(r.interrupted ? "not graded: " : "") + r.shownProblem);
  for (const CheckReport& c : r.checks) {
    const bool partial = !c.passed && c.score > 0;
    report::CheckLine line;
    line.verdict = !judged ? "----" : c.passed ? "PASS" : partial ? "PART" : "FAIL";
    line.points = (judged ? points(c.score) : "-") + "/" + points(c.maxScore);
    line.name = c.name + "  [" + c.visibility + "]";
    if (judged && !c.passed) line.detail = c.visibility == "visible" ? c.output : "(a hidden check: its details are for your instructor)";
    p.checks.push_back(line);
  }
  p.score = judged ? "score: " + points(r.score) + "/" + points(r.maxScore)
                   : std::string("score: not graded (") + (r.graderError ? "grader error" : "interrupted") + ")";
  p.experiments = r.animations;
  return p;
}

}  // namespace osclab::grader
