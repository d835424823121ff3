// The practice run (see practice.hpp).
#include "grader/practice/practice.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include "engine/recording.hpp"
#include "grader/sandbox/interrupt.hpp"
#include "grader/lab/runner.hpp"
#include "grader/sandbox/untrusted.hpp"
#include "report/page.hpp"

extern "C" {
#include <lauxlib.h>
}

namespace fs = std::filesystem;

namespace osclab::grader {

namespace {

std::string fmtPoints(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, std::abs(x - std::round(x)) < 1e-9 ? "%.0f" : "%.2f", x);
  return buf;
}

// "1 point", "3 points", "0.50 points".
std::string pointsCount(double x) { return fmtPoints(x) + (fmtPoints(x) == "1" ? " point" : " points"); }

std::string pad(const std::string& s, std::size_t w) { return s.size() >= w ? s : s + std::string(w - s.size(), ' '); }

std::string indent(const std::string& text, const std::string& p) {
  std::string out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out += p + line + "\n";
  return out;
}

// A note under the table as the terminal shows it: escaped (escapeText: no control character, no
// bidirectional override can move or reorder a line), its first line at the notes' column and
// every further line below it, deeper (4): a student's error or event detail spread over lines
// never starts a line at the verdicts' column (2) or the score's (0).
std::string noteLines(const std::string& note) {
  const std::string text = escapeText(note);
  std::string out = "  ";
  for (char c : text) {
    out += c;
    if (c == '\n') out += "    ";
  }
  return out + "\n";
}

// A reason without the lab's traceback, unless asked for (--verbose).
std::string firstLine(const std::string& reason, bool verbose) {
  const auto p = reason.find("\nstack traceback:");
  return verbose || p == std::string::npos ? reason : reason.substr(0, p);
}

double summaryNumber(const Json& s, const char* key) {
  auto it = s.find(key);
  return it == s.end() ? std::nan("") : jsonNumber(*it);
}

std::string withoutPrefix(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0 ? s.substr(prefix.size()) : s;
}

// The singular poses a run met, as notes under the table: they explain an arm that did not
// move or that flipped its elbow. The plant's "singularity_crossed" events (det J changed sign
// between two samples) in one note, the first in full; the controller's "singularity" events
// (it met a singular J) in another.
void singularityNotes(const std::string& experiment, const Json& summary, std::vector<std::string>& notes) {
  auto it = summary.find("events");
  if (it == summary.end() || !it->is_array()) return;
  std::vector<const Json*> crossed, met;
  bool unlisted = false;  // the engine stops listing crossings after a number of them
  for (const Json& e : *it) {
    const std::string kind = e.value("kind", "");
    const std::string detail = e.value("detail", "");
    if (kind == "singularity_crossed" && detail.rfind("more than", 0) == 0) unlisted = true;
    else if (kind == "singularity_crossed") crossed.push_back(&e);
    else if (kind == "singularity") met.push_back(&e);
  }
  if (crossed.size() == 1) notes.push_back(experiment + ": " + crossed[0]->value("detail", ""));
  if (crossed.size() > 1)
    notes.push_back(experiment + ": the arm passed through a singular pose " +
                    (unlisted ? "more than " + std::to_string(crossed.size()) + " times from t = " +
                                    formatNumber(summaryNumber(*crossed.front(), "t")) +
                                    " s on (result.events lists the first " + std::to_string(crossed.size()) + ")"
                              : std::to_string(crossed.size()) + " times between t = " +
                                    formatNumber(summaryNumber(*crossed.front(), "t")) + " s and t = " +
                                    formatNumber(summaryNumber(*crossed.back(), "t")) + " s (result.events lists them)") +
                    ". The first " + withoutPrefix(crossed[0]->value("detail", ""), "the arm passed through a singular pose "));
  if (!met.empty())
    notes.push_back(experiment + ": singular J at t = " + formatNumber(summaryNumber(*met[0], "t")) + " s: " +
                    met[0]->value("detail", "") +
                    (met.size() > 1 ? " (" + std::to_string(met.size()) + " such events, result.events)" : ""));
}

// A file a worker was writing when it died (writeFileAtomically's "<name>.tmp.<pid>") whose
// process is gone: removed, so that no temporary file survives a run.
void removeOrphanedTemporaries(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> orphans;
  for (const auto& f : fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied, ec)) {
    const std::string name = f.path().filename().string();
    const auto dot = name.rfind(".tmp.");
    if (dot == std::string::npos || dot + 5 >= name.size()) continue;
    const std::string digits = name.substr(dot + 5);
    if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    if (::kill(pid, 0) != 0 && errno == ESRCH) orphans.push_back(f.path());
  }
  for (const fs::path& p : orphans) fs::remove(p, ec);
}

