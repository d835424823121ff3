// Grading a solution's mutants as a class of submissions, and the reports (see mutation_analysis.hpp).
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "grader/grading/grading.hpp"
#include "grader/lab/lab.hpp"
#include "grader/mutation/mutation_analysis.hpp"

namespace fs = std::filesystem;

namespace osclab::grader {

namespace {

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MutationSetupError("cannot read the solution '" + displayPath(path) + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string samePath(const std::string& p) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(p, ec);
  return ec ? p : c.string();
}

/// A folder for the mutants in $TMPDIR (the command points it at its own, removed at exit).
struct MutantFolder {
  std::string path;
  MutantFolder() {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/osclab-mutants-XXXXXX";
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (!::mkdtemp(buf.data()))
      throw std::runtime_error("cannot create a temporary folder from '" + pattern + "': " + std::strerror(errno));
    path = buf.data();
  }
  ~MutantFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string fileName(std::size_t k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "m%05zu.lua", k);
  return buf;
}

/// The declarations that match mutant m.
bool declares(const EquivalentMutant& e, const Mutant& m) {
  return e.rule == m.rule && e.line == m.line && (e.mutant.empty() || m.after.find(e.mutant) != std::string::npos);
}

/// Every declaration must match a mutant: one that matches none is stale (the solution changed)
/// or mistyped, and would silently leave a hole unexplained.
void checkDeclarations(const Lab& lab, const std::vector<Mutant>& mutants, const std::string& shown) {
  for (const EquivalentMutant& e : lab.equivalentMutants) {
    if (std::any_of(mutants.begin(), mutants.end(), [&](const Mutant& m) { return declares(e, m); })) continue;
    std::string near;
    for (const Mutant& m : mutants)
      if (m.line == e.line) near += "\n    " + m.rule + ": " + m.diff();
    throw MutationSetupError(
        displayPath(lab.path()) + ": " + e.where + " (rule '" + e.rule + "', line " + std::to_string(e.line) +
        (e.mutant.empty() ? "" : ", mutant containing '" + e.mutant + "'") + ") matches no mutant of " + shown +
        (near.empty() ? "; no mutant is made on that line" : "; the mutants made on line " + std::to_string(e.line) + ":" + near));
  }
}

void addTo(FunctionScore& s, const std::string& status) {
  if (status == "killed") ++s.killed;
  else if (status == "survived") ++s.survived;
  else if (status == "equivalent") ++s.equivalent;
  else ++s.errors;
}

std::string percent(double p) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", p);
  return buf;
}

std::string points(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

/// The solution to mutate (the lab's reference unless options name one) and its text; fills
/// the report's solution, reference and jobs.
std::string readSolution(const Lab& lab, const MutationOptions& options, MutationReport& r) {
  const std::string path = options.solution.empty() ? lab.solution : options.solution;
  if (path.empty()) throw MutationSetupError(displayPath(lab.path()) + ": the lab declares no reference solution; give one with --solution");
  r.solution = displayPath(path);
  r.reference = samePath(path) == samePath(lab.solution);
  r.jobs = std::max(1, options.jobs);
  return readText(path);
}

MutantSet makeMutants(const Lab& lab, const std::string& source, MutationReport& r) {
  MutantSet set;
  try {
    set = generateMutants(source);
  } catch (const std::exception& e) {
    throw MutationSetupError(r.solution + ": " + e.what());
  }
  r.stillborn = set.stillborn;
  if (r.reference) checkDeclarations(lab, set.mutants, r.solution);
  return set;
}

/// The solution (submission 0: mutants of a solution that loses points say nothing) and every
/// mutant graded as a class; the grading time goes into the report.
std::vector<BatchRow> gradeAll(const Lab& lab, const std::string& source, const MutantSet& set,
                               const MutationOptions& options, MutationReport& r) {
  MutantFolder folder;
  auto write = [&](std::size_t k, const std::string& text) {
    std::ofstream out(fs::path(folder.path) / fileName(k), std::ios::binary);
    out << text;
    if (!out) throw std::runtime_error("cannot write a mutant into " + folder.path + ": " + std::strerror(errno));
  };
  write(0, source);
  for (std::size_t k = 0; k < set.mutants.size(); ++k) write(k + 1, set.mutants[k].source);

  BatchOptions b;
  b.jobs = r.jobs;
  b.progress = options.progress;
  const auto start = std::chrono::steady_clock::now();
  std::vector<BatchRow> rows = gradeBatch(lab, folder.path, b);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (rows.size() != set.mutants.size() + 1) throw std::runtime_error("the batch graded " + std::to_string(rows.size()) +
                                                                      " files of " + std::to_string(set.mutants.size() + 1));
  return rows;
}

/// The solution itself must have been graded, with full marks.
void requireFullMarks(const BatchRow& original, const Lab& lab, const MutationReport& r) {
  if (original.status == "interrupted") throw std::runtime_error("interrupted");
  if (original.status == "grader_error")
    throw std::runtime_error("the solution " + r.solution + " could not be graded: " + original.reason);
  if (!original.report.fullMarks())
    throw MutationSetupError(r.solution + " gets " + points(original.report.score) + " of " +
                             points(original.report.maxScore) + " points (" + original.status +
                             "): mutation analysis needs a solution that passes every check (osclab grade " +
                             displayPath(lab.path()) + " " + r.solution + " says why)");
}

/// A killed mutant: the checks that lost points, whether any was visible, and each check's count.
void noteKillers(const BatchRow& row, MutantResult& m, std::vector<CheckKills>& checks) {
  std::vector<std::size_t> killers;
  for (std::size_t i = 0; i < row.report.checks.size(); ++i) {
    const CheckReport& c = row.report.checks[i];
    if (c.score < c.maxScore - 1e-9) m.killedBy.push_back(c.name), killers.push_back(i);
  }
  m.hiddenOnly = std::none_of(killers.begin(), killers.end(),
                              [&](std::size_t i) { return row.report.checks[i].visibility == "visible"; });
  for (std::size_t i : killers)
    if (i < checks.size()) {
      ++checks[i].kills;
      if (killers.size() == 1) ++checks[i].onlyKiller;
    }
}

/// Mutant number k (from 1) as its grade classifies it: error, equivalent (declared by the lab,
/// for the reference only), survived (full marks) or killed.
MutantResult classify(const Mutant& mutant, std::size_t k, const BatchRow& row, const Lab& lab, MutationReport& r) {
  MutantResult m;
  m.mutant = mutant;
  m.number = static_cast<int>(k);
  m.gradeStatus = row.status;
  m.score = row.report.score;
  m.maxScore = row.report.maxScore;
  const EquivalentMutant* equivalent = nullptr;
  if (r.reference)
    for (const EquivalentMutant& e : lab.equivalentMutants)
      if (declares(e, m.mutant)) equivalent = &e;
  if (row.status == "grader_error" || row.status == "interrupted" || row.status == "not_graded") {
    m.status = "error";
    m.reason = row.reason;
  } else if (equivalent) {
    m.status = "equivalent";
    m.reason = equivalent->reason;
  } else if (row.report.fullMarks()) {
    m.status = "survived";
  } else {
    m.status = "killed";
    noteKillers(row, m, r.checks);
  }
  return m;
}

/// Counts m in its function's score (functions in the order of their first mutant) and the total.
void tally(const MutantResult& m, std::map<std::string, std::size_t>& functionIndex, MutationReport& r) {
  const std::string fn = m.mutant.function.empty() ? "(top level)" : m.mutant.function;
  if (!functionIndex.count(fn)) {
    functionIndex[fn] = r.functions.size();
    r.functions.push_back(FunctionScore{fn});
  }
  addTo(r.functions[functionIndex[fn]], m.status);
  addTo(r.total, m.status);
}

}  // namespace

MutationReport analyseMutants(const Lab& lab, const MutationOptions& options) {
  MutationReport r;
  r.labId = lab.id;
  r.title = lab.title;
  const std::string source = readSolution(lab, options, r);
  const MutantSet set = makeMutants(lab, source, r);
  const std::vector<BatchRow> rows = gradeAll(lab, source, set, options, r);
  requireFullMarks(rows[0], lab, r);

  for (const CheckReport& c : rows[0].report.checks) r.checks.push_back(CheckKills{c.name, c.visibility});
  std::map<std::string, std::size_t> functionIndex;
  for (std::size_t k = 0; k < set.mutants.size(); ++k) {
    MutantResult m = classify(set.mutants[k], k + 1, rows[k + 1], lab, r);
    tally(m, functionIndex, r);
    r.results.push_back(std::move(m));
  }
  return r;
}

namespace {

/// One mutant's two lines: label, number, rule, where, function; then its diff.
void writeMutantLine(std::ostringstream& os, const MutationReport& r, const MutantResult& m, const char* label) {
  os << "  " << label << "  #" << m.number << "  " << m.mutant.rule << "  " << r.solution << ":" << m.mutant.line << "  "
     << m.mutant.function << "\n      " << m.mutant.diff() << "\n";
}

void writeKilled(std::ostringstream& os, const MutationReport& r) {
  for (const MutantResult& m : r.results) {
    if (m.status != "killed") continue;
    writeMutantLine(os, r, m, "killed  ");
    os << "      by " << m.killedBy.size() << " check" << (m.killedBy.size() == 1 ? "" : "s");
    if (m.gradeStatus != "graded") os << " (" << m.gradeStatus << ")";
    if (m.hiddenOnly) os << " (hidden only: a practice run shows full marks)";
    os << ": ";
    for (std::size_t k = 0; k < m.killedBy.size() && k < 3; ++k) os << (k ? ", " : "") << "\"" << m.killedBy[k] << "\"";
    if (m.killedBy.size() > 3) os << ", +" << m.killedBy.size() - 3 << " more";
    os << "\n";
  }
}

/// The mutants of one status under a title (nothing when there are none), with their reasons
/// when `withReason`.
void writeStatusList(std::ostringstream& os, const MutationReport& r, const std::string& status, const char* title,
                     const char* label, bool withReason) {
  bool any = false;
  for (const MutantResult& m : r.results)
    if (m.status == status) {
      if (!any) os << title;
      any = true;
      writeMutantLine(os, r, m, label);
      if (withReason) os << "      " << m.reason << "\n";
    }
}

void writeCheckKills(std::ostringstream& os, const MutationReport& r) {
  os << "\nmutants killed per check (alone: killed by no other check):\n";
  std::size_t checkWidth = 8;
  for (const CheckKills& c : r.checks) checkWidth = std::max(checkWidth, c.name.size());
  for (const CheckKills& c : r.checks)
    os << "  " << c.name << std::string(checkWidth - c.name.size(), ' ') << "  " << c.visibility
       << std::string(c.visibility.size() < 8 ? 8 - c.visibility.size() : 0, ' ') << "  " << c.kills << " (alone "
       << c.onlyKiller << ")" << (c.kills == 0 ? "  kills nothing" : "") << "\n";
}

void writeScores(std::ostringstream& os, const MutationReport& r) {
  os << "\nmutation score per function (killed / killed + survived):\n";
  std::size_t width = 8;
  for (const FunctionScore& f : r.functions) width = std::max(width, f.function.size());
  for (const FunctionScore& f : r.functions) {
    os << "  " << f.function << std::string(width - f.function.size(), ' ') << "  " << f.killed << "/"
       << f.killed + f.survived << "  " << percent(f.percent());
    if (f.equivalent) os << "  (" << f.equivalent << " equivalent)";
    if (f.errors) os << "  (" << f.errors << " not graded)";
    os << "\n";
  }
  os << "mutation score: " << r.total.killed << "/" << r.total.killed + r.total.survived << " = "
     << percent(r.total.percent()) << " (" << r.total.survived << " survived";
  if (r.total.equivalent) os << ", " << r.total.equivalent << " equivalent not counted";
  if (r.total.errors) os << ", " << r.total.errors << " not graded";
  os << ")\n";
}

}  // namespace

std::string mutationTextReport(const MutationReport& r) {
  std::ostringstream os;
  os << "Mutation analysis: " << r.title << "\n"
     << "solution: " << r.solution << ": " << r.results.size() << " mutants";
  if (r.stillborn) os << " (" << r.stillborn << " more did not compile and are not counted)";
  os << ", each graded as osclab grade does, hidden checks included\n\n";
  writeKilled(os, r);
  writeStatusList(os, r, "equivalent", "\nequivalent (declared in the lab; not counted):\n", "equivalent", true);
  writeStatusList(os, r, "error", "\nnot graded (the lab or the grader failed; not counted):\n", "error   ", true);
  writeStatusList(os, r, "survived", "\nSURVIVED (full marks: a hole in the checks, or an equivalent mutant to declare):\n",
                  "SURVIVED", false);
  writeCheckKills(os, r);
  writeScores(os, r);
  if (!r.reference) os << "(equivalent mutants declared in the lab are for its reference solution and were not applied)\n";
  return os.str();
}

std::string mutationJson(const MutationReport& r) {
  Json j = Json::object();
  j["lab"] = r.labId;
  j["title"] = r.title;
  j["solution"] = r.solution;
  j["reference"] = r.reference;
  j["stillborn"] = r.stillborn;
  Json ms = Json::array();
  for (const MutantResult& m : r.results) {
    Json o = Json::object();
    o["number"] = m.number;
    o["rule"] = m.mutant.rule;
    o["line"] = m.mutant.line;
    o["function"] = m.mutant.function;
    o["before"] = m.mutant.before;
    o["after"] = m.mutant.after;
    o["status"] = m.status;
    o["grade_status"] = m.gradeStatus;
    o["score"] = m.score;
    o["max_score"] = m.maxScore;
    o["killed_by"] = m.killedBy;
    o["hidden_only"] = m.hiddenOnly;
    if (!m.reason.empty()) o["reason"] = m.reason;
    ms.push_back(o);
  }
  j["mutants"] = ms;
  auto score = [](const FunctionScore& f) {
    Json o = Json::object();
    o["killed"] = f.killed;
    o["survived"] = f.survived;
    o["equivalent"] = f.equivalent;
    o["not_graded"] = f.errors;
    o["score_percent"] = f.percent();
    return o;
  };
  Json fs = Json::object();
  for (const FunctionScore& f : r.functions) fs[f.function] = score(f);
  j["functions"] = fs;
  Json cs = Json::array();
  for (const CheckKills& c : r.checks)
    cs.push_back(Json{{"name", c.name}, {"visibility", c.visibility}, {"kills", c.kills}, {"alone", c.onlyKiller}});
  j["checks"] = cs;
  j["total"] = score(r.total);
  return dumpJson(j, 2) + "\n";
}

}  // namespace osclab::grader
