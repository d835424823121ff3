// A strict XML 1.0 parser for the tests of every JUnit file the suite writes: xmllint (libxml2-utils,
// setup.sh's packages), or python3's xml.etree (expat, as strict) where xmllint is missing. The
// suite's own small checker (tests/grader/support.hpp, parseXml) reads the structure; this one
// says whether a CI system's parser would accept the file at all (every character in XML's Char
// production, entities, nesting, UTF-8).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace osclab::test {

/// "" when `xml` is well-formed XML to a strict parser, else the parser's complaint (or why no
/// parser could be run: the test then fails, it never passes unparsed).
inline std::string strictXmlProblem(const std::string& xml) {
  char tmpl[] = "/tmp/osclab-xml-XXXXXX";
  const int fd = ::mkstemp(tmpl);
  if (fd < 0) return "cannot create a temporary file for the XML";
  ::close(fd);
  const std::string file = tmpl, log = file + ".log";
  std::ofstream(file, std::ios::binary) << xml;
  const std::string xmllint = "command -v xmllint >/dev/null 2>&1 && xmllint --noout '" + file + "' >'" + log + "' 2>&1";
  const std::string python = "python3 -c 'import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])' '" + file +
                             "' >'" + log + "' 2>&1";
  int status = std::system(("command -v xmllint >/dev/null 2>&1 || exit 127; " + xmllint).c_str());
  int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code == 127) {
    status = std::system(python.c_str());
    code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::ifstream in(log);
  std::ostringstream said;
  said << in.rdbuf();
  std::remove(file.c_str());
  std::remove(log.c_str());
  if (code == 0) return "";
  if (code == 127) return "no strict XML parser: install libxml2-utils (xmllint) or python3";
  return "not well-formed XML: " + said.str();
}

}  // namespace osclab::test
