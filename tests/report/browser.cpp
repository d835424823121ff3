// Headless Chromium over the DevTools pipe (see browser.hpp).
#include "browser.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support/png.hpp"

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace fs = std::filesystem;

namespace osclab::test {

namespace {

std::string base64Decode(const std::string& in) {
  static const std::string digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned value = 0;
  int bits = 0;
  for (char c : in) {
    const auto d = digits.find(c);
    if (d == std::string::npos) continue;  // '=' and line breaks
    value = (value << 6) | static_cast<unsigned>(d);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((value >> bits) & 0xff);
    }
  }
  return out;
}

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

std::string findChromium() {
  if (const char* env = std::getenv("OSCLAB_CHROMIUM")) return env;
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = dirs.find(':', start);
    const std::string dir = dirs.substr(start, end == std::string::npos ? std::string::npos : end - start);
    const std::string candidate = (dir.empty() ? "." : dir) + "/chromium";
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return "";
}

Image decodePng(const std::string& png) {
  Image out;
  out.rgba = osclab::test::decodePngAs(png, PNG_FORMAT_RGBA, &out.width, &out.height);
  return out;
}

Browser::Browser(const std::string& scratch, double timeoutSeconds) : timeout_(timeoutSeconds) {
  const std::string chromium = findChromium();
  if (chromium.empty()) throw std::runtime_error("chromium not found on PATH (setup.sh installs Debian's chromium)");
  fs::create_directories(scratch);
  std::string pattern = (fs::path(scratch) / "chromium-profile-XXXXXX").string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (!::mkdtemp(buf.data())) throw std::runtime_error("cannot create a profile folder under " + scratch);
  profile_ = buf.data();
  int in[2], out[2];  // in: we write, chromium reads (its fd 3); out: chromium writes (its fd 4)
  if (::pipe(in) != 0 || ::pipe(out) != 0) throw std::runtime_error("pipe failed");
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    ::setpgid(0, 0);
    ::dup2(in[0], 3);
    ::dup2(out[1], 4);
    for (int fd = 5; fd < 1024; ++fd) ::close(fd);
    const int devnull = ::open("/dev/null", O_RDWR);
    ::dup2(devnull, 0), ::dup2(devnull, 1), ::dup2(devnull, 2);
    const std::string profileArg = "--user-data-dir=" + profile_;
    std::vector<std::string> args = {chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                                     "--no-first-run", "--disable-background-networking", "--disable-component-update",
                                     "--disable-sync", "--disable-extensions", "--hide-scrollbars", "--mute-audio",
                                     "--force-device-scale-factor=1", "--remote-debugging-pipe", profileArg,
                                     "about:blank"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(chromium.c_str(), argv.data());
    ::_exit(127);
  }
  ::setpgid(pid_, pid_);
  ::close(in[0]);
  ::close(out[1]);
  toBrowser_ = in[1];
  fromBrowser_ = out[0];
  ::signal(SIGPIPE, SIG_IGN);
  const Json target = call("Target.createTarget", {{"url", "about:blank"}}, false);
  const Json attached =
      call("Target.attachToTarget", {{"targetId", target.at("targetId")}, {"flatten", true}}, false);
  sessionId_ = attached.at("sessionId").get<std::string>();
  for (const char* domain : {"Page.enable", "Runtime.enable", "Log.enable", "Network.enable"}) call(domain, Json::object());
}

Browser::~Browser() {
  if (toBrowser_ >= 0) ::close(toBrowser_);
  if (fromBrowser_ >= 0) ::close(fromBrowser_);
  if (pid_ > 0) {
    ::kill(-pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  std::error_code ec;
  if (!profile_.empty()) fs::remove_all(profile_, ec);
}

Json Browser::next() {
  const double deadline = now() + timeout_;
  for (;;) {
    const auto end = buffer_.find('\0');
    if (end != std::string::npos) {
      Json message = Json::parse(buffer_.substr(0, end), nullptr, false);
      buffer_.erase(0, end + 1);
      if (!message.is_discarded()) return message;
      continue;
    }
    const double left = deadline - now();
    if (left <= 0) throw std::runtime_error("chromium did not answer within the timeout");
    pollfd p{fromBrowser_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left * 1000) + 1);
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;
    char chunk[65536];
    const ssize_t n = ::read(fromBrowser_, chunk, sizeof chunk);
    if (n <= 0) throw std::runtime_error("chromium closed the DevTools pipe (did it crash?)");
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
}

void Browser::handleEvent(const Json& m) {
  const std::string method = m.value("method", "");
  const Json params = m.value("params", Json::object());
  if (method == "Runtime.exceptionThrown") {
    const Json d = params.value("exceptionDetails", Json::object());
    std::string text = d.value("text", "");
    if (d.contains("exception")) text += " " + d["exception"].value("description", "");
    errors_.push_back("exception: " + text);
  } else if (method == "Runtime.consoleAPICalled") {
    const std::string type = params.value("type", "");
    if (type == "error" || type == "assert") errors_.push_back("console." + type + ": " + params.value("args", Json::array()).dump());
  } else if (method == "Log.entryAdded") {
    const Json e = params.value("entry", Json::object());
    if (e.value("level", "") == "error") errors_.push_back("log: " + e.value("text", "") + " " + e.value("url", ""));
  } else if (method == "Network.requestWillBeSent") {
    requests_.push_back(params.value("request", Json::object()).value("url", ""));
  }
}

Json Browser::call(const std::string& method, const Json& params, bool session) {
  const int id = nextId_++;
  Json message{{"id", id}, {"method", method}, {"params", params}};
  if (session) message["sessionId"] = sessionId_;
  const std::string text = message.dump() + '\0';
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(toBrowser_, text.data() + done, text.size() - done);
    if (n <= 0) throw std::runtime_error("cannot write to chromium's DevTools pipe");
    done += static_cast<std::size_t>(n);
  }
  for (;;) {
    Json m = next();
    if (m.contains("id") && m["id"] == id) {
      if (m.contains("error")) throw std::runtime_error(method + ": " + m["error"].dump());
      return m.value("result", Json::object());
    }
    if (m.contains("method")) {
      handleEvent(m);
      pendingEvents_.push_back(std::move(m));
    }
  }
}

Json Browser::waitFor(const std::string& event) {
  for (auto it = pendingEvents_.begin(); it != pendingEvents_.end(); ++it)
    if (it->value("method", "") == event) {
      Json e = *it;
      pendingEvents_.erase(pendingEvents_.begin(), it + 1);
      return e;
    }
  pendingEvents_.clear();
  for (;;) {
    Json m = next();
    if (!m.contains("method")) continue;
    handleEvent(m);
    if (m["method"] == event) return m;
  }
}

void Browser::open(const std::string& url, int width, int height, bool mobile) {
  call("Emulation.setDeviceMetricsOverride",
       {{"width", width}, {"height", height}, {"deviceScaleFactor", 1}, {"mobile", mobile}});
  pendingEvents_.clear();
  call("Page.navigate", {{"url", url}});
  waitFor("Page.loadEventFired");
}

Json Browser::evaluate(const std::string& expression) {
  const Json r = call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}});
  if (r.contains("exceptionDetails")) throw std::runtime_error("evaluate(" + expression + "): " + r["exceptionDetails"].dump());
  return r.value("result", Json::object()).value("value", Json());
}

std::string Browser::screenshot() {
  const Json r = call("Page.captureScreenshot", {{"format", "png"}});
  return base64Decode(r.at("data").get<std::string>());
}

}  // namespace osclab::test