// The record of a reference run that cannot be had: the lab's reference solution is not here,
// so the checks that read it cannot be judged (a grader problem, never the student's).
RunRecord missingReference(const Lab& lab) {
  RunRecord missing;
  missing.kind = "lab error";
  missing.error = lab.solution.empty() ? "the lab declares no reference solution (osclab.lab{ solution = ... })"
                                       : "the reference solution " + displayPath(lab.solution) + " does not exist";
  return missing;
}

// The table's row of experiment `ex` from its run `r`: name, controller, task, the summary's
// metrics and status (or "-"); a diverged run and the singular poses it met add notes.
std::vector<std::string> experimentRow(const Experiment& ex, const RunRecord& r, std::vector<std::string>& notes) {
  const Json* s = r.rowSummary();
  std::string controller = ex.controller;
  if (controller.empty() && s && s->contains("label")) controller = (*s)["label"].get<std::string>();
  // A student function as a controller has no Lua source of its own: name it by what it calls.
  if (controller.find("[C]") != std::string::npos) {
    controller.clear();
    for (const std::string& u : ex.uses) controller += (controller.empty() ? "" : ", ") + u;
  }
  std::vector<std::string> row{ex.name, controller.empty() ? "-" : controller, ex.task.empty() ? "-" : ex.task};
  if (s) {
    for (const char* k : {"final_error", "max_error", "settling_time", "peak_torque"})
      row.push_back(formatNumber(summaryNumber(*s, k)));
    row.push_back(s->value("status", "-"));
    if (s->value("status", "") == "diverged") notes.push_back(ex.name + ": diverged: " + s->value("reason", ""));
    singularityNotes(ex.name, *s, notes);
  } else {
    for (int k = 0; k < 4; ++k) row.push_back("-");
    row.push_back(r.ok ? "done" : "error");
  }
  return row;
}

// The rows as a table: each column as wide as its widest cell, plus one.
void printAligned(const std::vector<std::vector<std::string>>& rows, std::ostream& out) {
  std::vector<std::size_t> width(rows[0].size(), 0);
  for (const auto& row : rows)
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  for (const auto& row : rows) {
    out << " ";
    for (std::size_t c = 0; c < row.size(); ++c) out << " " << pad(row[c], width[c] + 1);
    out << "\n";
  }
}

// One error of the solution's runs, with the runs it stopped and the visible checks it cost.
struct Failure {
  std::string text, traceback;
  std::vector<std::string> runNames, checks;
  double points = 0;
};

// The failure `r` belongs to in `failures` (added if new): one per distinct error text.
Failure& failureOf(std::vector<Failure>& failures, const RunRecord& r) {
  const std::string text = (r.kind.empty() ? "" : r.kind + ": ") + r.error;
  for (Failure& f : failures)
    if (f.text == text) return f;
  failures.push_back(Failure{text, r.studentFault ? "" : r.traceback, {}, {}, 0});
  return failures.back();
}

// "run1, run2: <error>\nthis cost 2 checks (3 points): 'a', 'b'" and the lab's traceback (or
// how to see it).
std::string failureNote(const Failure& f, bool verbose) {
  std::string note;
  for (const std::string& n : f.runNames) note += (note.empty() ? "" : ", ") + n;
  note += ": " + f.text;
  if (!f.checks.empty()) {
    note += "\nthis cost " + std::to_string(f.checks.size()) + (f.checks.size() == 1 ? " check" : " checks") + " (" +
            pointsCount(f.points) + "):";
    for (const std::string& c : f.checks) note += " '" + c + "'" + (&c == &f.checks.back() ? "" : ",");
  }
  if (!f.traceback.empty()) note += verbose ? "\n" + f.traceback : "\n(osclab ... --verbose shows the lab's traceback)";
  return note;
}

