// The Gradescope autograder bundle (see gradescope.hpp).
#include "grader/gradescope.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "engine/recording.hpp"
#include "grader/zip.hpp"

namespace fs = std::filesystem;

namespace osclab::grader {

namespace {

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

const char* kSetup = R"sh(#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder image: Debian's packages,
# then osclab built from the sources bundled next to this script and installed on the PATH.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends \
  build-essential cmake pkg-config libsimbody-dev libeigen3-dev liblua5.4-dev \
  libcli11-dev nlohmann-json3-dev gnuplot-nox
cmake -S "$here/osclab" -B "$here/build" -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF
cmake --build "$here/build" -j "$(nproc)" --target osclab
cmake --install "$here/build"
osclab --version
)sh";

// @LAB@ is replaced by the lab script's path under course/.
const char* kRunAutograder = R"sh(#!/usr/bin/env bash
# Gradescope runs this for every submission. It grades /autograder/submission into
# /autograder/results/results.json, and writes results.json even when the grader itself fails
# (score 0 and the reason). OSCLAB_AUTOGRADER_ROOT and OSCLAB_BIN override /autograder and osclab.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="${OSCLAB_AUTOGRADER_ROOT:-/autograder}"
osclab="${OSCLAB_BIN:-osclab}"
results="$root/results/results.json"
mkdir -p "$root/results"
rm -f "$results"
log="$root/results/osclab.log"
"$osclab" grade "$here/course/@LAB@" "$root/submission" --json "$results" --out "$root/results/out" >"$log" 2>&1
code=$?
cat "$log"
if [ ! -s "$results" ]; then
  # The grader did not write its results (not installed, crashed, killed): still a results.json.
  reason="$(tail -c 1500 "$log" | tr -d '\000-\011\013-\037' | sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' | awk '{ printf "%s\\n", $0 }')"
  tmp="$results.tmp.$$"
  printf '{"score": 0, "execution_time": 0, "output": "The autograder could not grade this submission (osclab exited with code %s). This is not a verdict on your code; please tell your instructor.\\n%s", "output_format": "text", "test_output_format": "text", "visibility": "visible", "stdout_visibility": "hidden", "extra_data": {"graded": false}, "tests": [], "leaderboard": []}\n' "$code" "$reason" >"$tmp" && mv "$tmp" "$results"
fi
exit 0
)sh";

bool wantedSource(const fs::path& rel) {
  for (const auto& part : rel) {
    const std::string s = part.string();
    if (s.empty() || s[0] == '.' || s.rfind("build", 0) == 0) return false;
  }
  return true;
}

}  // namespace

std::vector<std::string> writeGradescopeZip(const Lab& lab, const std::string& sourceDir, const std::string& zipPath) {
  std::vector<ZipEntry> entries;
  entries.push_back({"setup.sh", kSetup, 0755});

  // The course files, relative to their common folder.
  std::set<fs::path> course;
  const fs::path labPath = fs::absolute(lab.path()).lexically_normal();
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(labPath.parent_path(), ec))
    if (f.is_regular_file(ec) && f.path().extension() == ".lua") course.insert(f.path().lexically_normal());
  course.insert(labPath);
  if (lab.solution.empty() || !fs::exists(lab.solution))
    throw std::runtime_error(displayPath(lab.path()) + ": the lab's reference solution " +
                             (lab.solution.empty() ? std::string("is not declared") : displayPath(lab.solution) + " does not exist") +
                             "; the autograder needs it");
  for (const std::string& p : {lab.solution, lab.starter, lab.handout})
    if (!p.empty() && fs::exists(p)) course.insert(fs::absolute(p).lexically_normal());
  fs::path root = labPath.parent_path();
  for (const fs::path& p : course) {
    while (!root.empty() && p.lexically_relative(root).begin()->string() == "..") root = root.parent_path();
  }
  std::string labInCourse;
  for (const fs::path& p : course) {
    const std::string rel = p.lexically_relative(root).generic_string();
    if (p == labPath) labInCourse = rel;
    entries.push_back({"course/" + rel, readFile(p), 0644});
  }

  std::string run = kRunAutograder;
  run.replace(run.find("@LAB@"), 5, labInCourse);
  entries.insert(entries.begin() + 1, ZipEntry{"run_autograder", run, 0755});

  // This project's sources, so setup.sh can build osclab inside the image.
  const fs::path src(sourceDir);
  if (!fs::exists(src / "CMakeLists.txt") || !fs::exists(src / "engine"))
    throw std::runtime_error("cannot find osclab's sources at '" + sourceDir +
                             "' (set OSCLAB_SOURCE_DIR to the folder holding its CMakeLists.txt)");
  std::vector<ZipEntry> sources;
  for (const char* top : {"CMakeLists.txt", "setup.sh"})
    if (fs::exists(src / top)) sources.push_back({std::string("osclab/") + top, readFile(src / top), 0644});
  for (const char* dir : {"cmake", "engine", "plot", "lua_bindings", "grader", "app", "sandbox"}) {
    if (!fs::is_directory(src / dir)) continue;
    for (const auto& f : fs::recursive_directory_iterator(src / dir, ec)) {
      if (!f.is_regular_file(ec)) continue;
      const fs::path rel = f.path().lexically_relative(src);
      if (!wantedSource(rel)) continue;
      sources.push_back({"osclab/" + rel.generic_string(), readFile(f.path()), 0644});
    }
  }
  std::sort(sources.begin(), sources.end(), [](const ZipEntry& a, const ZipEntry& b) { return a.name < b.name; });
  for (auto& s : sources) {
    if (s.name == "osclab/setup.sh") s.mode = 0755;
    entries.push_back(std::move(s));
  }

  writeFileAtomically(zipPath, makeZip(entries));
  std::vector<std::string> names;
  for (const ZipEntry& e : entries) names.push_back(e.name);
  return names;
}

}  // namespace osclab::grader
