// Reading a file that someone names on a command line or in a script (a lab script, a URDF) the
// way the grader reads submissions: regular files only, one descriptor that never blocks, a size
// limit. A FIFO would block open() forever, /dev/zero would fill memory, a folder reads as
// nothing. Shared from here by the engine (engine/urdf.cpp) and the grader (grader/lab/lab.cpp,
// grader/sandbox/untrusted.cpp); the grader adds what only untrusted submissions need (no symbolic links).
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

#include <sys/types.h>

namespace osclab {

/// What a file is, for messages: "a symbolic link", "a FIFO (named pipe)", "a socket", "a device",
/// "a folder", "a regular file" (st_mode from lstat/fstat).
const char* fileTypeName(mode_t mode);

/// Reads an open descriptor to its end, at most `maxBytes` (+1, so the caller can tell "larger").
/// Stops at EAGAIN, which O_NONBLOCK gives on a file that is not regular.
std::string readAll(int fd, std::size_t maxBytes);

/// How a kind of file is named in readRegularFile's messages.
struct FileKind {
  std::string noun;       // "lab script": "no such lab script", "cannot read the lab script: ..."
  std::string expected;   // "a lab script (.lua)": "is a FIFO (named pipe), expected a lab script (.lua)"
  std::size_t maxBytes;   // larger: "is larger than 64 MiB, expected a lab script (.lua)"
};

/// A file that readRegularFile refused; what() names it as `shown` and says why.
class FileRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The whole text of the regular file at `path` (symbolic links followed: the path is the
/// instructor's). Checked with stat before it is opened, so a FIFO, a socket, a device or a
/// folder is never opened, and with fstat after (it may have been replaced in between); opened
/// O_NONBLOCK, so even a FIFO swapped in between cannot block. Throws FileRefused naming `shown`:
/// "<shown>: no such <noun>", "<shown>: is <what it is>, expected <expected>", "<shown>: is
/// larger than N MiB, expected <expected>", "<shown>: cannot read the <noun>: <reason>".
std::string readRegularFile(const std::string& path, const std::string& shown, const FileKind& kind);

}  // namespace osclab
