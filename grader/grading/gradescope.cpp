// The Gradescope autograder bundle (see gradescope.hpp).
#include "grader/grading/gradescope.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "engine/recording.hpp"
#include "grader/grading/zip.hpp"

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

// setup.sh of the bundle. Gradescope runs it once, as root, in /autograder/source.
const char* kSetup = R"sh(#!/usr/bin/env bash
# Gradescope runs this once, as root, in /autograder/source when it builds the autograder image:
# the system's packages (Simbody, Eigen, Lua 5.4, CLI11, nlohmann-json, gnuplot, build tools),
# then osclab built from the sources bundled in osclab/ and installed on the PATH.
# Works on Ubuntu 22.04 (Gradescope's default base image; Simbody 3.6.1 from universe), Ubuntu
# 24.04 and Debian 12 (Simbody 3.7); on any other system it stops, naming the image to choose.
#   OSCLAB_SETUP_DRY_RUN=1  print what would change the machine (apt, sources, build) and do none of it
#   OSCLAB_OS_RELEASE=FILE  read FILE instead of /etc/os-release; OSCLAB_APT_DIR=DIR instead of /etc/apt
#   OSCLAB_PREFIX=DIR       install osclab there instead of /usr/local
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
os_release="${OSCLAB_OS_RELEASE:-/etc/os-release}"
apt_dir="${OSCLAB_APT_DIR:-/etc/apt}"
dry_run="${OSCLAB_SETUP_DRY_RUN:-0}"
prefix="${OSCLAB_PREFIX:-/usr/local}"
export DEBIAN_FRONTEND=noninteractive

say() { echo "setup.sh: $*"; }
fail() { echo "setup.sh: $*" >&2; exit 1; }
# Runs a command that changes the machine, as root (sudo only when not root), or prints it.
as_root() {
  if [ "$dry_run" = 1 ]; then echo "would run: $*"; return 0; fi
  if [ "$(id -u)" -eq 0 ]; then "$@"
  elif command -v sudo >/dev/null; then sudo env DEBIAN_FRONTEND=noninteractive "$@"
  else fail "need root (or sudo) to run: $*"; fi
}
run() { if [ "$dry_run" = 1 ]; then echo "would run: $*"; else "$@"; fi; }
# One os-release field (os-release(5): KEY=value, the value maybe quoted), without running the file.
os_field() { sed -n "s/^$1=//p" "$os_release" | head -n 1 | sed -e 's/^"\(.*\)"$/\1/' -e "s/^'\(.*\)'$/\1/"; }

[ -r "$os_release" ] || fail "cannot read $os_release, so cannot tell which system this is"
os_id="$(os_field ID)"
os_version="$(os_field VERSION_ID)"
codename="$(os_field VERSION_CODENAME)"
pretty="$(os_field PRETTY_NAME)"
pretty="${pretty:-$os_id $os_version}"
case "$os_id:$os_version" in
  ubuntu:22.04|ubuntu:24.04|debian:12) say "building for $pretty" ;;
  *) fail "this image runs $pretty ($os_release), but osclab's autograder is built for Ubuntu 22.04, Ubuntu 24.04 or Debian 12.
  On Gradescope, choose the base image 'Ubuntu 22.04' (the default; or 'Ubuntu 24.04') in the assignment's
  Configure Autograder page, then upload the zip again." ;;
esac