// The files under `dir` written since `started` (a second's slack for the file system's clock),
// report.html left out: their display paths, and their paths relative to `dir` into `relative`
// (sorted).
std::vector<std::string> filesWrittenSince(const std::string& dir, fs::file_time_type started,
                                           std::vector<std::string>& relative) {
  std::vector<std::string> written;
  std::error_code ec;
  if (fs::is_directory(dir, ec))
    for (const auto& f : fs::recursive_directory_iterator(dir, ec))
      if (f.is_regular_file(ec) && f.last_write_time(ec) >= started - std::chrono::seconds(1) &&
          f.path().filename() != "report.html") {
        written.push_back(displayPath(f.path().string()));
        relative.push_back(f.path().lexically_relative(dir).generic_string());
      }
  std::sort(relative.begin(), relative.end());
  return written;
}

// One practice run, step by step (practiceRun below lists the steps). What the steps share: the
// lab and the options, the solution and reference run, the runs' records, the page being built.
class PracticeRun {
 public:
  PracticeRun(const Lab& lab, const PracticeOptions& options, std::ostream& out, std::ostream& err)
      : lab_(lab), options_(options), out_(out), err_(err),
        outDir_(options.outputDirectory.empty() ? "out/" + lab.id : options.outputDirectory) {}

  std::optional<int> chooseSolution();
  void printHeader();
  void planRuns();
  bool runAll();
  void printTable();
  void printFailures();
  void printLabSummary();
  void printVisibleChecks();
  void writeReport();
  int verdict();

 private:
  void printCheck(const CheckVerdict& v, const Check& c, const RunKey& k);
  void printCheckNotGraded(const CheckVerdict& v, const Check& c, const RunKey& k);

  const Lab& lab_;
  const PracticeOptions& options_;
  std::ostream& out_;
  std::ostream& err_;
  const std::string outDir_;
  fs::file_time_type started_;

  Solution solution_, reference_;
  bool haveReference_ = false;
  report::ReportPage page_;  // report.html: what the terminal shows, and each experiment's runs

  std::vector<RunKey> keys_;  // every experiment with its own params, then the visible checks' runs
  std::vector<int> visible_;  // the visible checks, into lab.checks
  double hiddenPoints_ = 0;
  int hiddenCount_ = 0;
  std::vector<RunKey> refKeysOfVisible_, refKeys_;
  std::vector<const RunKey*> runKeys_, referenceKeys_;
  std::map<std::string, RunRecord> runs_, refs_;

  std::vector<std::string> notes_;  // the experiments' notes, printed after the failures
  bool allRan_ = true, labFailed_ = false;
  bool allPassed_ = true, reportFailed_ = false;
  double notGradedPoints_ = 0;
};

// Which solution runs: the student's, or the lab's reference (the instructor's view). An exit
// code when there is none to run.
std::optional<int> PracticeRun::chooseSolution() {
  haveReference_ = !lab_.solution.empty() && fs::exists(lab_.solution);
  if (haveReference_) reference_ = Solution{lab_.solution, displayPath(lab_.solution), true, {}};
  if (!options_.solution.empty()) {
    // Never opened here: a FIFO would block. The worker's load refuses links (student_state.cpp).
    struct stat st {};
    const bool exists = ::stat(options_.solution.c_str(), &st) == 0;
    if (!exists || !S_ISREG(st.st_mode)) {
      err_ << "osclab: --solution: expected a solution file (.lua), found "
           << (exists ? fileTypeName(st.st_mode) : "nothing") << " at '" << escapeName(options_.solution) << "'\n";
      return 2;
    }
    solution_ = Solution{options_.solution, escapeName(displayPath(options_.solution)), false, {}};
    return std::nullopt;
  }
  if (haveReference_) {
    solution_ = reference_;
    return std::nullopt;
  }
  err_ << lab_.title << "\n";
  err_ << "osclab: this lab has no reference solution here"
       << (lab_.solution.empty() ? "" : " (" + displayPath(lab_.solution) + " is missing)")
       << "; run it with yours: osclab " << displayPath(lab_.path()) << " --solution my_" << lab_.id << ".lua\n";
  if (!lab_.starter.empty()) err_ << "  (start from the starter: cp " << displayPath(lab_.starter) << " my_" << lab_.id << ".lua)\n";
  return 2;
}

