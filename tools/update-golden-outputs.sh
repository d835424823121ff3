#!/usr/bin/env bash
# Regenerates the grader's golden outputs from the code as it is in this checkout:
#   tests/app/golden/    results.json, JUnit, gradebooks, text reports and practice runs of a fixed
#                        set of submissions (the cases of tests/app/golden_outputs.cmake)
#   tests/labs/scores.tsv  every lab's reference, starter and wrong solutions: score, status and
#                        each check's points (the rows the labs' grading tests leave behind)
#
#   tools/update-golden-outputs.sh            # with ./build (configured, osclab built)
#   BUILD_DIR=... JOBS=... tools/update-golden-outputs.sh
#
# These fixtures are what the grader said before issue 23's restructuring (main at 44b08b7). Run
# this only when an output is MEANT to change (a new check, a reworded message, a new lab or wrong
# solution), review `git diff tests/app/golden tests/labs/scores.tsv`, and say in the commit which
# output changed and why. A refactoring never needs it.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${BUILD_DIR:-$here/build}"
jobs="${JOBS:-2}"

cmake --build "$build_dir" --target osclab osclab_core -j "$jobs"
osclab="$build_dir/app/osclab"

echo "== tests/app/golden: the fixed set of submissions"
cmake -DOSCLAB="$osclab" -DSOURCE="$here" -DWORK="$build_dir/tests/app/golden_work" -DUPDATE=ON \
      -P "$here/tests/app/golden_outputs.cmake"

echo "== tests/labs/scores.tsv: every lab's reference, starter and wrong solutions"
work="$build_dir/tests/labs/work"
rm -f "$work"/*/score_row.tsv
# The tests fail where a score changed (their headers' expect-score too): their rows are written
# before they compare, so the table is rebuilt either way; the verdicts are shown, not fatal.
ctest --test-dir "$build_dir" -L labs -R '^lab\.[^.]+\.(reference|starter|wrong\..+)$' -j "$jobs" || true
expected=$(ctest --test-dir "$build_dir" -N -L labs -R '^lab\.[^.]+\.(reference|starter|wrong\..+)$' | grep -c 'Test *#')
table="$here/tests/labs/scores.tsv"
{
  printf '# lab\tsubmission\tscore\tmax_score\tstatus\teach check'"'"'s points, in the lab'"'"'s order (tests/labs/lab_test.cmake)\n'
  cat "$work"/*/score_row.tsv | LC_ALL=C sort
} > "$table"
rows=$(($(wc -l < "$table") - 1))
echo "scores.tsv: $rows rows for $expected grading tests"
if [ "$rows" -ne "$expected" ]; then
  echo "update-golden-outputs.sh: some grading tests left no row (see ctest's output above)" >&2
  exit 1
fi
