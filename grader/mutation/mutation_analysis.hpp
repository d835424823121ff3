// Mutation analysis of a lab's checks (`osclab mutants`, docs/authoring.md "How strong are the
// checks?"): each mutant of a solution (grader/mutator/mutants.hpp) graded as a student's
// submission would be; a mistake the checks give full marks is a hole in the checks (or an
// equivalent mutant, which the lab declares).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "grader/mutator/mutants.hpp"

namespace osclab::grader {

class Lab;

struct MutationOptions {
  std::string solution;  // the solution to mutate; empty: the lab's reference
  int jobs = 1;          // mutants graded at a time (one process each, as a class is)
  bool progress = false; // the batch's progress bar on stderr
};

struct MutantResult {
  Mutant mutant;
  int number = 0;                      // 1, 2, ... in the report's order
  std::string status;                  // "killed", "survived", "equivalent", "error"
  std::string gradeStatus;             // the gradebook's status (graded, runtime_error, timeout, ...)
  std::vector<std::string> killedBy;   // checks that lost points
  bool hiddenOnly = false;             // killed, but by no visible check: a practice run shows full marks
  double score = 0, maxScore = 0;
  std::string reason;                  // equivalent: the lab's reason; error: what failed
};

struct FunctionScore {
  std::string function;
  int killed = 0, survived = 0, equivalent = 0, errors = 0;
  double percent() const { return killed + survived > 0 ? 100.0 * killed / (killed + survived) : 100.0; }
};

/// How many mutants a check killed: one that kills none tests nothing the others do not (or
/// nothing the rules mutate).
struct CheckKills {
  std::string name, visibility;
  int kills = 0, onlyKiller = 0;  // onlyKiller: mutants no other check killed
};

struct MutationReport {
  std::string labId, title, solution;  // solution: as displayed
  bool reference = true;               // the lab's reference was mutated (equivalences applied)
  std::vector<MutantResult> results;
  std::vector<FunctionScore> functions;  // in source order of their first mutant
  std::vector<CheckKills> checks;        // in the lab's order
  FunctionScore total;
  int stillborn = 0;
  double seconds = 0;                  // grading wall time (not in the JSON: the report is deterministic)
  int jobs = 1;
};

/// An error of the lab's author found before grading (a declaration matching no mutant, a
/// solution that does not compile or does not get full marks): exit code 2.
class MutationSetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Makes the mutants of the solution, grades each (and the solution itself, first) exactly as
/// `osclab grade` grades a class (gradeBatch: one process per mutant, the sandbox, hidden
/// checks, the reference runs once), and classifies them. Throws MutationSetupError (the lab's
/// or the solution's problem) or std::runtime_error (the grader's).
MutationReport analyseMutants(const Lab& lab, const MutationOptions& options);

std::string mutationTextReport(const MutationReport& r);
std::string mutationJson(const MutationReport& r);  // no timings: two runs give the same bytes

}  // namespace osclab::grader
