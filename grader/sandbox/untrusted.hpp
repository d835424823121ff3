// What students control, made safe to show and to read (docs/sandbox.md, "Untrusted names and
// files"): the one escaper for every student-controlled string that reaches a report (names of
// files and folders, error messages, printed output), and opening a submitted file without
// following a symbolic link or blocking on a FIFO. Shared by the sandbox (grader/sandbox/student_state.cpp)
// and the grader (grader/grading/submission.cpp, grader/grading/grading.cpp).
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include <sys/types.h>

#include "engine/files.hpp"  // fileTypeName, readAll: shared with the engine's readers of named files

namespace osclab::grader {

/// Text from a student (an error message, printed output) as it may be shown on a terminal or
/// in a report: newlines and tabs kept; every other C0 control (CR, ESC, NUL, ...) and DEL,
/// the C1 controls U+0080..U+009F, bytes that are not valid UTF-8, the bidirectional marks,
/// embeddings, overrides and isolates (U+061C, U+200E, U+200F, U+202A..U+202E, U+2066..U+2069)
/// the line and paragraph separators U+2028, U+2029, and U+FFFE, U+FFFF (outside XML 1.0's Char
/// production) are shown escaped (`\x1b`, `\u{202e}`), never interpreted: the text cannot move
/// the cursor, erase or overwrite a line, or reorder what the grader shows. The result is valid
/// UTF-8 made only of characters XML 1.0 allows (tab and newline the only controls), so it may
/// stand in a JUnit file as it is. Idempotent: escaping twice changes nothing
/// (a backslash is kept as it is, so `\x1b` typed by a student reads the same as an ESC).
std::string escapeText(std::string_view text);

/// A name (of a file, a folder, a student) or any other one-line field: as escapeText, and
/// newlines and tabs escaped too, so a name can never start a line of its own in a report.
std::string escapeName(std::string_view name);

/// A submission that cannot be graded because of what it holds (a symbolic link, a FIFO, a
/// socket or a device, too many files): the student's doing, shown with the reason.
class RefusedSubmission : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Opens `relative` (a path below `root`, "" for root itself) for reading, following no symbolic
/// link from `root`'s last component down and never blocking: each folder is opened with
/// O_NOFOLLOW | O_DIRECTORY relative to the one before, the file with O_NOFOLLOW | O_NONBLOCK,
/// and fstat must then say it is a regular file. The parts of `root` above its last component
/// are the instructor's and are followed. Returns the open descriptor (the caller closes it);
/// throws RefusedSubmission naming `shown` + the offending part when something is a link, a
/// FIFO, a socket, a device or a folder where a file is expected, std::runtime_error when it
/// cannot be opened at all. Reading from the descriptor afterwards reads exactly what was checked.
int openBeneathNoFollow(const std::string& root, const std::string& relative, const std::string& shown);

}  // namespace osclab::grader
