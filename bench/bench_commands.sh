#!/usr/bin/env bash
# bench_commands.sh: what the osclab command costs end to end (docs/performance.md, issue 7).
#   - grading one submission of lab 03 (the reference solution), best of 3; and the same on one
#     core (`taskset -c 0`: the grader then uses one lane, as with --jobs 1), best of 3;
#   - a class of 4 copies of it in a folder (one subfolder per student) with --jobs 1 and 2;
#   - `osclab --version` start-up, median of 20 runs: the command users run (the front end, which
#     answers alone), and beside it `osclab-core --version`, the full program's start-up (Simbody,
#     LAPACK, Lua loaded), which every other command pays once.
# Times are wall (real) and CPU (user + sys of the command and its children), from bash's `time`.
# Usage: bench/bench_commands.sh [BUILD_DIR]   (absolute, or relative to the repository root; default build).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
osclab=$build/app/osclab
core=$build/app/osclab-core
lab=labs/03_jacobian_transpose.lua
sol=solutions/03_jacobian_transpose.lua
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
TIMEFORMAT='%R %U %S'

# timeit CMD...: prints "wall cpu" in seconds for one run (command output discarded).
timeit() {
  local t
  t=$( { time "$@" >/dev/null 2>&1; } 2>&1 ) || { echo "bench_commands: failed: $*" >&2; exit 1; }
  awk '{ printf "%.4f %.4f\n", $1, $2 + $3 }' <<<"$t"
}
# best N CMD...: the run with the least wall time of N.
best() {
  local n=$1; shift
  for _ in $(seq "$n"); do timeit "$@"; done | sort -n | head -1
}
row() { awk -v what="$1" '{ printf "%-46s %10.3f %10.3f\n", what, $1, $2 }' <<<"$3"; }

echo "bench_commands: $("$osclab" --version), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
printf "%-46s %10s %10s\n" "command" "wall s" "CPU s"
row "grade lab 03, one submission (best of 3)" - "$(best 3 "$osclab" grade "$lab" "$sol" --out "$tmp/out1" --no-progress)"
row "grade lab 03, 1 submission, 1 core (best of 3)" - \
  "$(best 3 taskset -c 0 "$osclab" grade "$lab" "$sol" --out "$tmp/out1" --no-progress)"
for s in alice bob carol dave; do mkdir -p "$tmp/class/$s"; cp "$sol" "$tmp/class/$s/"; done
for j in 1 2; do
  row "grade lab 03, class of 4, --jobs $j (best of 2)" - \
    "$(best 2 "$osclab" grade "$lab" "$tmp/class" --gradebook "$tmp/grades$j.csv" --jobs $j --out "$tmp/out$j" --no-progress)"
done
# median20 WHAT CMD...: the run with the median wall time of 20, in s and in ms.
median20() {
  local what=$1; shift
  for _ in $(seq 20); do timeit "$@"; done | sort -n | awk -v what="$what" '{ w[NR] = $1; c[NR] = $2 }
    END { m = int((NR + 1) / 2);
      printf "%-46s %10.4f %10.4f\n", what " (median of 20, ms below)", w[m], c[m];
      printf "%-46s %10.1f %10.1f\n", "  in ms", 1000 * w[m], 1000 * c[m] }'
}
median20 "osclab --version" "$osclab" --version
median20 "osclab-core --version" "$core" --version
grep -c . "$tmp/grades1.csv" >/dev/null && echo "gradebook rows (header + students): $(wc -l <"$tmp/grades1.csv")"
