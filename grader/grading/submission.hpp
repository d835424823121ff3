// A student's submission as the grader finds and reads it: the solution file in a submission
// (a file, or a folder holding one), the students of a class folder, and the one read of the
// solution's text that every run then loads. Nothing here follows a symbolic link or opens a
// FIFO, a socket or a device below the submission (or the class folder): those are refused
// with a message naming them (RefusedSubmission, grader/sandbox/untrusted.hpp). See docs/grading.md.
#pragma once

#include <string>
#include <vector>

#include "grader/lab/runner.hpp"
#include "grader/sandbox/untrusted.hpp"

namespace osclab::grader {

/// At most this many files and folders are looked at in one submission, this many folders deep.
constexpr std::size_t kMaxSubmissionEntries = 10000;
constexpr int kMaxSubmissionDepth = 32;

/// The solution file of a submission: the file itself, or in a folder the only .lua file, or
/// the one named after the lab id or the starter, or solution.lua. Throws RefusedSubmission when
/// the submission is, or holds at any depth, a symbolic link, a FIFO, a socket or a device (or
/// more than kMaxSubmissionEntries entries), std::runtime_error saying what was found when there
/// is no single solution.
std::string findSolutionFile(const Lab& lab, const std::string& submission);

/// findSolutionFile, then its text read once through openBeneathNoFollow (so what is graded is
/// what was checked, even if the folder changes meanwhile): a Solution whose `display` is the
/// file's escaped name and whose `source` every run loads. Throws as findSolutionFile does.
Solution readSubmission(const Lab& lab, const std::string& submission);

/// A path as reports show it: relative to the current folder when below it (displayPath), and
/// escaped as a name (escapeName).
std::string shownPath(const std::string& path);

/// One student of a class folder.
struct ClassEntry {
  std::string name;     // the folder's name, or the file's without .lua, as on disk (output folders)
  std::string student;  // the name as shown: escaped; unique in a class (each output file's name)
  std::string path;     // folder/name
  /// Not empty: the entry is not graded, for this reason (two submissions under one student
  /// name, such as alice/ and alice.lua: which one is alice's work is the instructor's call).
  std::string refusal;
};

/// The students of a class folder, sorted by name: each subfolder, each .lua file, and each
/// symbolic link, FIFO, socket or device (graded as refused, so the instructor sees it). Names
/// starting with '.' and other regular files are left out. The folder itself is the instructor's
/// and may be reached through a link. Every student name appears once: entries that would share
/// one (`alice/` and `alice.lua`, or names that escape alike) make one entry with a refusal
/// naming them all, so no two rows and no two output files have one name.
std::vector<ClassEntry> listClass(const std::string& folder);

}  // namespace osclab::grader
