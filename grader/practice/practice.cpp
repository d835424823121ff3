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

}  // namespace

int practiceRun(const Lab& lab, const PracticeOptions& options, std::ostream& out, std::ostream& err) {
  // Which solution runs: the student's, or the lab's reference (the instructor's view).
  Solution solution;
  Solution reference;
  const bool haveReference = !lab.solution.empty() && fs::exists(lab.solution);
  if (haveReference) reference = Solution{lab.solution, displayPath(lab.solution), true, {}};
  if (!options.solution.empty()) {
    // Never opened here: a FIFO would block. The worker's load refuses links (student_state.cpp).
    struct stat st {};
    const bool exists = ::stat(options.solution.c_str(), &st) == 0;
    if (!exists || !S_ISREG(st.st_mode)) {
      err << "osclab: --solution: expected a solution file (.lua), found "
          << (exists ? fileTypeName(st.st_mode) : "nothing") << " at '" << escapeName(options.solution) << "'\n";
      return 2;
    }
    solution = Solution{options.solution, escapeName(displayPath(options.solution)), false, {}};
  } else if (haveReference) {
    solution = reference;
  } else {
    err << lab.title << "\n";
    err << "osclab: this lab has no reference solution here"
        << (lab.solution.empty() ? "" : " (" + displayPath(lab.solution) + " is missing)")
        << "; run it with yours: osclab " << displayPath(lab.path()) << " --solution my_" << lab.id << ".lua\n";
    if (!lab.starter.empty()) err << "  (start from the starter: cp " << displayPath(lab.starter) << " my_" << lab.id << ".lua)\n";
    return 2;
  }

  const std::string outDir = options.outputDirectory.empty() ? "out/" + lab.id : options.outputDirectory;
  const auto started = fs::file_time_type::clock::now();

  out << lab.title << "\n";
  if (!lab.handout.empty()) out << "handout:  " << displayPath(lab.handout) << "\n";
  out << "solution: " << solution.display << (solution.reference ? "  (the reference solution)" : "  (yours)") << "\n";
  for (const StudentFunction& f : lab.functions) {
    out << "  implements " << f.name << "(" << f.receives << ")";
    if (!f.returns.empty()) out << " -> " << f.returns;
    if (f.points >= 0) out << "  [" << pointsCount(f.points) << "]";
    out << "\n";
  }
  out << "\n";
  out.flush();

  report::ReportPage page;  // report.html: what the terminal shows, and each experiment's runs
  page.title = lab.title;
  if (!lab.handout.empty()) page.handoutHref = report::relativeHref(lab.handout, outDir), page.handoutName = displayPath(lab.handout);
  page.solution = solution.display;
  page.solutionNote = solution.reference ? "(the reference solution)" : "(yours)";
  for (const StudentFunction& f : lab.functions)
    page.functions.push_back(f.name + "(" + f.receives + ")" + (f.returns.empty() ? "" : " -> " + f.returns) +
                             (f.points >= 0 ? "  [" + pointsCount(f.points) + "]" : ""));

  RunOptions ro;
  ro.plots = true;
  ro.allowWrites = true;
  ro.quiet = false;
  ro.outputDirectory = outDir;
  ro.animate = options.report || options.view;

  // Every experiment with its own params, then the variants the visible checks need.
  std::vector<RunKey> keys;
  for (std::size_t e = 0; e < lab.experiments.size(); ++e) keys.push_back(lab.defaultRun(static_cast<int>(e)));
  std::vector<int> visible;
  double hiddenPoints = 0;
  int hiddenCount = 0;
  for (std::size_t i = 0; i < lab.checks.size(); ++i) {
    if (lab.checks[i].visibility == Visibility::Visible) {
      visible.push_back(static_cast<int>(i));
      keys.push_back(lab.runOf(lab.checks[i]));
    } else {
      ++hiddenCount;
      hiddenPoints += lab.checks[i].points;
    }
  }
  // The reference's runs that the visible checks read, when the solution is not the reference.
  std::vector<RunKey> refKeysOfVisible, refKeys;
  for (int i : visible)
    if (lab.checks[static_cast<std::size_t>(i)].usesReference) refKeysOfVisible.push_back(lab.runOf(lab.checks[static_cast<std::size_t>(i)]));
  if (!solution.reference && haveReference) refKeys = refKeysOfVisible;
  RunOptions rr;  // the reference draws nothing: the plots are the student's
  rr.outputDirectory = outDir;

  // Each distinct run once, the solution's first and the reference's after them, `jobs` at a
  // time (runConcurrently: the same records as one after the other).
  const std::vector<const RunKey*> runKeys = distinctRuns(keys), referenceKeys = distinctRuns(refKeys);
  // On a terminal, say which experiment is starting (the table needs them all first).
  const bool tty = isatty(STDERR_FILENO);
  if (tty)
    ro.onRun = [n = runKeys.size()](const RunKey& k, std::size_t i, std::size_t) {
      std::fprintf(stderr, "\r  running %s (%zu/%zu) ...\033[K", k.name.c_str(), i + 1, n);
      std::fflush(stderr);
    };
  std::vector<RunTask> tasks;
  for (const RunKey* k : runKeys) tasks.push_back(RunTask{k, &solution, &ro});
  for (const RunKey* k : referenceKeys) tasks.push_back(RunTask{k, &reference, &rr});
  const std::vector<RunRecord> records = runConcurrently(lab, tasks, options.jobs);
  if (tty) std::fprintf(stderr, "\r\033[K");
  removeOrphanedTemporaries(outDir);
  if (const int sig = interruptSignal()) {
    err << "osclab: interrupted (" << interruptSignalName(sig)
        << "): the runs were stopped and their temporary files removed; no verdict\n";
    return kInterruptedExitCode;
  }

  std::map<std::string, RunRecord> runs, refs;
  for (std::size_t i = 0; i < runKeys.size(); ++i) runs[runKeys[i]->key()] = records[i];
  for (std::size_t i = 0; i < referenceKeys.size(); ++i) refs[referenceKeys[i]->key()] = records[runKeys.size() + i];
  if (solution.reference) refs = runs;  // the reference ran already: same sandbox, same result
  if (!haveReference)
    for (const RunKey& k : refKeysOfVisible) {
      // A lab without its reference solution here: the checks that read it cannot be judged.
      RunRecord missing;
      missing.kind = "lab error";
      missing.error = lab.solution.empty() ? "the lab declares no reference solution (osclab.lab{ solution = ... })"
                                           : "the reference solution " + displayPath(lab.solution) + " does not exist";
      refs[k.key()] = missing;
    }

  // The table: one row per experiment.
  std::vector<std::vector<std::string>> rows;
  rows.push_back({"experiment", "controller", "task", "final err", "max err", "settling [s]", "peak tau", "status"});
  bool allRan = true, labFailed = false;
  std::vector<std::string> notes;
  for (std::size_t e = 0; e < lab.experiments.size(); ++e) {
    const Experiment& ex = lab.experiments[e];
    const RunRecord& r = runs.at(lab.defaultRun(static_cast<int>(e)).key());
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
    if (!r.ok) {
      if (r.studentFault) allRan = false;
      if (r.graderFault()) labFailed = true;
    }
    if (!r.printed.empty())
      notes.push_back(ex.name + ": your code printed:\n" + r.printed.substr(0, 1500));
    rows.push_back(std::move(row));
    page.experiments.push_back(report::ExperimentView{ex.name, ex.task, r.ok ? "" : (r.kind.empty() ? "" : r.kind + ": ") + r.error,
                                                      r.animation});
  }
  for (auto& row : rows)
    for (std::string& cell : row) cell = escapeName(cell);  // one line each, whatever a label holds
  page.table = rows;
  std::vector<std::size_t> width(rows[0].size(), 0);
  for (const auto& row : rows)
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    out << " ";
    for (std::size_t c = 0; c < rows[r].size(); ++c) out << " " << pad(rows[r][c], width[c] + 1);
    out << "\n";
  }
  // Each error once, however many runs it stopped, with the visible checks it cost.
  struct Failure {
    std::string text, traceback;
    std::vector<std::string> runNames, checks;
    double points = 0;
  };
  std::vector<Failure> failures;
  auto failureOf = [&](const RunRecord& r) -> Failure& {
    const std::string text = (r.kind.empty() ? "" : r.kind + ": ") + r.error;
    for (Failure& f : failures)
      if (f.text == text) return f;
    failures.push_back(Failure{text, r.studentFault ? "" : r.traceback, {}, {}, 0});
    return failures.back();
  };
  for (const RunKey* k : runKeys) {
    const RunRecord& r = runs.at(k->key());
    if (r.ok || r.interrupted()) continue;
    failureOf(r).runNames.push_back(k->name);
  }
  for (int i : visible) {
    const Check& c = lab.checks[static_cast<std::size_t>(i)];
    const RunRecord& r = runs.at(lab.runOf(c).key());
    if (r.ok || r.interrupted()) continue;
    Failure& f = failureOf(r);
    f.checks.push_back(c.name);
    f.points += c.points;
  }
  for (const Failure& f : failures) {
    std::string note;
    for (const std::string& n : f.runNames) note += (note.empty() ? "" : ", ") + n;
    note += ": " + f.text;
    if (!f.checks.empty()) {
      note += "\nthis cost " + std::to_string(f.checks.size()) + (f.checks.size() == 1 ? " check" : " checks") + " (" +
              pointsCount(f.points) + "):";
      for (const std::string& c : f.checks) note += " '" + c + "'" + (&c == &f.checks.back() ? "" : ",");
    }
    if (!f.traceback.empty()) note += options.verbose ? "\n" + f.traceback : "\n(osclab ... --verbose shows the lab's traceback)";
    out << "\n" << noteLines(note);
    page.notes.push_back(note);
  }
  for (const std::string& n : notes) out << "\n" << noteLines(n);
  page.notes.insert(page.notes.end(), notes.begin(), notes.end());

  // The lab's own summary lines.
  if (lab.summaryRef != LUA_NOREF) {
    lua_State* L = lab.L();
    lua_settop(L, 0);
    lua_rawgeti(L, LUA_REGISTRYINDEX, lab.summaryRef);
    lua_newtable(L);
    for (std::size_t e = 0; e < lab.experiments.size(); ++e) {
      const RunRecord& r = runs.at(lab.defaultRun(static_cast<int>(e)).key());
      if (!r.ok) continue;
      pushJson(L, r.outcome);
      lua_setfield(L, -2, lab.experiments[e].name.c_str());
    }
    std::string error;
    if (protectedCall(L, 1, 1, error)) {
      out << "\n";
      if (lua_type(L, -1) == LUA_TSTRING) {
        out << indent(escapeText(lua_tostring(L, -1)), "  ");  // the lab's lines; they may quote a solution's text
        page.summary.push_back(lua_tostring(L, -1));
      } else if (lua_type(L, -1) == LUA_TTABLE) {
        for (lua_Integer i = 1; i <= static_cast<lua_Integer>(lua_rawlen(L, -1)); ++i) {
          lua_rawgeti(L, -1, i);
          if (lua_type(L, -1) == LUA_TSTRING || lua_type(L, -1) == LUA_TNUMBER) {
            out << "  " << escapeName(lua_tostring(L, -1)) << "\n";
            page.summary.push_back(lua_tostring(L, -1));
          }
          lua_pop(L, 1);
        }
      }
    } else {
      out << "\n  summary: " << error << "\n";
      page.summary.push_back("summary: " + error);
    }
    lua_settop(L, 0);
  }

  // The visible checks.
  const char* green = options.colour ? "\033[32m" : "";
  const char* red = options.colour ? "\033[31m" : "";
  const char* yellow = options.colour ? "\033[33m" : "";
  const char* off = options.colour ? "\033[0m" : "";
  double score = 0, max = 0, notGradedPoints = 0;
  bool allPassed = true;
  std::size_t nameWidth = 10;
  for (int i : visible) nameWidth = std::max(nameWidth, lab.checks[static_cast<std::size_t>(i)].name.size());
  out << "\nchecks" << (hiddenCount ? " (visible)" : "") << ":\n";
  if (visible.empty()) out << "  (none visible)\n";
  for (int i : visible) {
    const Check& c = lab.checks[static_cast<std::size_t>(i)];
    const RunKey k = lab.runOf(c);
    const auto ref = refs.find(k.key());
    CheckVerdict v = judge(lab, i, runs.at(k.key()), ref == refs.end() ? nullptr : &ref->second);
    const RunRecord& mine = runs.at(k.key());
    const bool runFailed = !mine.ok && !mine.interrupted();  // its error is printed once, above
    if (v.graderProblem) {
      // Not the solution's doing: shown as not graded, never as a failure.
      notGradedPoints += v.maxScore;
      out << "  " << yellow << "----" << off << "  " << pad("-/" + fmtPoints(v.maxScore), 7) << c.name << "\n"
          << indent(runFailed ? "not graded: run '" + k.name + "' failed in the lab's or the grader's code (above)"
                              : escapeText("not graded: grader error: " + firstLine(v.graderReason, options.verbose)),
                    "        ");
      page.checks.push_back({"----", "-/" + fmtPoints(v.maxScore), c.name, "not graded: grader error: " + v.graderReason});
      continue;
    }
    score += v.score;
    max += v.maxScore;
    if (!v.passed) allPassed = false;
    const bool partial = !v.passed && v.score > 0;
    std::string pts = fmtPoints(v.score) + "/" + fmtPoints(v.maxScore);
    out << "  " << (v.passed ? green : partial ? yellow : red) << (v.passed ? "PASS" : partial ? "PART" : "FAIL") << off
        << "  " << pad(pts, 7) << c.name << "\n";
    if (runFailed)
      out << indent((c.message.empty() ? "" : "Test Failed: " + c.message + "\n") + "not run: run '" + k.name +
                        "' stopped with the error above",
                    "        ");
    else if (!v.passed && !v.output.empty())
      out << indent(escapeText(v.output), "        ");
    page.checks.push_back({v.passed ? "PASS" : partial ? "PART" : "FAIL", pts, c.name, v.passed ? "" : v.output});
  }
  if (hiddenCount)
    out << "  " << hiddenCount << " hidden check" << (hiddenCount > 1 ? "s" : "") << " (" << pointsCount(hiddenPoints)
        << ") " << (hiddenCount > 1 ? "are" : "is") << " graded by `osclab grade`\n";
  out << "\nvisible score: " << fmtPoints(score) << "/" << fmtPoints(max);
  if (notGradedPoints > 0)
    out << " of the checks graded; " << pointsCount(notGradedPoints)
        << " not graded: grader error (the lab or the grader failed, not your code)";
  out << "\n";
  std::ostringstream scoreLine;
  scoreLine << "visible score: " << fmtPoints(score) << "/" << fmtPoints(max);
  if (notGradedPoints > 0) scoreLine << "; " << pointsCount(notGradedPoints) << " not graded: grader error";
  page.score = scoreLine.str();

  // The files this run wrote (report.html, written last, among them).
  std::vector<std::string> written;
  std::error_code ec;
  if (fs::is_directory(outDir, ec))
    for (const auto& f : fs::recursive_directory_iterator(outDir, ec))
      if (f.is_regular_file(ec) && f.last_write_time(ec) >= started - std::chrono::seconds(1) &&
          f.path().filename() != "report.html") {
        written.push_back(displayPath(f.path().string()));
        page.files.push_back(f.path().lexically_relative(outDir).generic_string());
      }
  std::sort(page.files.begin(), page.files.end());
  bool reportFailed = false;
  if (options.report) {
    std::string html;
    try {  // drawn in its own protection: a page that cannot be drawn is left out, never the verdict
      html = report::renderHtml(page);
    } catch (const std::exception& e) {
      err << "osclab: report.html was left out (the page could not be drawn: " << e.what() << ")\n";
    }
    const std::string path = (fs::path(outDir) / "report.html").string();
    try {
      if (!html.empty()) writeFileAtomically(path, html), written.push_back(displayPath(path));
    } catch (const std::exception& e) {
      err << "osclab: grader error: the report could not be written: " << e.what() << "\n";
      reportFailed = true;
    }
  }
  std::sort(written.begin(), written.end());
  if (!written.empty()) {
    out << "\nfiles written:\n";
    for (const std::string& w : written) out << "  " << w << "\n";
  }
  out.flush();
  if (notGradedPoints > 0 || labFailed) {
    err << "osclab: grader error: " << (notGradedPoints > 0 ? "some checks were not graded" : "an experiment failed")
        << " because the lab's code, its reference solution or the grader failed (see above), not your code\n";
    return kPracticeGraderError;
  }
  if (options.view) {
    // The live view, after the verdict is printed; it never changes the exit code.
    std::vector<ViewRun> shown;
    for (const report::ExperimentView& e : page.experiments)
      for (ViewRun& v : report::viewRunsOf(e.name, e.capture)) shown.push_back(std::move(v));
    playInView(shown, options.viewSpeed, options.report ? "report.html shows the same runs" : "", out, err);
  }
  if (reportFailed) return kPracticeGraderError;
  return allPassed && allRan ? 0 : 1;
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
