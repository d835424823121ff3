// The mutator makes exactly the mutants it made when fixtures/mutants/listing.txt was written
// (list_mutants.cpp says how to regenerate it): the same rule, line, function, diff and mutated
// text for every mutant of every solution, starter, mutation fixture and attack. It guards
// rewrites of the mutator that must not change what it makes; the rules themselves are tested
// against hand-written texts in test_mutants.cpp.
#include <catch2/catch.hpp>

#include <algorithm>
#include <sstream>

#include "mutant_listing.hpp"
#include "support.hpp"

namespace {

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace

TEST_CASE("the mutants of every solution, starter, mutation fixture and attack are the ones in the fixture listing", "[mutants]") {
  const auto expected = lines(osclab::test::readText(osclab::test::fixture("mutants/listing.txt")));
  const auto actual = lines(osclab::test::mutantListing(OSCLAB_SOURCE_TREE));
  REQUIRE(expected.size() > 100);  // the fixture is there and lists the course
  // The first difference, with its line number, says what changed.
  const auto diff = std::mismatch(expected.begin(), expected.end(), actual.begin(), actual.end());
  if (diff.first != expected.end() || diff.second != actual.end())
    FAIL_CHECK("first difference at line " << (diff.first - expected.begin()) + 1 << "\n  fixture: "
               << (diff.first != expected.end() ? *diff.first : "(end)") << "\n  now:     "
               << (diff.second != actual.end() ? *diff.second : "(end)"));
  CHECK(actual.size() == expected.size());
}
