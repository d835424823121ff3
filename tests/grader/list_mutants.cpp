// Writes the mutant listing (mutant_listing.hpp) of a source tree to stdout. Regenerate the
// fixture test_mutant_listing.cpp compares with, after a deliberate change to the mutator's rules
// or to a listed file (a solution, starter, mutation fixture or attack), with
//   build/tests/grader/list_mutants . > tests/grader/fixtures/mutants/listing.txt
// and read the diff: every changed line is a mutant made, lost or changed.
#include <cstdio>
#include <exception>

#include "mutant_listing.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: list_mutants SOURCE_TREE\n");
    return 2;
  }
  try {
    std::fputs(osclab::test::mutantListing(argv[1]).c_str(), stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "list_mutants: %s\n", e.what());
    return 1;
  }
  return 0;
}
