// What students control, made safe to show and to read (see untrusted.hpp).
#include "grader/sandbox/untrusted.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <vector>

namespace osclab::grader {

namespace {

// Code points that are invisible yet change how the text around them is shown: bidirectional
// marks, embeddings, overrides and isolates (Trojan Source, CVE-2021-42574), and the Unicode line
// and paragraph separators that some viewers break lines at.
bool invisibleFormatting(unsigned cp) {
  return (cp >= 0x80 && cp <= 0x9f) || cp == 0x061c || cp == 0x200e || cp == 0x200f ||
         cp == 0x2028 || cp == 0x2029 || (cp >= 0x202a && cp <= 0x202e) || (cp >= 0x2066 && cp <= 0x2069);
}

// The two code points of valid UTF-8 that XML 1.0's Char production leaves out (#xFFFE and
// #xFFFF; the surrogates D800..DFFF are not valid UTF-8 and are escaped byte by byte): kept raw,
// one would make a JUnit file not well-formed.
bool outsideXmlChar(unsigned cp) { return cp == 0xfffe || cp == 0xffff; }

// The length of the valid UTF-8 sequence starting at s[i] (its code point in cp), or 0.
int utf8Sequence(std::string_view s, std::size_t i, unsigned& cp) {
  const unsigned char c = static_cast<unsigned char>(s[i]);
  int len = c >= 0xf0 && c <= 0xf4 ? 4 : c >= 0xe0 && c < 0xf0 ? 3 : c >= 0xc2 && c < 0xe0 ? 2 : 0;
  cp = len == 4 ? c & 0x07u : len == 3 ? c & 0x0fu : c & 0x1fu;
  for (int k = 1; k < len; ++k) {
    const unsigned char cc = i + static_cast<std::size_t>(k) < s.size() ? static_cast<unsigned char>(s[i + k]) : 0;
    if ((cc & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (cc & 0x3fu);
  }
  if (len == 3 && (cp < 0x800 || (cp >= 0xd800 && cp <= 0xdfff))) return 0;
  if (len == 4 && (cp < 0x10000 || cp > 0x10ffff)) return 0;
  return len;
}

std::string escape(std::string_view s, bool keepLines) {
  std::string out;
  out.reserve(s.size());
  char buf[16];
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if ((c >= 0x20 && c < 0x7f) || (keepLines && (c == '\n' || c == '\t'))) {
      out += static_cast<char>(c);
      ++i;
      continue;
    }
    unsigned cp = 0;
    const int len = c < 0x80 ? 0 : utf8Sequence(s, i, cp);
    if (len == 0) {  // a control character, DEL, or a byte that does not start valid UTF-8
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
      ++i;
      continue;
    }
    if (invisibleFormatting(cp) || outsideXmlChar(cp)) {
      std::snprintf(buf, sizeof buf, "\\u{%04x}", cp);
      out += buf;
    } else {
      out.append(s.substr(i, static_cast<std::size_t>(len)));
    }
    i += static_cast<std::size_t>(len);
  }
  return out;
}

int openNoFollowAt(int dirfd, const char* name) {
  int fd;
  do fd = ::openat(dirfd, name, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  while (fd < 0 && errno == EINTR);
  return fd;
}

// Refuses (closing `fd` if open) unless `st` is of the expected type.
void expectType(const struct stat& st, bool folder, const std::string& shown, int fd) {
  if (folder ? S_ISDIR(st.st_mode) : S_ISREG(st.st_mode)) return;
  if (fd >= 0) ::close(fd);
  if (S_ISLNK(st.st_mode))
    throw RefusedSubmission(shown + " is a symbolic link; links are not followed, submit the file itself");
  throw RefusedSubmission(shown + " is " + fileTypeName(st.st_mode) + ", not " +
                          (folder ? "a folder" : "a regular file"));
}

// One step of the walk: `name` in folder `dirfd` (AT_FDCWD: the current folder), checked with
// lstat before it is opened (a device is never opened) and with fstat after (it may have been
// replaced in between).
int openStep(int dirfd, const std::string& name, bool folder, const std::string& shown) {
  struct stat st {};
  if (::fstatat(dirfd, name.c_str(), &st, AT_SYMLINK_NOFOLLOW) != 0)
    throw std::runtime_error("cannot read " + shown + ": " + std::strerror(errno));
  expectType(st, folder, shown, -1);
  const int fd = openNoFollowAt(dirfd, name.c_str());
  if (fd < 0) {
    if (errno == ELOOP)
      throw RefusedSubmission(shown + " is a symbolic link; links are not followed, submit the file itself");
    throw std::runtime_error("cannot read " + shown + ": " + std::strerror(errno));
  }
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error("cannot read " + shown + ": " + std::strerror(e));
  }
  expectType(st, folder, shown, fd);
  return fd;
}

}  // namespace

std::string escapeText(std::string_view text) { return escape(text, true); }

std::string escapeName(std::string_view name) { return escape(name, false); }

int openBeneathNoFollow(const std::string& root, const std::string& relative, const std::string& shown) {
  std::vector<std::string> parts;
  for (std::size_t start = 0; start < relative.size();) {
    const std::size_t slash = relative.find('/', start);
    const std::string part = relative.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (part == "..") throw std::runtime_error(shown + ": '..' in a path below the submission");
    if (!part.empty() && part != ".") parts.push_back(part);
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  std::string where = shown;
  int fd = openStep(AT_FDCWD, root, !parts.empty(), where);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    where += "/" + escapeName(parts[k]);
    int next = -1;
    try {
      next = openStep(fd, parts[k], k + 1 < parts.size(), where);
    } catch (...) {
      ::close(fd);
      throw;
    }
    ::close(fd);
    fd = next;
  }
  return fd;
}

}  // namespace osclab::grader