# Ubuntu keeps Simbody, Lua 5.4, CLI11, nlohmann-json and gnuplot in its universe component.
# Ubuntu's own images enable it, a trimmed one may not: then a sources line of our own enables it,
# on the mirror the image already uses (add-apt-repository is not in every image).
if [ "$os_id" = ubuntu ]; then
  sources=()
  for f in "$apt_dir/sources.list" "$apt_dir/sources.list.d"; do [ -e "$f" ] && sources+=("$f"); done
  ((${#sources[@]})) || fail "no apt sources in $apt_dir (sources.list or sources.list.d)"
  if grep -rqsE '^[^#]*\buniverse\b' "${sources[@]}"; then
    say "Ubuntu's universe component is enabled"
  else
    [ -n "$codename" ] || fail "$os_release names no VERSION_CODENAME, needed to enable Ubuntu's universe component"
    mirror="$({ grep -rhsE '^(deb[[:space:]]|URIs:)' "${sources[@]}" || true; } | { grep -v security || true; } |
              sed -E -e 's/^deb[[:space:]]+(\[[^]]*\][[:space:]]+)?//' -e 's/^URIs:[[:space:]]*//' | awk 'NR == 1 { print $1 }')"
    mirror="${mirror:-http://archive.ubuntu.com/ubuntu}"
    list="$apt_dir/sources.list.d/osclab-universe.list"
    lines="deb $mirror $codename universe
deb $mirror $codename-updates universe
deb $mirror $codename-security universe"
    say "enabling Ubuntu's universe component: $list"
    if [ "$dry_run" = 1 ]; then echo "would write $list:"; echo "$lines"
    else printf '%s\n' "$lines" | as_root tee "$list" >/dev/null; fi
  fi
fi

packages=(build-essential cmake pkg-config libsimbody-dev libeigen3-dev liblua5.4-dev
          libcli11-dev nlohmann-json3-dev liburdfdom-dev libtinyxml-dev gnuplot-nox)
as_root apt-get update -qq
as_root apt-get install -y -qq --no-install-recommends "${packages[@]}" ||
  fail "apt-get could not install ${packages[*]} on $pretty (see its message above)"
[ "$dry_run" = 1 ] || dpkg-query -W -f='setup.sh:   ${Package} ${Version}\n' libsimbody-dev libeigen3-dev liblua5.4-dev \
  libcli11-dev nlohmann-json3-dev liburdfdom-dev libtinyxml-dev cmake g++

jobs="$(nproc 2>/dev/null || echo 2)"
run cmake -S "$here/osclab" -B "$here/build" -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF -DCMAKE_INSTALL_PREFIX="$prefix"
run cmake --build "$here/build" -j "$jobs" --target osclab
as_root cmake --install "$here/build"
[ "$dry_run" = 1 ] || say "installed $prefix/bin/osclab: $("$prefix/bin/osclab" --version)"
)sh";

// run_autograder of the bundle. Gradescope COPIES it to /autograder/run_autograder and runs the
// copy, so it finds everything from the autograder root, never from its own folder.
// @LAB@ is replaced by the lab script's path under course/.
const char* kRunAutograder = R"sh(#!/usr/bin/env bash
# Gradescope runs a copy of this, /autograder/run_autograder, for every submission; the zip's files
# stay in /autograder/source, so every path here starts from the autograder root. It grades
# /autograder/submission (passed to osclab as it is) into /autograder/results/results.json and
# always leaves a results.json there: osclab's verdict when it exits 0 or 1, otherwise a
# results.json saying the GRADER failed, not the student (score 0, extra_data.status
# "grader_error", extra_data.grader_error the reason), so such submissions can be found and
# regraded: osclab's own when it wrote one that says so, else one written here saying what ended
# (an exit code, a signal). osclab's log is printed (stdout, which Gradescope shows to staff only:
# stdout_visibility "hidden") and never copied into results.json, whose output students read: the
# log lists hidden checks with their inputs and expected values.
# OSCLAB_AUTOGRADER_ROOT (default /autograder) and OSCLAB_BIN (default osclab) let you try it
# locally against a folder laid out the same way and a freshly built osclab.
set -u
root="${OSCLAB_AUTOGRADER_ROOT:-/autograder}"
osclab="${OSCLAB_BIN:-osclab}"
lab="$root/source/course/@LAB@"
submission="$root/submission"
results="$root/results/results.json"
log="$root/results/osclab.log"
mkdir -p "$root/results"
rm -f "$results" "$results".tmp.*
: >"$log"

# Text as the content of a JSON string: valid UTF-8, newlines as \n, no other control characters.
json_text() {
  { iconv -c -f UTF-8 -t UTF-8 2>/dev/null || LC_ALL=C tr -cd '\n\040-\176'; } |
    tr '\t\r' '  ' | tr -d '\000-\011\013-\037' | sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' | awk '{ printf "%s\\n", $0 }'
}

# Writes results.json (whole: a temporary file renamed) for a submission the grader could not
# judge: $1 what went wrong (one sentence of this script's own, never osclab's log), $2 osclab's
# exit code (-1: osclab did not end by itself).
grader_failed() {
  local what tmp="$results.tmp.$$"
  what="$(printf '%s' "$1" | json_text)"
  what="${what%\\n}"
  printf '{"score": 0, "execution_time": 0, "output": "Not graded: grader error. The autograder could not grade this submission because the grader failed, not because of your code; please tell your instructor, who can regrade it.\\nWhat failed: %s\\n", "output_format": "text", "test_output_format": "text", "visibility": "visible", "stdout_visibility": "hidden", "extra_data": {"grader": "osclab", "graded": false, "status": "grader_error", "grader_error": "%s", "osclab_exit_code": %s}, "tests": [], "leaderboard": []}\n' \
    "$what" "$what" "$2" >"$tmp" && mv -f "$tmp" "$results"
  echo "run_autograder: not graded, grader error: $1 (osclab's log says why)" >&2
}

pid=
stop() {  # Gradescope (or a person) stops the run: stop osclab, and still leave a results.json.
  if [ -n "$pid" ]; then  # ended before ours is written, so its results.json cannot replace ours
    kill -TERM "$pid" 2>/dev/null
    for _ in 1 2 3 4 5 6 7 8 9 10; do kill -0 "$pid" 2>/dev/null || break; sleep 1; done
    kill -KILL "$pid" 2>/dev/null; wait "$pid" 2>/dev/null
  fi
  grader_failed "the grading was stopped by SIG$1 before it finished." -1
  exit 0
}
trap 'stop TERM' TERM
trap 'stop INT' INT
trap 'stop HUP' HUP

if [ ! -f "$lab" ]; then
  grader_failed "the lab script $lab is missing: the zip from 'osclab gradescope' must be unpacked, unchanged, in $root/source." -1
  exit 0
fi
echo "run_autograder: grading $submission with $lab ($("$osclab" --version 2>&1 | head -n 1))"
"$osclab" grade "$lab" "$submission" --json "$results" --out "$root/results/out" >"$log" 2>&1 &
pid=$!
wait "$pid"
code=$?
pid=
cat "$log"
signal=""
((code > 128)) && signal=", killed by signal $((code - 128))"
if [ "$code" -eq 0 ] || [ "$code" -eq 1 ]; then
  [ -s "$results" ] || grader_failed "osclab ended (exit code $code) without writing results.json." "$code"
elif [ -s "$results" ] && grep -q '"status": "grader_error"' "$results"; then
  echo "run_autograder: not graded, grader error (osclab's exit code $code; its results.json says why)" >&2
else
  grader_failed "osclab could not grade this submission (exit code $code$signal)." "$code"
fi
exit 0
)sh";

