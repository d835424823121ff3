#!/usr/bin/env bash
# Copies the screenshots the browser tests and the Lua plot tests made (build/screenshots/) into
# docs/images/, so the README, the handouts and docs/plots.md show what a test run drew, never one
# made by hand:
#   ctest --test-dir build -L browser && ctest --test-dir build -R plot && tools/update-docs-screenshots.sh
# or only some of them: tools/update-docs-screenshots.sh plot_3d_ur5e.png
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$here/build}"
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(report_03.png view_still.png view_ur5e_still.png view_panda_moving.png plot_3d_ur5e.png)
for name in "${names[@]}"; do
  [ -f "$build/screenshots/$name" ] || { echo "update-docs-screenshots.sh: $build/screenshots/$name missing: run ctest --test-dir build -L browser and -R plot first" >&2; exit 1; }
  cp "$build/screenshots/$name" "$here/docs/images/$name"
  echo "docs/images/$name"
done
