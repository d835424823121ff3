// Helpers shared by the grader's tests: fixture paths, temporary folders, a small XML checker.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/xml.hpp"

namespace osclab::test {

inline std::string fixture(const std::string& name) { return std::string(OSCLAB_FIXTURES) + "/" + name; }

/// A fresh temporary folder, removed when the object goes.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/osclab-test-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

inline void writeText(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

inline std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// A minimal XML reader: checks well-formedness with a strict parser (strictXmlProblem) and its
/// own (balanced tags, quoted attributes, known entities), and returns the elements as "path" strings ("testsuites/testsuite/testcase") with
/// their attributes, enough to check a JUnit file's structure.
struct XmlElement {
  std::string path, name;
  std::vector<std::pair<std::string, std::string>> attributes;
  std::string attribute(const std::string& key) const {
    for (const auto& [k, v] : attributes)
      if (k == key) return v;
    return "<none>";
  }
};

inline std::vector<XmlElement> parseXml(const std::string& xml, std::string& error) {
  // First a strict parser (xmllint): well-formed to it, or the complaint is the error.
  error = strictXmlProblem(xml);
  if (!error.empty()) return {};
  std::vector<XmlElement> out;
  std::vector<std::string> stack;
  std::size_t i = 0;
  auto fail = [&](const std::string& what) {
    error = what + " at byte " + std::to_string(i);
    return std::vector<XmlElement>{};
  };
  auto checkText = [&](const std::string& text) {
    for (std::size_t k = 0; k < text.size(); ++k) {
      if (text[k] == '<') return false;
      if (text[k] == '&') {
        const auto semi = text.find(';', k);
        if (semi == std::string::npos) return false;
        const std::string ent = text.substr(k, semi - k + 1);
        if (ent != "&amp;" && ent != "&lt;" && ent != "&gt;" && ent != "&quot;" && ent != "&apos;") return false;
      }
    }
    return true;
  };
  if (xml.rfind("<?xml", 0) == 0) i = xml.find("?>") + 2;
  while (i < xml.size()) {
    const auto lt = xml.find('<', i);
    if (lt == std::string::npos) {
      if (!checkText(xml.substr(i))) return fail("bad text");
      break;
    }
    if (!checkText(xml.substr(i, lt - i))) return fail("bad text");
    const auto gt = xml.find('>', lt);
    if (gt == std::string::npos) return fail("unclosed tag");
    std::string tag = xml.substr(lt + 1, gt - lt - 1);
    i = gt + 1;
    if (!tag.empty() && tag[0] == '/') {
      if (stack.empty() || stack.back() != tag.substr(1)) return fail("mismatched </" + tag.substr(1) + ">");
      stack.pop_back();
      continue;
    }
    const bool selfClosing = !tag.empty() && tag.back() == '/';
    if (selfClosing) tag.pop_back();
    XmlElement e;
    std::size_t p = tag.find_first_of(" \t\n");
    e.name = tag.substr(0, p);
    while (p != std::string::npos && p < tag.size()) {
      p = tag.find_first_not_of(" \t\n", p);
      if (p == std::string::npos) break;
      const auto eq = tag.find('=', p);
      if (eq == std::string::npos || eq + 1 >= tag.size() || tag[eq + 1] != '"') return fail("bad attribute in <" + e.name + ">");
      const auto close = tag.find('"', eq + 2);
      if (close == std::string::npos) return fail("unterminated attribute");
      const std::string value = tag.substr(eq + 2, close - eq - 2);
      if (!checkText(value)) return fail("bad attribute value");
      e.attributes.emplace_back(tag.substr(p, eq - p), value);
      p = close + 1;
    }
    std::string path;
    for (const auto& s : stack) path += s + "/";
    e.path = path + e.name;
    out.push_back(e);
    if (!selfClosing) stack.push_back(e.name);
  }
  if (!stack.empty()) return fail("unclosed <" + stack.back() + ">");
  return out;
}

}  // namespace osclab::test
