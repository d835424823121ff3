#!/usr/bin/env bash
# Builds osclab against Simbody 3.6.1 (Ubuntu 22.04's, Gradescope's default image) and runs the
# whole test suite there, beside the usual build against the system's Simbody 3.7.
#
#   tools/check-simbody-3.6.sh                 # Simbody in /opt/simbody-3.6.1, osclab in ./build-simbody36
#   PREFIX=... BUILD_DIR=... JOBS=... SIMBODY_BUILD_SCRIPT=... CC=... CXX=... tools/check-simbody-3.6.sh
#
# If PREFIX holds no Simbody yet, it is built there first with build-simbody.sh (Simbody 3.6.1's
# source and build script, kept outside this repository: SIMBODY_BUILD_SCRIPT, or
# ../shared/simbody/build-simbody.sh beside the checkout; ~10 min on 2 cores). CC and CXX choose
# the compilers of both builds (tools/check-ubuntu-22.04.sh sets GCC 11's). Prints how long each
# step took. Exits non-zero unless osclab is linked against 3.6 and every test passes.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
prefix="${PREFIX:-/opt/simbody-3.6.1}"
build_dir="${BUILD_DIR:-$here/build-simbody36}"
jobs="${JOBS:-$(nproc)}"
case "${1:-}" in
  "") ;;
  -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
  *) echo "check-simbody-3.6.sh: unknown argument '$1' (expected none or --help; settings are PREFIX=, BUILD_DIR=, JOBS=, CC=, CXX=)" >&2; exit 2 ;;
esac

config="$prefix/lib/cmake/simbody/SimbodyConfig.cmake"
if [ ! -f "$config" ]; then
  script="${SIMBODY_BUILD_SCRIPT:-}"
  if [ -z "$script" ]; then
    for candidate in "$here/../shared/simbody/build-simbody.sh" "$here/../../shared/simbody/build-simbody.sh"; do
      [ -f "$candidate" ] && { script="$candidate"; break; }
    done
  fi
  if [ -z "$script" ] || [ ! -f "$script" ]; then
    echo "check-simbody-3.6.sh: no Simbody in $prefix (expected $config) and no build-simbody.sh to build it;" >&2
    echo "  set SIMBODY_BUILD_SCRIPT to Simbody 3.6.1's build script, or PREFIX to where 3.6.1 is installed" >&2
    exit 1
  fi
  echo "check-simbody-3.6.sh: building Simbody 3.6.1 into $prefix with $script${CXX:+ (CXX=$CXX)}"
  start=$(date +%s)
  "$script" "$prefix"  # CMake takes CC and CXX from the environment
  echo "check-simbody-3.6.sh: Simbody built in $(( $(date +%s) - start )) s"
fi

version_file="$prefix/lib/cmake/simbody/SimbodyConfigVersion.cmake"
found="$(sed -n 's/^set(PACKAGE_VERSION "\([^"]*\)").*/\1/p' "$version_file" 2>/dev/null | head -1)"
case "$found" in
  3.6*) echo "check-simbody-3.6.sh: Simbody $found in $prefix" ;;
  *) echo "check-simbody-3.6.sh: $version_file says Simbody '${found:-?}', expected 3.6.x" >&2; exit 1 ;;
esac

# The test binaries run at build time too (Catch2's test discovery), so the library path is
# needed for the build as well as for ctest.
export LD_LIBRARY_PATH="$prefix/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
compiler=()
[ -z "${CXX:-}" ] || compiler=(-DCMAKE_CXX_COMPILER="$CXX")
start=$(date +%s)
cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSimbody_DIR="$prefix/lib/cmake/simbody" "${compiler[@]}"
cmake --build "$build_dir" -j "$jobs"
echo "check-simbody-3.6.sh: osclab built in $(( $(date +%s) - start )) s with $(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build_dir/CMakeCache.txt")"

# Simbody's library names carry the minor version (libSimTKsimbody.so.3.6), so this shows
# which one the program really loads (osclab-core: the small osclab front end links no Simbody).
linked="$(ldd "$build_dir/app/osclab-core" | awk '/libSimTKsimbody/ { print $1 " => " $3 }')"
echo "check-simbody-3.6.sh: osclab-core loads $linked"
case "$linked" in
  *"$prefix"*) ;;
  *) echo "check-simbody-3.6.sh: osclab-core does not load Simbody from $prefix" >&2; exit 1 ;;
esac

start=$(date +%s)
ctest --test-dir "$build_dir" -j "$jobs" --output-on-failure
echo "check-simbody-3.6.sh: the suite ran in $(( $(date +%s) - start )) s"
echo "check-simbody-3.6.sh: the whole suite passed against Simbody $found ($(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo 'no git'))"
