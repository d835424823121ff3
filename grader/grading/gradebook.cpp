// A class's gradebook (gradebookCsv, grading.hpp): one CSV row per student, every text cell
// escaped and guarded against formula injection.
#include <algorithm>
#include <cstring>
#include <sstream>

#include "grader/grading/grading.hpp"
#include "grader/grading/report_text.hpp"
#include "grader/sandbox/untrusted.hpp"

namespace osclab::grader {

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

}  // namespace osclab::grader