// README.md of the bundle: what it is, and how to try it in Gradescope's own layout (the same
// recipe as docs/grading.md, which tests/app/test_gradescope.cpp runs from this very file).
std::string bundleReadme(const Lab& lab, const std::string& labInCourse, const std::string& solutionInCourse,
                         const std::vector<std::string>& course) {
  std::ostringstream os;
  os << "# Gradescope autograder: " << lab.title << "\n\n"
     << "Made by `osclab gradescope` for the lab `course/" << labInCourse << "` (id `" << lab.id << "`).\n"
     << "Upload this zip as the assignment's autograder (Configure Autograder > Zip file upload), base\n"
     << "image Ubuntu 22.04 or Ubuntu 24.04. Students submit their solution file (any name ending in\n"
     << ".lua, or a folder holding one).\n\n"
     << "## What is inside\n\n"
     << "- `setup.sh`: run once as root when Gradescope builds the image: installs the packages osclab\n"
     << "  needs, builds osclab from `osclab/` and installs it on the PATH.\n"
     << "- `run_autograder`: run for every submission (Gradescope runs a copy of it at\n"
     << "  `/autograder/run_autograder`): grades `/autograder/submission` into\n"
     << "  `/autograder/results/results.json`, which it always writes (a grader failure says so,\n"
     << "  with score 0 and status `grader_error`, never as the student's mistake).\n"
     << "- `course/`: what the lab needs, at the places the lab script expects them:\n";
  for (const std::string& c : course) os << "  - `course/" << c << "`\n";
  os << "- `osclab/`: osclab's sources, built by `setup.sh`.\n\n"
     << "## Try it locally, in Gradescope's layout\n\n"
     << "A folder stands for `/autograder`: the zip unpacked in its `source/`, a copy of\n"
     << "`run_autograder` at its top, the student's file in `submission/`; run from that folder, as\n"
     << "Gradescope does. `osclab` must be on the PATH (or name it with `OSCLAB_BIN=/path/to/osclab`).\n\n"
     << "```sh\n"
     << "zip=$PWD/autograder.zip                  # this zip\n"
     << "solution=$PWD/my_solution.lua            # a student's file\n"
     << "ag=/tmp/ag                               # stands for /autograder\n"
     << "rm -rf \"$ag\" && mkdir -p \"$ag/source\" \"$ag/submission\" \"$ag/results\"\n"
     << "(cd \"$ag/source\" && unzip -q \"$zip\")\n"
     << "cp \"$ag/source/run_autograder\" \"$ag/run_autograder\"\n"
     << "cp \"$solution\" \"$ag/submission/\"\n"
     << "(cd \"$ag\" && OSCLAB_AUTOGRADER_ROOT=\"$ag\" ./run_autograder) && cat \"$ag/results/results.json\"\n"
     << "```\n\n"
     << "With `solution=$PWD/course/" << solutionInCourse << "` (the reference solution) it gets full marks.\n";
  return os.str();
}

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

  // The course files the lab needs, relative to their common folder: the script, the files it
  // declares, and the helpers it loaded (never the folder's other labs).
  std::set<fs::path> course;
  const fs::path labPath = fs::absolute(lab.path()).lexically_normal();
  std::error_code ec;
  course.insert(labPath);
  for (const std::string& p : lab.loadedFiles)
    if (fs::is_regular_file(p, ec)) course.insert(fs::path(p).lexically_normal());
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
  std::vector<std::string> courseNames;
  for (const fs::path& p : course) courseNames.push_back(p.lexically_relative(root).generic_string());
  const std::string solutionInCourse =
      fs::absolute(lab.solution).lexically_normal().lexically_relative(root).generic_string();
  entries.insert(entries.begin(), ZipEntry{"README.md", bundleReadme(lab, labInCourse, solutionInCourse, courseNames), 0644});

  // This project's sources, so setup.sh can build osclab inside the image.
  const fs::path src(sourceDir);
  if (!fs::exists(src / "CMakeLists.txt") || !fs::exists(src / "engine"))
    throw std::runtime_error("cannot find osclab's sources at '" + sourceDir +
                             "' (set OSCLAB_SOURCE_DIR to the folder holding its CMakeLists.txt)");
  std::vector<ZipEntry> sources;
  for (const char* top : {"CMakeLists.txt", "setup.sh"})
    if (fs::exists(src / top)) sources.push_back({std::string("osclab/") + top, readFile(src / top), 0644});
  for (const char* dir : {"cmake", "engine", "plot", "report", "lua_bindings", "grader", "app", "sandbox"}) {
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
