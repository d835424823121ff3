// Independent readers of the plot output formats, for the tests: PNG chunks, an XML
// well-formedness check, the GIF block structure. Written from the format specifications, not
// from gnuplot's output, so a broken file fails them.
#pragma once

#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace osclab::test {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

inline uint32_t bigEndian32(const std::string& s, size_t at) {
  return (uint32_t(uint8_t(s[at])) << 24) | (uint32_t(uint8_t(s[at + 1])) << 16) |
         (uint32_t(uint8_t(s[at + 2])) << 8) | uint32_t(uint8_t(s[at + 3]));
}

struct PngInfo {
  bool valid = false;
  uint32_t width = 0, height = 0;
  bool hasIend = false;
};

/// PNG: the 8-byte signature, IHDR first (width, height), chunks walked to IEND.
inline PngInfo readPng(const std::string& s) {
  PngInfo info;
  static const std::string sig("\x89PNG\r\n\x1a\n", 8);
  if (s.size() < 33 || s.compare(0, 8, sig) != 0 || s.compare(12, 4, "IHDR") != 0) return info;
  info.width = bigEndian32(s, 16);
  info.height = bigEndian32(s, 20);
  for (size_t at = 8; at + 12 <= s.size();) {
    uint32_t len = bigEndian32(s, at);
    std::string type = s.substr(at + 4, 4);
    if (type == "IEND") info.hasIend = true;
    at += 12 + static_cast<size_t>(len);
  }
  info.valid = info.hasIend;
  return info;
}

/// A small XML well-formedness check: balanced, properly nested tags, quoted attributes,
/// comments, CDATA, processing instructions and a DOCTYPE. Returns the root element's name, or
/// "" (with *error set) when the text is not well-formed XML.
inline std::string xmlRoot(const std::string& s, std::string* error) {
  std::vector<std::string> open;
  std::string root;
  size_t i = 0;
  auto fail = [&](const std::string& why) {
    *error = why + " at byte " + std::to_string(i);
    return std::string();
  };
  auto isName = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':' || c == '-' || c == '.'; };
  while (i < s.size()) {
    if (s[i] != '<') {
      if (open.empty() && !std::isspace(static_cast<unsigned char>(s[i]))) return fail("text outside the root");
      ++i;
      continue;
    }
    if (s.compare(i, 4, "<!--") == 0) {
      size_t e = s.find("-->", i + 4);
      if (e == std::string::npos) return fail("unterminated comment");
      i = e + 3;
    } else if (s.compare(i, 9, "<![CDATA[") == 0) {
      size_t e = s.find("]]>", i + 9);
      if (e == std::string::npos || open.empty()) return fail("bad CDATA");
      i = e + 3;
    } else if (s.compare(i, 2, "<?") == 0) {
      size_t e = s.find("?>", i + 2);
      if (e == std::string::npos) return fail("unterminated processing instruction");
      i = e + 2;
    } else if (s.compare(i, 2, "<!") == 0) {  // DOCTYPE, possibly with an internal subset
      int depth = 0;
      size_t j = i + 2;
      for (; j < s.size(); ++j) {
        if (s[j] == '[') ++depth;
        if (s[j] == ']') --depth;
        if (s[j] == '>' && depth == 0) break;
      }
      if (j >= s.size()) return fail("unterminated declaration");
      i = j + 1;
    } else if (s.compare(i, 2, "</") == 0) {
      size_t j = i + 2;
      while (j < s.size() && isName(s[j])) ++j;
      std::string name = s.substr(i + 2, j - i - 2);
      while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
      if (j >= s.size() || s[j] != '>') return fail("bad end tag");
      if (open.empty() || open.back() != name) return fail("end tag </" + name + "> does not match");
      open.pop_back();
      i = j + 1;
    } else {
      size_t j = i + 1;
      while (j < s.size() && isName(s[j])) ++j;
      std::string name = s.substr(i + 1, j - i - 1);
      if (name.empty()) return fail("empty tag name");
      if (open.empty() && !root.empty()) return fail("second root element");
      if (root.empty()) root = name;
      bool selfClosing = false;
      while (true) {
        while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
        if (j >= s.size()) return fail("unterminated tag");
        if (s[j] == '>') { ++j; break; }
        if (s.compare(j, 2, "/>") == 0) { selfClosing = true; j += 2; break; }
        size_t a = j;
        while (j < s.size() && isName(s[j])) ++j;
        if (j == a) return fail("bad attribute name in <" + name + ">");
        while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
        if (j >= s.size() || s[j] != '=') return fail("attribute without value in <" + name + ">");
        ++j;
        while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
        if (j >= s.size() || (s[j] != '"' && s[j] != '\'')) return fail("unquoted attribute in <" + name + ">");
        size_t e = s.find(s[j], j + 1);
        if (e == std::string::npos) return fail("unterminated attribute");
        if (s.substr(j + 1, e - j - 1).find('<') != std::string::npos) return fail("'<' in attribute");
        j = e + 1;
      }
      if (!selfClosing) open.push_back(name);
      i = j;
    }
  }
  if (!open.empty()) return fail("unclosed <" + open.back() + ">");
  if (root.empty()) return fail("no root element");
  return root;
}

/// GIF: "GIF89a", then the block structure walked to the trailer; returns the number of images
/// (frames), or -1 if the structure is broken.
inline int gifFrames(const std::string& s) {
  if (s.size() < 13 || s.compare(0, 6, "GIF89a") != 0) return -1;
  size_t at = 13;
  auto u8 = [&](size_t k) { return static_cast<uint8_t>(s[k]); };
  if (u8(10) & 0x80) at += 3u * (1u << ((u8(10) & 7) + 1));  // global colour table
  auto skipSubBlocks = [&]() {
    while (at < s.size()) {
      uint8_t n = u8(at++);
      if (n == 0) return true;
      at += n;
    }
    return false;
  };
  int frames = 0;
  while (at < s.size()) {
    uint8_t b = u8(at++);
    if (b == 0x3B) return frames;  // trailer
    if (b == 0x21) {               // extension: label, sub-blocks
      ++at;
      if (!skipSubBlocks()) return -1;
    } else if (b == 0x2C) {        // image descriptor
      if (at + 9 > s.size()) return -1;
      uint8_t flags = u8(at + 8);
      at += 9;
      if (flags & 0x80) at += 3u * (1u << ((flags & 7) + 1));  // local colour table
      ++at;                                                     // LZW minimum code size
      if (!skipSubBlocks()) return -1;
      ++frames;
    } else {
      return -1;
    }
  }
  return -1;  // no trailer
}

}  // namespace osclab::test
