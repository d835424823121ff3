// Reading a named file as the grader reads submissions (see files.hpp).
#include "engine/files.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace osclab {

namespace {

std::string sizeText(std::size_t bytes) {
  constexpr std::size_t kMiB = std::size_t{1} << 20;
  if (bytes % kMiB == 0) return std::to_string(bytes / kMiB) + " MiB";
  return std::to_string(bytes) + " bytes";
}

[[noreturn]] void refuseType(const struct stat& st, const std::string& shown, const FileKind& kind) {
  throw FileRefused(shown + ": is " + fileTypeName(st.st_mode) + ", expected " + kind.expected);
}

[[noreturn]] void refuseUnreadable(int error, const std::string& shown, const FileKind& kind) {
  throw FileRefused(shown + ": cannot read the " + kind.noun + ": " + std::strerror(error));
}

}  // namespace

const char* fileTypeName(mode_t mode) {
  if (S_ISLNK(mode)) return "a symbolic link";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISREG(mode)) return "a regular file";
  return "not a file";
}

std::string readAll(int fd, std::size_t maxBytes) {
  std::string out;
  char chunk[65536];
  while (out.size() <= maxBytes) {
    const ssize_t got = ::read(fd, chunk, sizeof chunk);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0 && errno == EAGAIN) break;  // O_NONBLOCK on a file that is not regular
    if (got <= 0) break;
    out.append(chunk, static_cast<std::size_t>(got));
  }
  if (out.size() > maxBytes + 1) out.resize(maxBytes + 1);
  return out;
}

std::string readRegularFile(const std::string& path, const std::string& shown, const FileKind& kind) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw FileRefused(shown + ": no such " + kind.noun);
    refuseUnreadable(errno, shown, kind);
  }
  if (!S_ISREG(st.st_mode)) refuseType(st, shown, kind);
  int fd;
  do fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  while (fd < 0 && errno == EINTR);
  if (fd < 0) refuseUnreadable(errno, shown, kind);
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    refuseType(st, shown, kind);
  }
  std::string text = readAll(fd, kind.maxBytes);  // the file may grow while being read
  ::close(fd);
  if (text.size() > kind.maxBytes)
    throw FileRefused(shown + ": is larger than " + sizeText(kind.maxBytes) + ", expected " + kind.expected);
  return text;
}

}  // namespace osclab
