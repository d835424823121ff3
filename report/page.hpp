// report.html: one self-contained page about a practice run or a graded submission (the lab,
// the solution, the table of experiments, the checks with their points and, for every
// experiment, an animation of its runs with a time slider and the time-series plots with a
// cursor). Opens from disk with no network: the script and the style are inline, the plots
// inline SVG, the runs inline JSON. Every text from a lab or a solution is HTML-escaped (a
// solution's file name or printed line is untrusted: it cannot add markup or script).
#pragma once

#include <string>
#include <vector>

#include "report/animation.hpp"

namespace osclab::report {

struct CheckLine {
  std::string verdict;  // "PASS", "PART", "FAIL", "----" (not graded: a grader error)
  std::string points;   // "2/3"
  std::string name;
  std::string detail;   // what was expected and seen (failures), or why not graded
};

/// The runs of one experiment (the simulations it made, overlaid in one animation).
struct ExperimentView {
  std::string name, task;
  std::string problem;  // the run failed: what happened (no animation then, or a partial one)
  Json capture;         // Capture::take() of its run; null when nothing was captured
};

struct ReportPage {
  std::string title;
  std::string handoutHref, handoutName;       // href relative to the report's folder
  std::string solution;                       // the file that ran, as displayed
  std::string solutionNote;                   // "the reference solution", "yours", "graded"
  std::vector<std::string> functions;         // "jacobian(q, l1, l2) -> J  [2 points]"
  std::vector<std::vector<std::string>> table;  // the header row first
  std::vector<std::string> notes;             // diverged runs, errors, printed output
  std::vector<std::string> summary;           // the lab's own summary lines
  std::vector<CheckLine> checks;
  std::string score;                          // "visible score: 9/12"
  std::vector<ExperimentView> experiments;
  std::vector<std::string> files;             // paths relative to the report's folder
};

/// The page as HTML text.
std::string renderHtml(const ReportPage& page);

/// Writes `folder`/report.html whole or not at all (writeFileAtomically); returns its path.
/// Throws std::runtime_error naming the file when it cannot be written.
std::string writeReport(const std::string& folder, const ReportPage& page);

/// `text` with & < > " ' replaced by character references: safe inside elements and quoted
/// attributes.
std::string escapeHtml(const std::string& text);

/// `json` as text that may stand inside <script type="application/json">: < > & written as
/// \u003c \u003e \u0026, so no "</script>" or "<!--" can end or change the element.
std::string scriptSafeJson(const Json& json);

/// `path` with every byte but letters, digits and / . _ - ~ percent-encoded (an href).
std::string percentEncode(const std::string& path);

/// `path` relative to `fromFolder` (both as given, made absolute against the current folder),
/// with '/' separators: an href that works when the page is opened from disk.
std::string relativeHref(const std::string& path, const std::string& fromFolder);

}  // namespace osclab::report