// The lab's title, handout, the solution and the functions it implements; the page's head.
void PracticeRun::printHeader() {
  started_ = fs::file_time_type::clock::now();
  out_ << lab_.title << "\n";
  if (!lab_.handout.empty()) out_ << "handout:  " << displayPath(lab_.handout) << "\n";
  out_ << "solution: " << solution_.display << (solution_.reference ? "  (the reference solution)" : "  (yours)") << "\n";
  for (const StudentFunction& f : lab_.functions) {
    out_ << "  implements " << f.name << "(" << f.receives << ")";
    if (!f.returns.empty()) out_ << " -> " << f.returns;
    if (f.points >= 0) out_ << "  [" << pointsCount(f.points) << "]";
    out_ << "\n";
  }
  out_ << "\n";
  out_.flush();

  page_.title = lab_.title;
  if (!lab_.handout.empty()) page_.handoutHref = report::relativeHref(lab_.handout, outDir_), page_.handoutName = displayPath(lab_.handout);
  page_.solution = solution_.display;
  page_.solutionNote = solution_.reference ? "(the reference solution)" : "(yours)";
  for (const StudentFunction& f : lab_.functions)
    page_.functions.push_back(f.name + "(" + f.receives + ")" + (f.returns.empty() ? "" : " -> " + f.returns) +
                              (f.points >= 0 ? "  [" + pointsCount(f.points) + "]" : ""));
}

// Every experiment with its own params, then the variants the visible checks need; the
// reference's runs that the visible checks read, when the solution is not the reference.
void PracticeRun::planRuns() {
  for (std::size_t e = 0; e < lab_.experiments.size(); ++e) keys_.push_back(lab_.defaultRun(static_cast<int>(e)));
  for (std::size_t i = 0; i < lab_.checks.size(); ++i) {
    if (lab_.checks[i].visibility == Visibility::Visible) {
      visible_.push_back(static_cast<int>(i));
      keys_.push_back(lab_.runOf(lab_.checks[i]));
    } else {
      ++hiddenCount_;
      hiddenPoints_ += lab_.checks[i].points;
    }
  }
  for (int i : visible_)
    if (lab_.checks[static_cast<std::size_t>(i)].usesReference)
      refKeysOfVisible_.push_back(lab_.runOf(lab_.checks[static_cast<std::size_t>(i)]));
  if (!solution_.reference && haveReference_) refKeys_ = refKeysOfVisible_;
  runKeys_ = distinctRuns(keys_);
  referenceKeys_ = distinctRuns(refKeys_);
}

