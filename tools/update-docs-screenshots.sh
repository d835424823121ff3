#!/usr/bin/env bash
# Copies the screenshots the browser tests made (build/screenshots/) into docs/images/, so the
# README and the handouts show the report as the test run drew it, never one made by hand:
#   ctest --test-dir build -L browser && tools/update-docs-screenshots.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$here/build}"
for name in report_03.png view_still.png; do
  [ -f "$build/screenshots/$name" ] || { echo "update-docs-screenshots.sh: $build/screenshots/$name missing: run ctest --test-dir build -L browser first" >&2; exit 1; }
  cp "$build/screenshots/$name" "$here/docs/images/$name"
  echo "docs/images/$name"
done
