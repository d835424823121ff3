// Small text helpers the grading reports share (the terminal report, results.json, JUnit, the
// gradebook, the batch's progress): points as the reports print them, indented continuation
// lines. Internal to grader/grading.
#pragma once

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

namespace osclab::grader {

/// Points as the reports show them: "3" for a whole number, "2.50" otherwise.
inline std::string fmtPoints(double x) {
  char buf[32];
  if (std::abs(x - std::round(x)) < 1e-9)
    std::snprintf(buf, sizeof buf, "%.0f", x);
  else
    std::snprintf(buf, sizeof buf, "%.2f", x);
  return buf;
}

/// `text` with every line after the first indented by `pad`.
inline std::string continuationIndented(const std::string& text, const std::string& pad) {
  std::string out;
  for (char c : text) {
    out += c;
    if (c == '\n') out += pad;
  }
  return out;
}

/// Every line of `text` indented by `pad`, each ending in a newline.
inline std::string indent(const std::string& text, const std::string& pad) {
  std::string out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out += pad + line + "\n";
  return out;
}

}  // namespace osclab::grader