// Each distinct run once, the solution's first and the reference's after them, `jobs` at a time
// (runConcurrently: the same records as one after the other). False when interrupted (said on
// err_): the runs were stopped and there is no verdict.
bool PracticeRun::runAll() {
  RunOptions ro;
  ro.plots = true;
  ro.allowWrites = true;
  ro.quiet = false;
  ro.outputDirectory = outDir_;
  ro.animate = options_.report || options_.view;
  RunOptions rr;  // the reference draws nothing: the plots are the student's
  rr.outputDirectory = outDir_;
  // On a terminal, say which experiment is starting (the table needs them all first).
  const bool tty = isatty(STDERR_FILENO);
  if (tty)
    ro.onRun = [n = runKeys_.size()](const RunKey& k, std::size_t i, std::size_t) {
      std::fprintf(stderr, "\r  running %s (%zu/%zu) ...\033[K", k.name.c_str(), i + 1, n);
      std::fflush(stderr);
    };
  std::vector<RunTask> tasks;
  for (const RunKey* k : runKeys_) tasks.push_back(RunTask{k, &solution_, &ro});
  for (const RunKey* k : referenceKeys_) tasks.push_back(RunTask{k, &reference_, &rr});
  const std::vector<RunRecord> records = runConcurrently(lab_, tasks, options_.jobs);
  if (tty) std::fprintf(stderr, "\r\033[K");
  removeOrphanedTemporaries(outDir_);
  if (const int sig = interruptSignal()) {
    err_ << "osclab: interrupted (" << interruptSignalName(sig)
         << "): the runs were stopped and their temporary files removed; no verdict\n";
    return false;
  }
  for (std::size_t i = 0; i < runKeys_.size(); ++i) runs_[runKeys_[i]->key()] = records[i];
  for (std::size_t i = 0; i < referenceKeys_.size(); ++i) refs_[referenceKeys_[i]->key()] = records[runKeys_.size() + i];
  if (solution_.reference) refs_ = runs_;  // the reference ran already: same sandbox, same result
  if (!haveReference_)
    for (const RunKey& k : refKeysOfVisible_) refs_[k.key()] = missingReference(lab_);
  return true;
}
// The table: one row per experiment (its metrics, or "-"), with the notes its run calls for.
void PracticeRun::printTable() {
  std::vector<std::vector<std::string>> rows;
  rows.push_back({"experiment", "controller", "task", "final err", "max err", "settling [s]", "peak tau", "status"});
  for (std::size_t e = 0; e < lab_.experiments.size(); ++e) {
    const Experiment& ex = lab_.experiments[e];
    const RunRecord& r = runs_.at(lab_.defaultRun(static_cast<int>(e)).key());
    rows.push_back(experimentRow(ex, r, notes_));
    if (!r.ok) {
      if (r.studentFault) allRan_ = false;
      if (r.graderFault()) labFailed_ = true;
    }
    if (!r.printed.empty()) notes_.push_back(ex.name + ": your code printed:\n" + r.printed.substr(0, 1500));
    page_.experiments.push_back(report::ExperimentView{ex.name, ex.task, r.ok ? "" : (r.kind.empty() ? "" : r.kind + ": ") + r.error,
                                                       r.animation});
  }
  for (auto& row : rows)
    for (std::string& cell : row) cell = escapeName(cell);  // one line each, whatever a label holds
  page_.table = rows;
  printAligned(rows, out_);
}

// Each error once, however many runs it stopped, with the visible checks it cost; then the
// experiments' notes.
void PracticeRun::printFailures() {
  std::vector<Failure> failures;
  for (const RunKey* k : runKeys_) {
    const RunRecord& r = runs_.at(k->key());
    if (r.ok || r.interrupted()) continue;
    failureOf(failures, r).runNames.push_back(k->name);
  }
  for (int i : visible_) {
    const Check& c = lab_.checks[static_cast<std::size_t>(i)];
    const RunRecord& r = runs_.at(lab_.runOf(c).key());
    if (r.ok || r.interrupted()) continue;
    Failure& f = failureOf(failures, r);
    f.checks.push_back(c.name);
    f.points += c.points;
  }
  for (const Failure& f : failures) {
    const std::string note = failureNote(f, options_.verbose);
    out_ << "\n" << noteLines(note);
    page_.notes.push_back(note);
  }
  for (const std::string& n : notes_) out_ << "\n" << noteLines(n);
  page_.notes.insert(page_.notes.end(), notes_.begin(), notes_.end());
}

// The lab's own summary lines (its `summary` function, given the experiments' outcomes).
void PracticeRun::printLabSummary() {
  if (lab_.summaryRef == LUA_NOREF) return;
  lua_State* L = lab_.L();
  lua_settop(L, 0);
  lua_rawgeti(L, LUA_REGISTRYINDEX, lab_.summaryRef);
  lua_newtable(L);
  for (std::size_t e = 0; e < lab_.experiments.size(); ++e) {
    const RunRecord& r = runs_.at(lab_.defaultRun(static_cast<int>(e)).key());
    if (!r.ok) continue;
    pushJson(L, r.outcome);
    lua_setfield(L, -2, lab_.experiments[e].name.c_str());
  }
  std::string error;
  if (protectedCall(L, 1, 1, error)) {
    out_ << "\n";
    if (lua_type(L, -1) == LUA_TSTRING) {
      out_ << indent(escapeText(lua_tostring(L, -1)), "  ");  // the lab's lines; they may quote a solution's text
      page_.summary.push_back(lua_tostring(L, -1));
    } else if (lua_type(L, -1) == LUA_TTABLE) {
      for (lua_Integer i = 1; i <= static_cast<lua_Integer>(lua_rawlen(L, -1)); ++i) {
        lua_rawgeti(L, -1, i);
        if (lua_type(L, -1) == LUA_TSTRING || lua_type(L, -1) == LUA_TNUMBER) {
          out_ << "  " << escapeName(lua_tostring(L, -1)) << "\n";
          page_.summary.push_back(lua_tostring(L, -1));
        }
        lua_pop(L, 1);
      }
    }
  } else {
    out_ << "\n  summary: " << error << "\n";
    page_.summary.push_back("summary: " + error);
  }
  lua_settop(L, 0);
}

