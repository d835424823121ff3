// Running gnuplot: locating it, spawning it without a shell, the timeout, and delivering its
// output whole or not at all.
#include "plot/gnuplot.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>

extern char** environ;

namespace osclab::plot {

namespace fs = std::filesystem;

std::string gnuplotQuote(const std::string& text) {
  // Inside single quotes gnuplot does no backslash escapes, no macro (@) and no backquote
  // substitution; only '' stands for a quote. Control characters would break the script line.
  std::string out = "'";
  for (char c : text) {
    if (c == '\'')
      out += "''";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      out += ' ';
    else
      out += c;
  }
  out += "'";
  return out;
}

namespace {

bool isExecutableFile(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

std::string searchPath(const std::string& name) {
  const char* pathEnv = std::getenv("PATH");
  std::string paths = pathEnv ? pathEnv : "/usr/bin:/bin";
  std::stringstream ss(paths);
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) dir = ".";
    std::string candidate = dir + "/" + name;
    if (isExecutableFile(candidate)) return candidate;
  }
  return "";
}

double defaultTimeout() {
  if (const char* env = std::getenv("OSCLAB_GNUPLOT_TIMEOUT")) {
    char* end = nullptr;
    double v = std::strtod(env, &end);
    if (end != env && *end == '\0' && v > 0 && std::isfinite(v)) return v;
  }
  return 60.0;
}

/// Private temporary folder, removed with everything in it when the plot is done.
class TempDir {
 public:
  TempDir() {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/osclab-plot-XXXXXX";
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (!::mkdtemp(buf.data()))
      throw PlotError(cat("cannot create a temporary folder for gnuplot from '", pattern,
                          "': ", std::strerror(errno)));
    path_ = buf.data();
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

void writeFile(const std::string& path, const std::string& content) {
  std::ofstream f(path, std::ios::binary);
  f << content;
  f.close();
  if (!f) throw PlotError(cat("cannot write gnuplot input '", path, "'"));
}

std::string readFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return "";
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// gnuplot's terminals (GPVAL_TERMINALS), asked once per executable.
std::string terminalsOf(const std::string& gnuplot, double timeout) {
  static std::mutex mutex;
  static std::map<std::string, std::string> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(gnuplot);
  if (it != cache.end()) return it->second;
  TempDir dir;
  std::string script = dir.path() + "/terminals.gp";
  writeFile(script, "set print '-'\nprint GPVAL_TERMINALS\n");
  detail::ProcessOutcome out = detail::runProcess(gnuplot, {script}, timeout);
  if (out.timedOut)
    throw PlotError(cat("gnuplot (", gnuplot, ") did not answer within ", timeout,
                        " s when asked for its terminals; killed"));
  if (out.exitCode != 0)
    throw PlotError(cat("gnuplot (", gnuplot, ") failed when asked for its terminals (exit code ",
                        out.exitCode, "): ", out.standardError));
  std::string terms = " " + out.standardOutput + " ";
  for (char& c : terms)
    if (std::isspace(static_cast<unsigned char>(c))) c = ' ';
  cache[gnuplot] = terms;
  return terms;
}

bool hasTerminal(const std::string& terminals, const std::string& name) {
  return terminals.find(" " + name + " ") != std::string::npos;
}

std::string trimmed(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s;
}

}  // namespace

std::string findGnuplot(const GnuplotSettings& settings, std::string* whyNot) {
  std::string wanted = settings.executable;
  std::string source = "executable";
  if (wanted.empty()) {
    if (const char* env = std::getenv("OSCLAB_GNUPLOT"); env && *env) {
      wanted = env;
      source = "OSCLAB_GNUPLOT";
    }
  }
  const std::string kSkipped = "skipped: gnuplot not found (install gnuplot-nox)";
  if (wanted.empty()) {
    std::string found = searchPath("gnuplot");
    if (found.empty() && whyNot) *whyNot = kSkipped + ": no 'gnuplot' on PATH";
    return found;
  }
  std::string found = wanted.find('/') != std::string::npos
                          ? (isExecutableFile(wanted) ? wanted : "")
                          : searchPath(wanted);
  if (found.empty() && whyNot)
    *whyNot = cat(kSkipped, ": ", source, " = '", wanted, "' is not an executable file",
                  wanted.find('/') != std::string::npos ? "" : " on PATH");
  return found;
}

namespace detail {

std::string dataRef(int k) { return cat("@@DATA", k, "@@"); }

std::string extensionOf(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool plottable(double v) { return std::isfinite(v) && std::abs(v) <= kLargestPlotted; }

std::string number(double v) {
  if (!plottable(v)) return "NaN";
  if (std::abs(v) < std::numeric_limits<double>::min()) v = 0;
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

namespace {

/// Two pipes, closed on exec: gnuplot's standard output and standard error.
struct OutputPipes {
  int out[2] = {-1, -1}, err[2] = {-1, -1};
  OutputPipes() {
    if (::pipe2(out, O_CLOEXEC) != 0) throw PlotError(cat("pipe: ", std::strerror(errno)));
    if (::pipe2(err, O_CLOEXEC) != 0) {
      ::close(out[0]);
      ::close(out[1]);
      throw PlotError(cat("pipe: ", std::strerror(errno)));
    }
  }
};

/// Starts `executable arguments...` without a shell, standard input from /dev/null and output
/// into the pipes, in its own process group (so that a hanging gnuplot and anything it started
/// die together). The parent's ends for writing are closed here.
pid_t spawnInGroup(const std::string& executable, const std::vector<std::string>& arguments, OutputPipes& pipes) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, pipes.out[1], 1);
  posix_spawn_file_actions_adddup2(&actions, pipes.err[1], 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);

  std::vector<std::string> argvStrings;
  argvStrings.push_back(executable);
  argvStrings.insert(argvStrings.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& s : argvStrings) argv.push_back(s.data());
  argv.push_back(nullptr);

  pid_t pid = 0;
  int rc = ::posix_spawn(&pid, executable.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  ::close(pipes.out[1]);
  ::close(pipes.err[1]);
  if (rc != 0) {
    ::close(pipes.out[0]);
    ::close(pipes.err[0]);
    throw PlotError(cat("cannot start gnuplot '", executable, "': ", std::strerror(rc)));
  }
  return pid;
}

/// The child's two output pipes, read into the outcome's strings as they fill.
class PipeReader {
 public:
  PipeReader(const OutputPipes& pipes, ProcessOutcome& outcome)
      : fds_{{pipes.out[0], POLLIN, 0}, {pipes.err[0], POLLIN, 0}},
        sinks_{&outcome.standardOutput, &outcome.standardError} {}
  ~PipeReader() {
    for (auto& f : fds_)
      if (f.fd >= 0) ::close(f.fd);
  }
  PipeReader(const PipeReader&) = delete;
  PipeReader& operator=(const PipeReader&) = delete;

  int open() const { return open_; }

  /// Waits up to timeoutMs for output and reads what came; false when poll failed.
  bool readSome(int timeoutMs) {
    int n = ::poll(fds_, 2, timeoutMs);
    if (n < 0 && errno != EINTR) return false;
    for (int i = 0; i < 2; ++i) {
      if (fds_[i].fd < 0 || !(fds_[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      ssize_t got = ::read(fds_[i].fd, buf_, sizeof buf_);
      if (got > 0) {
        sinks_[i]->append(buf_, static_cast<size_t>(got));
      } else if (got == 0 || errno != EINTR) {
        close(i);
      }
    }
    return true;
  }

  /// After the child exited: what is left in the pipes, without waiting for grandchildren
  /// holding them open.
  void drain() {
    for (int i = 0; i < 2; ++i) {
      if (fds_[i].fd < 0) continue;
      ::fcntl(fds_[i].fd, F_SETFL, O_NONBLOCK);
      ssize_t got;
      while ((got = ::read(fds_[i].fd, buf_, sizeof buf_)) > 0) sinks_[i]->append(buf_, static_cast<size_t>(got));
      close(i);
    }
  }

 private:
  void close(int i) {
    ::close(fds_[i].fd);
    fds_[i].fd = -1;
    --open_;
  }

  struct pollfd fds_[2];
  std::string* sinks_[2];
  int open_ = 2;
  char buf_[4096];
};

}  // namespace

ProcessOutcome runProcess(const std::string& executable, const std::vector<std::string>& arguments,
                          double timeoutSeconds) {
  OutputPipes pipes;
  const pid_t pid = spawnInGroup(executable, arguments, pipes);
  ProcessOutcome outcome;
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeoutSeconds));
  bool exited = false;
  int status = 0;
  {
    PipeReader pipe(pipes, outcome);
    while (true) {
      auto remaining = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (remaining.count() <= 0) {
        outcome.timedOut = true;
        break;
      }
      if (pipe.open() > 0 && !pipe.readSome(static_cast<int>(std::min<long long>(remaining.count(), 200)))) break;
      pid_t w = ::waitpid(pid, &status, WNOHANG);
      if (w < 0 && errno == ECHILD) {
        // Reaped elsewhere (SIGCHLD ignored by the host program): the exit code is lost, and
        // render() judges by the output file instead.
        w = pid;
        status = 0;
      }
      if (w == pid) {
        exited = true;
        pipe.drain();
        break;
      }
      if (pipe.open() == 0) ::usleep(10000);  // pipes closed, process not yet reaped
    }
  }
  if (!exited) {
    ::kill(-pid, SIGKILL);
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    outcome.exitCode = -1;
    return outcome;
  }
  outcome.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return outcome;
}

namespace {

/// The output's extension (".png", ...; "" for the terminal), after checking that the job can
/// go there: an animation to a .gif only, a picture to .png, .svg or .pdf, a file not a folder.
std::string checkedExtension(const Job& job, const Output& output) {
  std::string ext;
  if (!output.terminal) {
    if (output.file.empty()) throw PlotError("plot output: no file name given");
    ext = extensionOf(output.file);
    if (job.animation) {
      if (ext != ".gif")
        throw PlotError(cat("animation file '", output.file, "': unsupported extension '", ext,
                            "' (expected .gif)"));
    } else if (ext != ".png" && ext != ".svg" && ext != ".pdf") {
      throw PlotError(cat("plot file '", output.file, "': unsupported extension '", ext,
                          "' (expected .png, .svg or .pdf)"));
    }
    if (fs::is_directory(output.file))
      throw PlotError(cat("plot file '", output.file, "' is a folder"));
  } else if (job.animation) {
    throw PlotError("an animation cannot go to the terminal (give a .gif file)");
  }
  if (output.width < 0 || output.height < 0)
    throw PlotError(cat("plot size must be positive, got ", output.width, " x ", output.height));
  return ext;
}

/// The "set terminal" line for the output: the size given or the job's default, cairo where
/// this gnuplot has it.
std::string terminalLine(const Job& job, const Output& output, const std::string& ext, const std::string& gnuplot,
                         double timeout) {
  const int w = output.width > 0 ? output.width : (output.terminal ? job.defaultColumns : job.defaultWidth);
  const int h = output.height > 0 ? output.height : (output.terminal ? job.defaultLines : job.defaultHeight);
  std::ostringstream line;
  if (output.terminal) {
    line << "set terminal dumb size " << w << "," << h << " nofeed noenhanced mono\n";
  } else if (ext == ".png") {
    if (hasTerminal(terminalsOf(gnuplot, timeout), "pngcairo"))
      line << "set terminal pngcairo size " << w << "," << h << " noenhanced font 'Sans,10' background rgb 'white'\n";
    else
      line << "set terminal png size " << w << "," << h << " noenhanced background rgb 'white'\n";
  } else if (ext == ".svg") {
    line << "set terminal svg size " << w << "," << h << " noenhanced font 'Sans,11' background rgb 'white'\n";
  } else if (ext == ".pdf") {
    if (!hasTerminal(terminalsOf(gnuplot, timeout), "pdfcairo"))
      throw PlotError(cat("plot file '", output.file, "': this gnuplot (", gnuplot,
                          ") has no pdfcairo terminal, which .pdf needs (use .png or .svg)"));
    // 150 px per inch: an 800 px plot is 5.3 in wide, about a page column with 9 pt text.
    line << "set terminal pdfcairo size " << w / 150.0 << "in," << h / 150.0
         << "in noenhanced font 'Sans,9' linewidth 1.2\n";
  } else if (ext == ".gif") {
    if (!hasTerminal(terminalsOf(gnuplot, timeout), "gif"))
      throw PlotError(cat("animation file '", output.file, "': this gnuplot (", gnuplot, ") has no gif terminal"));
    line << "set terminal gif animate delay " << job.gifDelay << " loop 0 optimize size " << w << "," << h
         << " noenhanced background rgb 'white'\n";
  }
  return line.str();
}

/// The job's body with each data file written into `dir` and its reference replaced by the
/// file's quoted path.
std::string bodyWithDataFiles(const Job& job, const std::string& dir) {
  std::string body = job.body;
  for (size_t k = 0; k < job.dataFiles.size(); ++k) {
    std::string file = cat(dir, "/data", k, ".dat");
    writeFile(file, job.dataFiles[k]);
    const std::string ref = dataRef(static_cast<int>(k));
    const std::string quoted = gnuplotQuote(file);
    for (size_t pos = body.find(ref); pos != std::string::npos; pos = body.find(ref, pos + quoted.size()))
      body.replace(pos, ref.size(), quoted);
  }
  return body;
}

/// What gnuplot wrote to `rendered`; a timeout, a failure or nothing written is an error.
std::string renderedOutput(const ProcessOutcome& run, const std::string& rendered, const Output& output,
                           const std::string& gnuplot, double timeout) {
  const std::string what = output.terminal ? std::string("terminal plot") : "plot '" + output.file + "'";
  if (run.timedOut)
    throw PlotError(cat(what, ": gnuplot (", gnuplot, ") still running after ", timeout,
                        " s; killed (timeout: OSCLAB_GNUPLOT_TIMEOUT)"));
  if (run.exitCode != 0)
    throw PlotError(cat(what, ": gnuplot (", gnuplot, ") failed with exit code ", run.exitCode,
                        ": ", trimmed(run.standardError)));
  std::string content = readFile(rendered);
  if (content.empty())
    throw PlotError(cat(what, ": gnuplot (", gnuplot, ") wrote nothing: ", trimmed(run.standardError)));
  return content;
}

/// The picture into output.file, whole or not at all (its folder created if need be).
void deliver(const std::string& content, const Output& output) {
  fs::path destination(output.file);
  std::error_code ec;
  if (destination.has_parent_path()) fs::create_directories(destination.parent_path(), ec);
  if (ec)
    throw PlotError(cat("plot file '", output.file, "': cannot create its folder: ", ec.message()));
  try {
    writeFileAtomically(output.file, content);
  } catch (const std::exception& e) {
    throw PlotError(cat("plot file '", output.file, "': ", e.what()));
  }
}

}  // namespace

PlotResult render(const Job& job, const Output& output, const GnuplotSettings& settings) {
  // Check what was asked for before looking for gnuplot: bad input is an error either way.
  const std::string ext = checkedExtension(job, output);
  PlotResult result;
  std::string whyNot;
  std::string gnuplot = findGnuplot(settings, &whyNot);
  if (gnuplot.empty()) {
    result.status = PlotResult::Status::Skipped;
    result.reason = whyNot;
    return result;
  }
  const double timeout = settings.timeoutSeconds > 0 ? settings.timeoutSeconds : defaultTimeout();

  TempDir dir;
  const std::string rendered = dir.path() + "/plot" + (output.terminal ? std::string(".txt") : ext);
  std::ostringstream script;
  script << "set encoding utf8\n" << terminalLine(job, output, ext, gnuplot, timeout);
  script << "set output " << gnuplotQuote(rendered) << "\n";
  script << bodyWithDataFiles(job, dir.path()) << "\nunset output\n";
  const std::string scriptFile = dir.path() + "/plot.gp";
  writeFile(scriptFile, script.str());

  std::string content = renderedOutput(runProcess(gnuplot, {scriptFile}, timeout), rendered, output, gnuplot, timeout);
  if (output.terminal) {
    content.erase(std::remove(content.begin(), content.end(), '\f'), content.end());  // page feeds
    result.text = content;
    return result;
  }
  deliver(content, output);
  result.path = output.file;
  return result;
}

}  // namespace detail
}  // namespace osclab::plot
