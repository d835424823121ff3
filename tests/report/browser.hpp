// Headless Chromium for the report's tests, driven over the DevTools protocol on a pipe
// (--remote-debugging-pipe: JSON messages ending in '\0' on fds 3 and 4), with nothing but
// Debian's `chromium`. Every browser has its own profile folder and process group; every wait
// is bounded (a test fails with what it waited for instead of hanging), and the destructor
// kills the whole group.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace osclab::test {

using Json = nlohmann::json;

/// The chromium executable ($OSCLAB_CHROMIUM, else chromium on $PATH), or "" if none.
std::string findChromium();

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // row-major, 4 bytes per pixel
  const std::uint8_t* at(int x, int y) const { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
};

/// Decodes a PNG (libpng); throws std::runtime_error if it is not one.
Image decodePng(const std::string& png);

class Browser {
 public:
  /// Starts chromium with an empty profile in a new folder under `scratch`. Throws
  /// std::runtime_error if it cannot start or does not answer within `timeoutSeconds`.
  explicit Browser(const std::string& scratch, double timeoutSeconds = 120);  // a hang guard
  ~Browser();
  Browser(const Browser&) = delete;
  Browser& operator=(const Browser&) = delete;

  /// A page of `width` x `height` CSS pixels (a phone's when `mobile`), at device scale 1;
  /// loads `url` and waits for its load event.
  void open(const std::string& url, int width, int height, bool mobile = false);
  /// Evaluates `expression` in the page; returns its value (JSON). Throws on an exception.
  Json evaluate(const std::string& expression);
  /// The viewport as a PNG.
  std::string screenshot();

  /// What the page logged as errors: uncaught exceptions, console.error/assert, browser log
  /// entries of level "error" (a refused resource, a Content-Security-Policy violation).
  const std::vector<std::string>& errors() const { return errors_; }
  /// Every URL the page requested.
  const std::vector<std::string>& requests() const { return requests_; }

 private:
  Json call(const std::string& method, const Json& params, bool session = true);
  Json waitFor(const std::string& event);
  Json next();  // the next message (bounded by the timeout)
  void handleEvent(const Json& message);

  pid_t pid_ = -1;
  int toBrowser_ = -1, fromBrowser_ = -1;
  std::string buffer_, profile_, sessionId_;
  double timeout_;
  int nextId_ = 1;
  std::vector<Json> pendingEvents_;
  std::vector<std::string> errors_, requests_;
};

}  // namespace osclab::test
