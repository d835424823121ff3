// Every mutant the mutator makes of the course's solutions and starters, the mutation
// fixtures and the sandbox's attack corpus (odd Lua of every kind), one line each, for
// test_mutant_listing.cpp (which compares it with fixtures/mutants/listing.txt, the listing the
// mutator gave when the fixture was written) and list_mutants.cpp (which writes it).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "grader/mutator/mutants.hpp"

namespace osclab::test {

/// FNV-1a, 64 bits: a short, stable name for a mutated source in the listing.
inline std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return h;
}

/// The Lua files whose mutants are listed, sorted. Not labs/: their Lua is the lab's, not a
/// solution's, and changes with the handouts.
inline std::vector<std::filesystem::path> listedSources(const std::filesystem::path& sourceTree) {
  std::vector<std::filesystem::path> files;
  for (const char* dir : {"solutions", "starters", "tests/grader/fixtures/mutants", "tests/sandbox/attacks"})
    for (const auto& entry : std::filesystem::recursive_directory_iterator(sourceTree / dir))
      if (entry.path().extension() == ".lua") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

/// One header line per file (its name, the hash of its text, how many mutants and stillborn, or
/// why none are made), then one line per mutant: rule, line, function, the one-line diff, the
/// hash of its source.
inline std::string mutantListing(const std::filesystem::path& sourceTree) {
  std::ostringstream out;
  for (const auto& path : listedSources(sourceTree)) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    const std::string name = std::filesystem::relative(path, sourceTree).string();
    char hash[17];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(fnv1a(text.str())));
    grader::MutantSet set;
    try {
      set = grader::generateMutants(text.str());
    } catch (const std::exception& e) {
      out << "# " << name << " " << hash << " refused: " << e.what() << "\n";
      continue;
    }
    out << "# " << name << " " << hash << " mutants " << set.mutants.size() << " stillborn " << set.stillborn << "\n";
    for (const grader::Mutant& m : set.mutants) {
      std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(fnv1a(m.source)));
      out << name << "\t" << m.rule << "\t" << m.line << "\t" << m.function << "\t" << m.diff() << "\t" << hash << "\n";
    }
  }
  return out.str();
}

}  // namespace osclab::test
