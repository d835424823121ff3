// The terminal's report of one graded submission (textReport, grading.hpp).
#include <algorithm>
#include <sstream>

#include "grader/grading/grading.hpp"
#include "grader/grading/report_text.hpp"
#include "grader/sandbox/untrusted.hpp"

namespace osclab::grader {

std::string textReport(const GradeReport& r, bool colour) {
  const char* green = colour ? "\033[32m" : "";
  const char* red = colour ? "\033[31m" : "";
  const char* yellow = colour ? "\033[33m" : "";
  const char* off = colour ? "\033[0m" : "";
  std::ostringstream os;
  // Every field escaped (grader/untrusted.hpp): names on one line, messages and printed output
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

}  // namespace osclab::grader
