#!/usr/bin/env bash
# Ubuntu 22.04 (Gradescope's default image) as close as Debian 12 allows: Simbody 3.6.1 and osclab
# both built with GCC 11 (Ubuntu 22.04's g++ is 11.x; Debian 12 packages it as g++-11), then the
# whole suite, through tools/check-simbody-3.6.sh. The other libraries stay Debian 12's: the
# versions Ubuntu 22.04 has instead, and which of them the code needs, are in docs/grading.md
# ("Ubuntu 22.04"). The script prints the versions it built and tested with.
#
#   nice -n 19 tools/check-ubuntu-22.04.sh     # Simbody in /opt/simbody-3.6.1-gcc11, osclab in ./build-ubuntu2204
#   PREFIX=... BUILD_DIR=... JOBS=... SIMBODY_BUILD_SCRIPT=... tools/check-ubuntu-22.04.sh
#
# On a shared machine run it under `nice -n 19`: the two builds take ~20 min of 2 idle cores.
# Exits non-zero when g++-11 is missing (`apt-get install g++-11`), when a build fails, or unless
# every test passes.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case "${1:-}" in
  "") ;;
  -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
  *) echo "check-ubuntu-22.04.sh: unknown argument '$1' (expected none or --help; settings are PREFIX=, BUILD_DIR=, JOBS=)" >&2; exit 2 ;;
esac
for tool in gcc-11 g++-11; do
  command -v "$tool" >/dev/null || {
    echo "check-ubuntu-22.04.sh: no $tool: install GCC 11 with 'apt-get install g++-11' (Debian 12 has it)" >&2
    exit 1
  }
done

# A Simbody of its own: the one tools/check-simbody-3.6.sh builds by default is GCC 12's.
export CC=gcc-11 CXX=g++-11
export PREFIX="${PREFIX:-/opt/simbody-3.6.1-gcc11}"
export BUILD_DIR="${BUILD_DIR:-$here/build-ubuntu2204}"

echo "check-ubuntu-22.04.sh: $(g++-11 --version | head -1); Debian 12's libraries:"
dpkg-query -W -f='check-ubuntu-22.04.sh:   ${Package} ${Version}\n' cmake libeigen3-dev liblua5.4-dev libcli11-dev \
  nlohmann-json3-dev liburdfdom-dev liburdfdom-headers-dev libtinyxml-dev catch2 2>/dev/null || true
start=$(date +%s)
"$here/tools/check-simbody-3.6.sh"
echo "check-ubuntu-22.04.sh: Simbody 3.6.1 and osclab built with GCC 11 and every test passed ($(( $(date +%s) - start )) s in all)"
