// A student's submission as the grader finds and reads it (see submission.hpp).
#include "grader/grading/submission.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace fs = std::filesystem;

namespace osclab::grader {

namespace {

constexpr std::size_t kMaxSourceBytes = 1u << 20;  // as the sandbox's limit (student_state.cpp)

// "sub/" names the same as "sub" but makes lstat and O_NOFOLLOW follow a link called sub.
std::string withoutTrailingSlashes(std::string p) {
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  return p;
}

[[noreturn]] void refuse(const std::string& shown, mode_t mode, const char* expected) {
  if (S_ISLNK(mode))
    throw RefusedSubmission(shown + " is a symbolic link; links are not followed: submit the file or "
                                    "folder itself");
  throw RefusedSubmission(shown + " is " + fileTypeName(mode) + ", not " + expected);
}

struct Walk {
  const std::string& shown;        // the submission as shown
  std::vector<std::string> lua;    // .lua files, relative to the submission
  std::vector<std::string> others; // other regular files (the first few), for "holds no .lua file"
  std::size_t entries = 0;
};

bool isMacMetadata(const std::string& name) { return name == "__MACOSX" || name.rfind("._", 0) == 0; }

// Every entry below the open folder `folderFd` (`rel` below the submission): links and special
// files refused, .lua files collected. Never follows a link (fstatat AT_SYMLINK_NOFOLLOW,
// openat O_NOFOLLOW), so the walk stays inside the submission whatever it holds.
void walk(int folderFd, const std::string& rel, int depth, Walk& w) {
  DIR* dir = ::fdopendir(folderFd);
  if (!dir) {
    ::close(folderFd);
    return;
  }
  struct Closer {
    DIR* d;
    ~Closer() { ::closedir(d); }
  } closer{dir};
  std::vector<std::string> names;
  for (errno = 0; dirent* e = ::readdir(dir); errno = 0) {
    const std::string name = e->d_name;
    if (name == "." || name == "..") continue;
    if (++w.entries > kMaxSubmissionEntries)
      throw RefusedSubmission(w.shown + " holds more than " + std::to_string(kMaxSubmissionEntries) +
                              " files and folders; submit your solution, not a whole disk");
    names.push_back(name);
  }
  std::sort(names.begin(), names.end());  // the first refusal named is the same every time
  for (const std::string& name : names) {
    const std::string path = rel.empty() ? name : rel + "/" + name;
    const std::string shown = w.shown + "/" + escapeName(path);
    struct stat st {};
    if (::fstatat(::dirfd(dir), name.c_str(), &st, AT_SYMLINK_NOFOLLOW) != 0) continue;  // gone meanwhile
    // macOS's archiver adds metadata beside each file (__MACOSX/._my04.lua, AppleDouble): not a
    // solution, though its name ends in .lua.
    if (isMacMetadata(name)) continue;
    if (S_ISDIR(st.st_mode)) {
      if (depth + 1 > kMaxSubmissionDepth)
        throw RefusedSubmission(shown + " is more than " + std::to_string(kMaxSubmissionDepth) +
                                " folders deep; submit your solution, not a whole disk");
      const int sub = ::openat(::dirfd(dir), name.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
      if (sub < 0) {
        if (errno == ELOOP || errno == ENOTDIR) refuse(shown, S_IFLNK, "a folder");  // replaced meanwhile
        continue;  // unreadable (permissions): nothing in it can be graded
      }
      walk(sub, path, depth + 1, w);
    } else if (S_ISREG(st.st_mode)) {
      if (fs::path(name).extension() == ".lua") w.lua.push_back(path);
      else if (w.others.size() < 20) w.others.push_back(path);
    } else {
      refuse(shown, st.st_mode, "a file or folder");
    }
  }
}

std::string lowered(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// What to rename a file to that was meant as a solution: "lab11_final.LUA" -> "lab11_final.lua",
// "03_x.lua.txt" -> "03_x.lua" (an editor's or a browser's added extension); "" if none.
std::string meantAsLua(const std::string& path) {
  const std::string name = fs::path(path).filename().string(), low = lowered(name);
  if (low.size() > 4 && low.compare(low.size() - 4, 4, ".lua") == 0) return name.substr(0, name.size() - 4) + ".lua";
  const auto dot = low.rfind(".lua.");
  if (dot != std::string::npos && dot > 0) return name.substr(0, dot) + ".lua";
  return "";
}

// "the submission holds no .lua file": with what it holds instead, and the fix.
std::string noLuaFile(const Lab& lab, const std::string& shown, const std::vector<std::string>& others) {
  std::string message = shown + ": the submission holds no .lua file";
  if (others.empty()) return message + " (it is empty; expected your solution, e.g. " + lab.id + ".lua)";
  std::string found, fix;
  for (const std::string& o : others) {
    found += (found.empty() ? "" : ", ") + escapeName(o);
    const std::string meant = meantAsLua(o);
    if (fix.empty() && !meant.empty())
      fix = "rename " + escapeName(fs::path(o).filename().string()) + " to " + escapeName(meant) +
            " (solutions end in .lua, in lower case) and submit again";
  }
  return message + "; found: " + found + (others.size() >= 20 ? ", ..." : "") + "; " +
         (fix.empty() ? "expected your solution, e.g. " + lab.id + ".lua" : fix);
}

}  // namespace

std::string shownPath(const std::string& path) { return escapeName(displayPath(path)); }

std::string findSolutionFile(const Lab& lab, const std::string& submission) {
  const std::string shown = shownPath(submission);
  const std::string root = withoutTrailingSlashes(submission);
  struct stat st {};
  if (::lstat(root.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw std::runtime_error(shown + ": no such file or folder");
    throw std::runtime_error("cannot read " + shown + ": " + std::strerror(errno));
  }
  if (S_ISREG(st.st_mode)) return submission;
  if (!S_ISDIR(st.st_mode)) refuse(shown, st.st_mode, "a solution file or a folder holding one");
  const int fd = ::open(root.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ELOOP || errno == ENOTDIR) refuse(shown, S_IFLNK, "a folder");
    throw std::runtime_error("cannot read " + shown + ": " + std::strerror(errno));
  }
  Walk w{shown, {}, {}, 0};
  walk(fd, "", 0, w);
  std::sort(w.lua.begin(), w.lua.end());
  const fs::path base(submission);
  if (w.lua.size() == 1) return (base / w.lua[0]).string();
  if (w.lua.empty()) throw std::runtime_error(noLuaFile(lab, shown, w.others));
  // Several: prefer the one named like the lab or the starter, then solution.lua.
  std::vector<std::string> preferred = {lab.id + ".lua", "solution.lua"};
  if (!lab.starter.empty()) preferred.insert(preferred.begin() + 1, fs::path(lab.starter).filename().string());
  for (const std::string& name : preferred)
    for (const std::string& p : w.lua)
      if (fs::path(p).filename() == name) return (base / p).string();
  std::string found;
  for (std::size_t i = 0; i < w.lua.size() && i < 20; ++i) found += (found.empty() ? "" : ", ") + escapeName(w.lua[i]);
  if (w.lua.size() > 20) found += ", ...";
  throw std::runtime_error(shown + ": the submission holds several .lua files (" + found +
                           "); expected one, or one named " + lab.id + ".lua");
}

Solution readSubmission(const Lab& lab, const std::string& submission) {
  const std::string file = findSolutionFile(lab, submission);
  const std::string root = withoutTrailingSlashes(submission);
  const std::string relative = file == submission ? "" : fs::path(file).lexically_relative(root).string();
  const int fd = openBeneathNoFollow(root, relative, shownPath(submission));
  std::string text = readAll(fd, kMaxSourceBytes);
  ::close(fd);
  Solution s;
  s.path = file;
  s.display = escapeName(fs::path(file).filename().string());
  s.source = std::move(text);  // more than 1 MiB: each run's load refuses it, naming the limit
  return s;
}

namespace {

// Entries sorted by student name, those that share one merged into a single refused entry.
std::vector<ClassEntry> mergeSameStudent(std::vector<ClassEntry> sorted) {
  std::vector<ClassEntry> out;
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i + 1;
    while (j < sorted.size() && sorted[j].student == sorted[i].student) ++j;
    ClassEntry e = sorted[i];
    if (j - i > 1) {
      std::string names;
      for (std::size_t k = i; k < j; ++k)
        names += (k == i ? "" : k + 1 == j ? " and " : ", ") + shownPath(sorted[k].path);
      e.refusal = std::to_string(j - i) + " submissions under the one student name '" + e.student + "' (" + names +
                  "): not graded; keep one of them (or rename one) and grade the class again";
    }
    out.push_back(std::move(e));
    i = j;
  }
  return out;
}

}  // namespace

std::vector<ClassEntry> listClass(const std::string& folder) {
  std::vector<ClassEntry> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    const fs::file_status st = e.symlink_status(ec);
    if (ec) continue;
    const bool lua = e.path().extension() == ".lua";
    const bool regular = fs::is_regular_file(st), folderEntry = fs::is_directory(st);
    if (regular && !lua) continue;  // a README, the class list, ...: not a student
    // Links and special files are students too: their rows say why they were refused.
    const std::string student = lua && !folderEntry ? e.path().stem().string() : name;
    out.push_back({student, escapeName(student), e.path().string(), ""});
  }
  std::sort(out.begin(), out.end(), [](const ClassEntry& a, const ClassEntry& b) {
    return a.student != b.student ? a.student < b.student : a.path < b.path;
  });
  return mergeSameStudent(std::move(out));
}

}  // namespace osclab::grader