// A check the lab or the grader kept from being judged: shown as not graded, never as a failure.
void PracticeRun::printCheckNotGraded(const CheckVerdict& v, const Check& c, const RunKey& k) {
  const RunRecord& mine = runs_.at(k.key());
  const bool runFailed = !mine.ok && !mine.interrupted();  // its error is printed once, above
  const char* yellow = options_.colour ? "\033[33m" : "";
  const char* off = options_.colour ? "\033[0m" : "";
  notGradedPoints_ += v.maxScore;
  out_ << "  " << yellow << "----" << off << "  " << pad("-/" + fmtPoints(v.maxScore), 7) << c.name << "\n"
       << indent(runFailed ? "not graded: run '" + k.name + "' failed in the lab's or the grader's code (above)"
                           : escapeText("not graded: grader error: " + firstLine(v.graderReason, options_.verbose)),
                 "        ");
  page_.checks.push_back({"----", "-/" + fmtPoints(v.maxScore), c.name, "not graded: grader error: " + v.graderReason});
}

// A judged check: PASS, PART or FAIL with its points, and why it failed.
void PracticeRun::printCheck(const CheckVerdict& v, const Check& c, const RunKey& k) {
  const RunRecord& mine = runs_.at(k.key());
  const bool runFailed = !mine.ok && !mine.interrupted();  // its error is printed once, above
  const char* green = options_.colour ? "\033[32m" : "";
  const char* red = options_.colour ? "\033[31m" : "";
  const char* yellow = options_.colour ? "\033[33m" : "";
  const char* off = options_.colour ? "\033[0m" : "";
  if (!v.passed) allPassed_ = false;
  const bool partial = !v.passed && v.score > 0;
  const std::string pts = fmtPoints(v.score) + "/" + fmtPoints(v.maxScore);
  out_ << "  " << (v.passed ? green : partial ? yellow : red) << (v.passed ? "PASS" : partial ? "PART" : "FAIL") << off
       << "  " << pad(pts, 7) << c.name << "\n";
  if (runFailed)
    out_ << indent((c.message.empty() ? "" : "Test Failed: " + c.message + "\n") + "not run: run '" + k.name +
                       "' stopped with the error above",
                   "        ");
  else if (!v.passed && !v.output.empty())
    out_ << indent(escapeText(v.output), "        ");
  page_.checks.push_back({v.passed ? "PASS" : partial ? "PART" : "FAIL", pts, c.name, v.passed ? "" : v.output});
}

// The visible checks, judged; the hidden ones counted; the visible score.
void PracticeRun::printVisibleChecks() {
  double score = 0, max = 0;
  out_ << "\nchecks" << (hiddenCount_ ? " (visible)" : "") << ":\n";
  if (visible_.empty()) out_ << "  (none visible)\n";
  for (int i : visible_) {
    const Check& c = lab_.checks[static_cast<std::size_t>(i)];
    const RunKey k = lab_.runOf(c);
    const auto ref = refs_.find(k.key());
    const CheckVerdict v = judge(lab_, i, runs_.at(k.key()), ref == refs_.end() ? nullptr : &ref->second);
    if (v.graderProblem) {
      printCheckNotGraded(v, c, k);
      continue;
    }
    score += v.score;
    max += v.maxScore;
    printCheck(v, c, k);
  }
  if (hiddenCount_)
    out_ << "  " << hiddenCount_ << " hidden check" << (hiddenCount_ > 1 ? "s" : "") << " (" << pointsCount(hiddenPoints_)
         << ") " << (hiddenCount_ > 1 ? "are" : "is") << " graded by `osclab grade`\n";
  out_ << "\nvisible score: " << fmtPoints(score) << "/" << fmtPoints(max);
  if (notGradedPoints_ > 0)
    out_ << " of the checks graded; " << pointsCount(notGradedPoints_)
         << " not graded: grader error (the lab or the grader failed, not your code)";
  out_ << "\n";
  std::ostringstream scoreLine;
  scoreLine << "visible score: " << fmtPoints(score) << "/" << fmtPoints(max);
  if (notGradedPoints_ > 0) scoreLine << "; " << pointsCount(notGradedPoints_) << " not graded: grader error";
  page_.score = scoreLine.str();
}

