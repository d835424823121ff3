// The zip writer, read back by Info-ZIP's unzip (an independent implementation).
#include <catch2/catch.hpp>

#include <cstdio>

#include "grader/grading/zip.hpp"
#include "support.hpp"

using namespace osclab::grader;

namespace {

std::string command(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  pclose(p);
  return out;
}

}  // namespace

TEST_CASE("CRC-32 matches the standard check value", "[zip]") {
  CHECK(crc32("123456789") == 0xCBF43926u);
  CHECK(crc32("") == 0u);
}

TEST_CASE("a written zip is read back whole by unzip, with its permissions", "[zip]") {
  osclab::test::TempDir dir;
  std::string binary(300, '\0');
  for (std::size_t i = 0; i < binary.size(); ++i) binary[i] = static_cast<char>(i * 7);
  const std::string zip = makeZip({{"run_autograder", "#!/bin/sh\necho hi\n", 0755},
                                   {"course/labs/a.lua", "return 1\n", 0644},
                                   {"data.bin", binary, 0644}});
  osclab::test::writeText(dir / "a.zip", zip);
  CHECK(command("unzip -tq " + dir / "a.zip" + " 2>&1").find("No errors detected") != std::string::npos);
  CHECK(command("unzip -p " + dir / "a.zip" + " course/labs/a.lua") == "return 1\n");
  CHECK(command("unzip -p " + dir / "a.zip" + " data.bin") == binary);
  command("cd " + dir.path.string() + " && unzip -q a.zip");
  CHECK(std::filesystem::status(dir / "run_autograder").permissions() ==
        (std::filesystem::perms::owner_all | std::filesystem::perms::group_read | std::filesystem::perms::group_exec |
         std::filesystem::perms::others_read | std::filesystem::perms::others_exec));
  // Same inputs, same bytes.
  CHECK(makeZip({{"x", "y", 0644}}) == makeZip({{"x", "y", 0644}}));
  CHECK_THROWS_WITH(makeZip({{"../evil", "", 0644}}), "zip: bad entry name '../evil'");
}
