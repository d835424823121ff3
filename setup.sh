#!/usr/bin/env bash
# Set-up for osclab on Debian 12: installs the Debian packages it needs (only those missing),
# then configures, builds and installs `osclab` on the PATH (/usr/local/bin by default).
#
#   ./setup.sh                 # packages, build, install; sudo only for what needs root, when not root
#   ./setup.sh --no-install    # build in ./build only; run ./build/app/osclab
#   BUILD_DIR=... PREFIX=... JOBS=... ./setup.sh
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
build_dir="${BUILD_DIR:-$here/build}"
prefix="${PREFIX:-/usr/local}"
jobs="${JOBS:-$(nproc)}"
do_install=1
for arg in "$@"; do
  case "$arg" in
    --no-install) do_install=0 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$arg' (expected --no-install or --help)" >&2; exit 2 ;;
  esac
done

# Build and test dependencies, all from Debian 12's archive. Test-only: chromium (the report's
# browser tests open report.html in headless Chromium), libpng-dev (they decode the screenshots),
# libxml2-utils (xmllint: every JUnit file the tests write is parsed by a strict XML parser),
# xvfb, xauth and imagemagick (the --view test runs Simbody's visualizer on a virtual display
# and captures it with `import`), python3 (its XML parser, a strict one, reads what to_urdf writes).
packages=(
  build-essential cmake pkg-config ccache
  libsimbody-dev libeigen3-dev liblua5.4-dev lua5.4
  catch2 libcli11-dev nlohmann-json3-dev liburdfdom-dev libtinyxml-dev libreadline-dev
  gnuplot-nox zip unzip libxml2-utils
  chromium libpng-dev xvfb xauth imagemagick python3
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup.sh: installing ${missing[*]}"
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup.sh: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
    sudo_cmd=(sudo)
  fi
  # env passes DEBIAN_FRONTEND through sudo, which would drop it.
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
fi

cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_INSTALL_PREFIX="$prefix"
cmake --build "$build_dir" -j "$jobs"

if ((do_install)); then
  if [ -w "$prefix" ] || [ "$(id -u)" -eq 0 ]; then
    cmake --install "$build_dir"
  elif command -v sudo >/dev/null; then
    sudo cmake --install "$build_dir"
  else
    echo "setup.sh: cannot write to $prefix (not root, no sudo): run as root, choose PREFIX=\$HOME/.local, or --no-install" >&2
    exit 1
  fi
  echo "setup.sh: installed osclab to $prefix/bin"
fi
