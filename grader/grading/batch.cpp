// A class at once (gradeBatch, grading.hpp): the reference's runs computed once by a process of
// their own, each submission graded in its own process with a kill timer, the rows gathered
// into the gradebook and the per-student reports, all written whole (writeFilesWhole).
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

#include "engine/recording.hpp"
#include "grader/grading/grading.hpp"
#include "grader/grading/report_text.hpp"
#include "grader/sandbox/interrupt.hpp"
#include "grader/sandbox/untrusted.hpp"
#include "grader/sandbox/worker.hpp"

namespace fs = std::filesystem;

namespace osclab::grader {

namespace {

bool writeAll(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

std::string duration(double s) {
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dh%02dm", int(s) / 3600, (int(s) % 3600) / 60);
  return buf;
}


}  // namespace

void checkOutputFolder(const std::string& dir) {
  const std::string shown = displayPath(dir);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw std::runtime_error("'" + shown + "' is a file, expected a folder to write into");
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create the folder '" + shown + "': " + ec.message());
  const std::string probe = (fs::path(dir) / (".osclab-probe." + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) throw std::runtime_error("cannot write into the folder '" + shown + "': " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

void checkOutputFile(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw std::runtime_error("'" + displayPath(path) + "' is a folder, expected the name of a file to write");
  const fs::path parent = fs::path(path).parent_path();
  checkOutputFolder(parent.empty() ? "." : parent.string());
}

namespace {

// "'a', 'b'" (at most 5 named, then "and N more").
std::string quotedPaths(const std::vector<std::pair<std::string, std::string>>& files, std::size_t from,
                        std::size_t to) {
  std::string s;
  for (std::size_t i = from; i < to && i < from + 5; ++i) s += (i == from ? "'" : ", '") + displayPath(files[i].first) + "'";
  if (to - from > 5) s += " and " + std::to_string(to - from - 5) + " more";
  return s;
}

// Two entries with one path would share a temporary file and overwrite each other's result.
void refuseSharedPaths(const std::vector<std::pair<std::string, std::string>>& files) {
  std::set<std::string> seen;
  for (const auto& f : files)
    if (!seen.insert(fs::path(f.first).lexically_normal().string()).second)
      throw WriteError("two results would be written to '" + displayPath(f.first) +
                       "' (one would overwrite the other); nothing was written");
}

}  // namespace

void writeFilesWhole(const std::vector<std::pair<std::string, std::string>>& files) {
  refuseSharedPaths(files);
  std::vector<std::string> staged;
  auto unstage = [&](std::size_t from) {
    for (std::size_t i = from; i < staged.size(); ++i) std::remove(staged[i].c_str());
  };
  const std::string suffix = ".tmp." + std::to_string(::getpid());
  const std::string none = files.size() == 1 ? "; it was not written" : "; none of the " + std::to_string(files.size()) +
                                                                            " files was written";
  for (const auto& [path, content] : files) {
    const std::string tmp = path + suffix;
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) {
      const std::string why = std::strerror(errno);
      unstage(0);
      throw WriteError("cannot write '" + displayPath(path) + "': " + why + none);
    }
    staged.push_back(tmp);
    const bool written = std::fwrite(content.data(), 1, content.size(), f) == content.size();
    const int writeErrno = errno;
    const bool closed = std::fclose(f) == 0;
    if (!written || !closed) {
      const std::string why = std::strerror(!written ? writeErrno : errno);
      unstage(0);
      throw WriteError("cannot write '" + displayPath(path) + "': " + why + none);
    }
  }
  // Every file is staged whole: now the renames, which leave each file old or new, never half.
  for (std::size_t i = 0; i < files.size(); ++i)
    if (std::rename(staged[i].c_str(), files[i].first.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      unstage(i);
      throw WriteError("cannot write '" + displayPath(files[i].first) + "': " + why +
                       (i == 0 ? none
                               : "; written before it: " + quotedPaths(files, 0, i) + "; not written: " +
                                     quotedPaths(files, i, files.size())));
    }
}

namespace {

// What the class's reference process could not do (a write of its results file that failed),
// in a page shared with the submission processes forked after it: they read it once it exited.
struct ReferenceFailure {
  char message[1024];
};

void copyMessage(ReferenceFailure* f, const std::string& m) {
  if (!f) return;
  const std::size_t n = std::min(m.size(), sizeof f->message - 1);
  std::memcpy(f->message, m.data(), n);
  f->message[n] = '\0';
}

// The temporary folder of a batch, in $TMPDIR (the command points it at its own folder).
std::string makeBatchFolder() {
  const char* base = std::getenv("TMPDIR");
  std::string pattern = std::string(base && *base ? base : "/tmp") + "/osclab-grade-XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data()))
    throw std::runtime_error("cannot create a temporary folder from '" + pattern + "': " + std::strerror(errno));
  return buf.data();
}

// The batch's temporary folder, removed with everything in it when the batch ends.
struct TemporaryFolder {
  std::string path = makeBatchFolder();
  TemporaryFolder() = default;
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;
  ~TemporaryFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// The ReferenceFailure page, shared with every process forked while it lives (null if it could
// not be mapped: the failure's message is then not known, only that there was one).
struct SharedFailurePage {
  void* page = ::mmap(nullptr, sizeof(ReferenceFailure), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  ReferenceFailure* failure = page == MAP_FAILED ? nullptr : new (page) ReferenceFailure{};
  SharedFailurePage() = default;
  SharedFailurePage(const SharedFailurePage&) = delete;
  SharedFailurePage& operator=(const SharedFailurePage&) = delete;
  ~SharedFailurePage() {
    if (page != MAP_FAILED) ::munmap(page, sizeof(ReferenceFailure));
  }
};

// One submission being graded in its own process: its pipe, what it has sent so far, when it
// started, whether its kill timer fired.
struct Slot {
  pid_t pid;
  int fd;
  std::size_t entry;
  std::string data;
  std::chrono::steady_clock::time_point started;
  bool killed = false;
};

// Waits for child `pid`, whatever signals arrive meanwhile; its status.
int reap(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

// A class graded at once (gradeBatch below lists the steps). The reference runs are computed
// once, by a separate process, into a private file; each submission is graded in its own
// process, `jobs` at a time, with a kill timer; the rows come back as JSON through pipes.
class ClassGrading {
 public:
  ClassGrading(const Lab& lab, std::vector<ClassEntry> entries, const BatchOptions& options);

  void startReferenceProcess();
  bool busy() const { return next_ < entries_.size() || !running_.empty() || refFd_ >= 0; }
  void startSubmissions();
  void collectFinished();
  void stopAll(int signal);
  void writeOutputs() const;
  std::vector<BatchRow> takeRows() { return std::move(rows_); }

 private:
  std::map<std::string, RunRecord> referencesFromFile(const std::vector<RunKey>& keys) const;
  void launch(std::size_t i);
  void finish(const Slot& s, int status);
  void reapReference();
  bool readSlot(Slot& s, short revents, std::chrono::steady_clock::time_point now) const;
  void setRow(std::size_t i, GradeReport report, const std::string& status, const std::string& reason);
  void progress(const BatchRow& row) const;

  const Lab& lab_;
  const BatchOptions& options_;
  const std::vector<ClassEntry> entries_;
  std::vector<BatchRow> rows_;
  std::vector<bool> finished_;
  std::vector<RunKey> referenceKeys_;  // the runs whose checks read the reference's
  double limit_ = 0;                   // a submission's kill timer [s]

  TemporaryFolder tmp_;
  const std::string refFile_ = tmp_.path + "/references.json";
  SharedFailurePage failurePage_;
  const pid_t parent_ = ::getpid();
  pid_t refPid_ = -1;
  int refFd_ = -1;          // open while the reference process runs; -1 once it has been reaped
  std::string refProblem_;  // set once the reference process failed: every later submission is not graded

  std::vector<Slot> running_;
  const int jobs_;
  std::size_t next_ = 0, done_ = 0;
  const bool tty_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

ClassGrading::ClassGrading(const Lab& lab, std::vector<ClassEntry> entries, const BatchOptions& options)
    : lab_(lab), options_(options), entries_(std::move(entries)), rows_(entries_.size()),
      finished_(entries_.size(), false), jobs_(std::max(1, options.jobs)),
      tty_(options.progress && isatty(STDERR_FILENO)) {
  double perSubmission = 0;
  for (const Check& c : lab.checks) {
    RunKey k = lab.runOf(c);
    if (c.usesReference) referenceKeys_.push_back(k);
    const Experiment& e = lab.experiments[static_cast<std::size_t>(c.experimentIndex)];
    perSubmission += e.seconds > 0 ? e.seconds : lab.limits.seconds;
  }
  // A hang guard above every worker's own (kWallGuardFactor times its CPU limit).
  limit_ = options.submissionSeconds > 0 ? options.submissionSeconds : perSubmission * kWallGuardFactor + 30;
}

// The reference process takes one of the `jobs` slots and runs beside the first submissions:
// they need its runs only after their own. It holds the write end of a pipe; its exit (end of
// file there) tells the submission processes started before then that the file is complete.
void ClassGrading::startReferenceProcess() {
  int refDone[2];
  if (::pipe(refDone) != 0) throw std::runtime_error(std::string("pipe failed: ") + std::strerror(errno));
  std::cout.flush();
  std::fflush(nullptr);
  refPid_ = fork();
  if (refPid_ < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (refPid_ == 0) {
    ::close(refDone[0]);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent_) std::_Exit(1);
    int code = 0;
    try {
      auto refs = computeReferences(lab_, options_.outputDirectory)(referenceKeys_);
      Json j = Json::object();
      for (const auto& [k, rec] : refs) j[k] = rec.toJson();
      writeFileAtomically(refFile_, dumpJson(j));  // whole or not at all: readers see no half file
    } catch (const std::exception& e) {
      copyMessage(failurePage_.failure, e.what());
      code = 1;
    } catch (...) {
      copyMessage(failurePage_.failure, "unknown error");
      code = 1;
    }
    std::_Exit(code);
  }
  ::close(refDone[1]);
  refFd_ = refDone[0];
}

// In a submission's process, after its own runs: waits for the reference process (if it was
// still running when this submission started), then reads its file.
std::map<std::string, RunRecord> ClassGrading::referencesFromFile(const std::vector<RunKey>& keys) const {
  std::map<std::string, RunRecord> out;
  if (refFd_ >= 0) {
    char c;
    while (::read(refFd_, &c, 1) < 0 && errno == EINTR) {
    }
  }
  Json j;
  {
    std::ifstream in(refFile_);
    if (in) j = Json::parse(in, nullptr, false);
  }
  const std::string failure = failurePage_.failure ? failurePage_.failure->message : "";
  for (const RunKey& k : keys) {
    if (j.is_object() && j.contains(k.key())) {
      out[k.key()] = RunRecord::fromJson(j[k.key()]);
    } else {
      RunRecord r;
      r.kind = "grader error";
      r.error = failure.empty() ? "the class's reference results could not be computed"
                                : "the class's reference results could not be saved: " + failure;
      out[k.key()] = r;
    }
  }
  return out;
}

// The progress bar (on a terminal) or one line per finished student.
void ClassGrading::progress(const BatchRow& row) const {
  if (!options_.progress) return;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double eta = done_ ? elapsed / double(done_) * double(entries_.size() - done_) : 0;
  if (tty_) {
    const int width = 30;
    const int fill = entries_.empty() ? width : int(width * done_ / entries_.size());
    std::fprintf(stderr, "\r  grading [%s%s] %zu/%zu  elapsed %s  ETA %s   ", std::string(fill, '#').c_str(),
                 std::string(width - fill, '.').c_str(), done_, entries_.size(), duration(elapsed).c_str(),
                 duration(eta).c_str());
    if (done_ == entries_.size()) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "graded %zu/%zu %s: %s/%s %s (ETA %s)\n", done_, entries_.size(), row.student.c_str(),
                 fmtPoints(row.report.score).c_str(), fmtPoints(lab_.totalPoints()).c_str(), row.status.c_str(),
                 duration(eta).c_str());
  }
  std::fflush(stderr);
}

void ClassGrading::setRow(std::size_t i, GradeReport report, const std::string& status, const std::string& reason) {
  BatchRow& row = rows_[i];
  row.student = entries_[i].student;
  row.report = std::move(report);
  row.status = status;
  row.reason = reason;
  row.file = row.report.submission.empty() ? shownPath(entries_[i].path) : row.report.submission;
  finished_[i] = true;
  ++done_;
  progress(row);
}

// Forks the process that grades entry `i` and sends its report back as JSON.
void ClassGrading::launch(std::size_t i) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error(std::string("pipe failed: ") + std::strerror(errno));
  std::cout.flush();
  std::fflush(nullptr);
  pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    ::close(fds[0]);
    for (const Slot& s : running_) ::close(s.fd);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // the batch died: so does this grader (and its workers)
    if (::getppid() != parent_) std::_Exit(1);
    int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) {
      dup2(devnull, STDOUT_FILENO);
      dup2(devnull, STDERR_FILENO);
    }
    const std::string out = options_.outputDirectory.empty() ? "" : options_.outputDirectory + "/graded/" + entries_[i].name;
    const ReferenceProvider fromFile = [this](const std::vector<RunKey>& keys) { return referencesFromFile(keys); };
    const GradeReport report = gradeOneSubmission(lab_, entries_[i].path, fromFile, out, 1);
    writeAll(fds[1], dumpJson(report.toJson()));
    ::close(fds[1]);
    std::_Exit(0);
  }
  ::close(fds[1]);
  running_.push_back(Slot{pid, fds[0], i, {}, std::chrono::steady_clock::now()});
}

// The row of a submission whose process ended with `status`.
void ClassGrading::finish(const Slot& s, int status) {
  const std::string path = shownPath(entries_[s.entry].path);
  Json j = Json::parse(s.data, nullptr, false);
  if (s.killed) {
    // Every run has its own limit: a submission's grading that outlives all of them together is
    // the grader's or the machine's problem, never the student's score.
    const std::string reason = "grading took longer than " + duration(limit_) +
                               " (its runs' limits together, twice, plus 30 s) and was stopped";
    setRow(s.entry, graderErrorReport(lab_, path, reason), "grader_error", reason);
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && j.is_object()) {
    GradeReport report = GradeReport::fromJson(j);
    const std::string st = report.status, reason = report.problem;
    setRow(s.entry, std::move(report), st, reason);
  } else {
    const std::string reason = WIFSIGNALED(status) ? "the grading process died of signal " + std::to_string(WTERMSIG(status))
                                                   : "the grading process failed without a report";
    setRow(s.entry, graderErrorReport(lab_, path, reason), "grader_error", reason);
  }
}

void ClassGrading::reapReference() {
  const int status = reap(refPid_);
  ::close(refFd_);
  refFd_ = -1;
  if (!referenceKeys_.empty() && !(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
    const std::string failure = failurePage_.failure ? failurePage_.failure->message : "";
    refProblem_ = failure.empty() ? "the class's reference results could not be computed"
                                  : "the class's reference results could not be saved: " + failure;
  }
}

// Fills the free slots: a refused entry or one that cannot be judged (the reference failed)
// gets its row at once and frees its slot again; every other entry is launched.
void ClassGrading::startSubmissions() {
  const int busy = static_cast<int>(running_.size()) + (refFd_ >= 0 ? 1 : 0);
  for (int free = jobs_ - busy; free > 0 && next_ < entries_.size() && !interruptSignal(); --free) {
    const std::size_t i = next_++;
    if (!entries_[i].refusal.empty()) {  // two submissions under one name: the instructor's call
      setRow(i, ungradedReport(lab_, shownPath(entries_[i].path), entries_[i].refusal), "not_graded",
             entries_[i].refusal);
      ++free;
    } else if (!refProblem_.empty()) {
      // Without the class's reference results no check that reads them can be judged.
      std::string file = entries_[i].path;
      try {
        file = findSolutionFile(lab_, file);
      } catch (const std::exception&) {
      }
      setRow(i, graderErrorReport(lab_, shownPath(file), refProblem_), "grader_error", refProblem_);
      ++free;
    } else {
      launch(i);
    }
  }
}

// Reads what slot `s` sent (when poll says so) and fires its kill timer once it is over the
// limit. True once the slot is done: end of file, or killed.
bool ClassGrading::readSlot(Slot& s, short revents, std::chrono::steady_clock::time_point now) const {
  bool eof = false;
  if (revents & (POLLIN | POLLHUP | POLLERR)) {
    char buf[65536];
    ssize_t n = ::read(s.fd, buf, sizeof buf);
    if (n > 0)
      s.data.append(buf, static_cast<std::size_t>(n));
    else if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN))
      eof = true;
  }
  if (!eof && !s.killed && std::chrono::duration<double>(now - s.started).count() > limit_) {
    ::kill(s.pid, SIGKILL);
    s.killed = true;
  }
  return eof || s.killed;
}

// Waits (at most 200 ms) for the running processes; the reference process's exit frees its
// slot; every submission done gets its row.
void ClassGrading::collectFinished() {
  std::vector<pollfd> pfds;
  for (const Slot& s : running_) pfds.push_back(pollfd{s.fd, POLLIN, 0});
  if (refFd_ >= 0) pfds.push_back(pollfd{refFd_, POLLIN, 0});
  if (pfds.empty()) return;
  if (::poll(pfds.data(), pfds.size(), 200) < 0 && errno == EINTR) return;
  // The reference process exited: its slot is free (later submissions find the file complete).
  if (refFd_ >= 0 && (pfds.back().revents & (POLLIN | POLLHUP | POLLERR))) reapReference();
  if (refFd_ < 0 && pfds.size() > running_.size()) pfds.pop_back();
  const auto now = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < running_.size();) {
    Slot& s = running_[k];
    if (!readSlot(s, pfds[k].revents, now)) {
      ++k;
      continue;
    }
    const int status = reap(s.pid);
    ::close(s.fd);
    s.fd = -1;
    if (interruptSignal()) break;  // what it sent after the signal is not a finished grade
    finish(s, status);
    running_.erase(running_.begin() + static_cast<long>(k));
    pfds.erase(pfds.begin() + static_cast<long>(k));
  }
}

// Stopped by `signal`: the handler has killed every child; reap them, keep the finished rows,
// mark the others interrupted.
void ClassGrading::stopAll(int signal) {
  if (tty_ && done_ < entries_.size()) std::fprintf(stderr, "\n");  // end the progress bar's line
  for (const Slot& s : running_) {
    ::kill(s.pid, SIGKILL);
    reap(s.pid);
    if (s.fd >= 0) ::close(s.fd);
  }
  running_.clear();
  if (refFd_ >= 0) {
    ::kill(refPid_, SIGKILL);
    reapReference();
  }
  const std::string reason = std::string("grading was interrupted (") + interruptSignalName(signal) +
                             ") before this submission was finished";
  for (std::size_t i = 0; i < entries_.size(); ++i)
    if (!finished_[i]) {
      BatchRow& row = rows_[i];
      row.student = entries_[i].student;
      row.report = interruptedReport(lab_, shownPath(entries_[i].path), reason);
      row.status = "interrupted";
      row.reason = reason;
      row.file = shownPath(entries_[i].path);
    }
}

// The per-student files and the gradebook: all staged whole, then renamed, the gradebook last
// (a failure on the way leaves no gradebook that lists a file not written).
void ClassGrading::writeOutputs() const {
  std::vector<std::pair<std::string, std::string>> files;
  for (const BatchRow& row : rows_) {
    if (row.status == "interrupted") continue;
    if (!options_.jsonDirectory.empty())
      files.emplace_back((fs::path(options_.jsonDirectory) / (row.student + ".json")).string(), resultsJson(row.report));
    if (!options_.junitDirectory.empty())
      files.emplace_back((fs::path(options_.junitDirectory) / (row.student + ".xml")).string(), junitXml(row.report));
  }
  if (!options_.gradebook.empty()) files.emplace_back(options_.gradebook, gradebookCsv(lab_, rows_));
  writeFilesWhole(files);
}

}  // namespace

std::vector<BatchRow> gradeBatch(const Lab& lab, const std::string& folder, const BatchOptions& options) {
  std::vector<ClassEntry> entries = listClass(folder);
  for (const std::string& dir : {options.jsonDirectory, options.junitDirectory})
    if (!dir.empty()) checkOutputFolder(dir);  // before any run
  ClassGrading grading(lab, std::move(entries), options);
  grading.startReferenceProcess();
  while (grading.busy() && !interruptSignal()) {
    grading.startSubmissions();
    if (interruptSignal()) break;
    grading.collectFinished();
  }
  if (const int sig = interruptSignal()) grading.stopAll(sig);
  grading.writeOutputs();
  return grading.takeRows();
}

}  // namespace osclab::grader
