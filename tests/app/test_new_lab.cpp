// `osclab new-lab NAME`: the skeleton runs and grades as it stands.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "run.hpp"

using namespace osclab::test;
using Catch::Matchers::Contains;

TEST_CASE("the new-lab skeleton runs with its reference, which gets full marks, and the starter gets none", "[app][new-lab]") {
  TempDir course;
  Result made = runOsclab("new-lab 09_impedance --title 'Lab 09: impedance'", course.path.string());
  INFO(made.out << made.err);
  REQUIRE(made.code == 0);
  for (const char* f : {"labs/09_impedance.lua", "docs/labs/09_impedance.md", "starters/09_impedance.lua",
                        "solutions/09_impedance.lua"})
    CHECK(std::filesystem::exists(course / f));
  CHECK_THAT(readText(course / "labs/09_impedance.lua"), Contains("id       = \"09_impedance\""));

  Result practice = runOsclab("labs/09_impedance.lua", course.path.string());
  INFO(practice.out << practice.err);
  CHECK(practice.code == 0);
  CHECK_THAT(practice.out, Contains("Lab 09: impedance") && Contains("docs/labs/09_impedance.md") &&
                               Contains("1 hidden check (2 points)"));
  CHECK(std::filesystem::exists(course / "out/09_impedance/set_point.csv"));

  Result reference = runOsclab("grade labs/09_impedance.lua solutions/09_impedance.lua --json r.json", course.path.string());
  INFO(reference.out << reference.err);
  CHECK(reference.code == 0);
  CHECK(nlohmann::json::parse(readText(course / "r.json"))["score"] == 6);

  Result starter = runOsclab("grade labs/09_impedance.lua starters/09_impedance.lua --json s.json", course.path.string());
  INFO(starter.out << starter.err);
  CHECK(starter.code == 1);
  CHECK(nlohmann::json::parse(readText(course / "s.json"))["score"] == 0);
}

TEST_CASE("new-lab refuses to overwrite and checks the name", "[app][new-lab]") {
  TempDir course;
  REQUIRE(runOsclab("new-lab 10_x", course.path.string()).code == 0);
  Result again = runOsclab("new-lab 10_x", course.path.string());
  CHECK(again.code == 2);
  CHECK_THAT(again.err, Contains("labs/10_x.lua exists already; not overwriting it"));
  Result bad = runOsclab("new-lab 'a b'", course.path.string());
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Contains("NAME: expected letters, digits, '_' and '-'") && Contains("got 'a b'"));
}

TEST_CASE("every osclab type a starter, solution or template annotates with is defined in docs/osclab.meta.lua",
          "[app][new-lab][docs]") {
  // An editor with the Lua language server reads these annotations against osclab.meta.lua: an
  // undefined type (osclab.Vector for osclab.Vec) gives the student no completion and a warning.
  const std::string root = OSCLAB_SOURCE_TREE;
  const std::string meta = readText(root + "/docs/osclab.meta.lua");
  std::set<std::string> defined;
  const std::regex definition(R"(---@(?:class|alias)\s+(osclab(?:\.\w+)?))");
  for (auto it = std::sregex_iterator(meta.begin(), meta.end(), definition); it != std::sregex_iterator(); ++it)
    defined.insert((*it)[1]);
  REQUIRE(defined.count("osclab.Vec"));
  const std::regex use(R"(---@(?:param|return|type|field)\b[^\n]*?\b(osclab\.[A-Z]\w*))");
  std::size_t uses = 0;
  for (const char* folder : {"app/templates", "starters", "solutions"})
    for (const auto& e : std::filesystem::directory_iterator(root + "/" + folder)) {
      if (e.path().extension() != ".lua") continue;
      const std::string text = readText(e.path().string());
      for (auto it = std::sregex_iterator(text.begin(), text.end(), use); it != std::sregex_iterator(); ++it, ++uses) {
        INFO(e.path().string() << ": " << (*it)[0]);
        CHECK(defined.count((*it)[1]));
      }
    }
  CHECK(uses > 10);  // the annotations were found at all
}
