// JUnit XML of one submission (junitXml, grading.hpp): a test case per check, hidden checks by
// name and points only.
#include <cstdio>
#include <sstream>

#include "grader/grading/grading.hpp"
#include "grader/grading/report_text.hpp"
#include "grader/sandbox/untrusted.hpp"

namespace osclab::grader {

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

}  // namespace osclab::grader