// report.html (unless --no-report) and the list of the files this run wrote, report.html among
// them. A page that cannot be drawn is left out, never the verdict; one that cannot be written
// is a grader error.
void PracticeRun::writeReport() {
  std::vector<std::string> written = filesWrittenSince(outDir_, started_, page_.files);
  if (options_.report) {
    std::string html;
    try {  // drawn in its own protection: a page that cannot be drawn is left out, never the verdict
      html = report::renderHtml(page_);
    } catch (const std::exception& e) {
      err_ << "osclab: report.html was left out (the page could not be drawn: " << e.what() << ")\n";
    }
    const std::string path = (fs::path(outDir_) / "report.html").string();
    try {
      if (!html.empty()) writeFileAtomically(path, html), written.push_back(displayPath(path));
    } catch (const std::exception& e) {
      err_ << "osclab: grader error: the report could not be written: " << e.what() << "\n";
      reportFailed_ = true;
    }
  }
  std::sort(written.begin(), written.end());
  if (!written.empty()) {
    out_ << "\nfiles written:\n";
    for (const std::string& w : written) out_ << "  " << w << "\n";
  }
  out_.flush();
}

// The exit code (practice.hpp); with --view, the runs played once the verdict is printed.
int PracticeRun::verdict() {
  if (notGradedPoints_ > 0 || labFailed_) {
    err_ << "osclab: grader error: " << (notGradedPoints_ > 0 ? "some checks were not graded" : "an experiment failed")
         << " because the lab's code, its reference solution or the grader failed (see above), not your code\n";
    return kPracticeGraderError;
  }
  if (options_.view) {
    // The live view, after the verdict is printed; it never changes the exit code.
    std::vector<ViewRun> shown;
    for (const report::ExperimentView& e : page_.experiments)
      for (ViewRun& v : report::viewRunsOf(e.name, e.capture)) shown.push_back(std::move(v));
    playInView(shown, options_.viewSpeed, options_.report ? "report.html shows the same runs" : "", out_, err_);
  }
  if (reportFailed_) return kPracticeGraderError;
  return allPassed_ && allRan_ ? 0 : 1;
}

}  // namespace

int practiceRun(const Lab& lab, const PracticeOptions& options, std::ostream& out, std::ostream& err) {
  PracticeRun run(lab, options, out, err);
  if (const std::optional<int> none = run.chooseSolution()) return *none;
  run.printHeader();
  run.planRuns();
  if (!run.runAll()) return kInterruptedExitCode;
  run.printTable();
  run.printFailures();
  run.printLabSummary();
  run.printVisibleChecks();
  run.writeReport();
  return run.verdict();
}

void playInView(const std::vector<ViewRun>& runs, double speed, const std::string& elsewhere, std::ostream& out,
                std::ostream& err) {
  ViewOptions vo;
  vo.speed = speed;
  vo.once = std::getenv("OSCLAB_VIEW_ONCE") != nullptr;
  vo.stop = [] { return interruptSignal() != 0; };
  try {
    viewRuns(runs, vo, out);
  } catch (const ViewUnavailable& e) {
    err << "osclab: " << e.what() << (elsewhere.empty() ? "" : "; " + elsewhere) << "\n";
  } catch (const std::exception& e) {
    err << "osclab: --view: the visualizer failed: " << e.what() << "\n";
  }
}

}  // namespace osclab::grader
