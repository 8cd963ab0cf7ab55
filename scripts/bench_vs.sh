#!/usr/bin/env bash
# Speed of this tree against another revision, measured in one sitting on one machine.
#
#   scripts/bench_vs.sh [--rev REV] [--mode bench|runs|both] [--repeat N] [--threads T]
#
# Builds REV (default 80f1ba2, the reference of the speed issue) in a git worktree under
# ${FVPM_BENCH_DIR:-/tmp/fvpm-bench}/REV (Release, target fvpm only; reused when present) and
# this tree's fvpm in build/ (configured if needed), then alternates the two builds N times
# (default 3) and prints the best of each and the ratio:
#   bench: `fvpm bench --sizes 100,200 --steps 10 --correction oger` (particle-steps per second);
#   runs:  end-to-end wall time, outputs included, of the Lobovsky dam break at H/dx = 30 and the
#          complex cavity at 50^2, both with oger (each revision runs its own case files).
# Threads: T OpenMP threads per run (default 2). Needs an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
REV=80f1ba2 MODE=both REPEAT=3 THREADS=2
while [[ $# -gt 0 ]]; do
  case "$1" in
    --rev) REV=$2; shift 2 ;;
    --mode) MODE=$2; shift 2 ;;
    --repeat) REPEAT=$2; shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "bench_vs.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$MODE" in bench|runs|both) ;; *) echo "bench_vs.sh: --mode must be bench, runs or both" >&2; exit 2 ;; esac

BASE=${FVPM_BENCH_DIR:-/tmp/fvpm-bench}/$REV
if [[ ! -x $BASE/build/fvpm ]]; then
  mkdir -p "$(dirname "$BASE")"
  [[ -d $BASE ]] || git worktree add --detach "$BASE" "$REV" >/dev/null
  cmake -S "$BASE" -B "$BASE/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$BASE/build" -j"$(nproc)" --target fvpm >/dev/null
fi
[[ -f build/CMakeCache.txt ]] || cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target fvpm >/dev/null
A=$BASE/build/fvpm B=$ROOT/build/fvpm
export OMP_NUM_THREADS=$THREADS
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
echo "A = $REV ($A)"
echo "B = $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- solver methods app cases verification || echo '+changes') ($B)"
echo "threads $THREADS, best of $REPEAT, alternating A B"

best_max() { sort -g | tail -1; }
best_min() { sort -g | head -1; }

if [[ $MODE != runs ]]; then
  for r in $(seq "$REPEAT"); do
    for side in A B; do
      bin=${!side}
      "$bin" bench --sizes 100,200 --steps 10 --correction oger |
        awk -v s=$side '$1 ~ /^[0-9]+$/ { print s, $1, $4 }' >>"$WORK/bench"
    done
  done
  echo
  echo "fvpm bench, oger: particle-steps per second (best)"
  printf '%6s %12s %12s %8s\n' size A B B/A
  for n in 100 200; do
    a=$(awk -v n=$n '$1 == "A" && $2 == n { print $3 }' "$WORK/bench" | best_max)
    b=$(awk -v n=$n '$1 == "B" && $2 == n { print $3 }' "$WORK/bench" | best_max)
    printf '%6s %12.4g %12.4g %8.2f\n' "$n" "$a" "$b" "$(awk -v a="$a" -v b="$b" 'BEGIN { print b / a }')"
  done
fi

run_case() {  # side name case-file set...
  local side=$1 name=$2 file=$3
  shift 3
  local bin=${!side} root=$ROOT
  [[ $side == A ]] && root=$BASE
  local t0 t1
  t0=$(date +%s.%N)
  "$bin" run "$root/cases/$file" --quiet --out "$WORK/$side-$name.h5" "$@" >/dev/null
  t1=$(date +%s.%N)
  echo "$side $name $(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" >>"$WORK/runs"
}

if [[ $MODE != bench ]]; then
  for r in $(seq "$REPEAT"); do
    for side in A B; do
      run_case $side lobovsky_30 dam_break.toml --set correction.type=oger
      run_case $side complex_cavity_50 lid_driven_cavity_complex.toml --set discretisation.nx=50 --set correction.type=oger
    done
  done
  echo
  echo "end-to-end wall time of real runs, oger, outputs included: seconds (best)"
  printf '%-18s %10s %10s %8s\n' run A B A/B
  for name in lobovsky_30 complex_cavity_50; do
    a=$(awk -v n=$name '$1 == "A" && $2 == n { print $3 }' "$WORK/runs" | best_min)
    b=$(awk -v n=$name '$1 == "B" && $2 == n { print $3 }' "$WORK/runs" | best_min)
    printf '%-18s %10.1f %10.1f %8.2f\n' "$name" "$a" "$b" "$(awk -v a="$a" -v b="$b" 'BEGIN { print a / b }')"
  done
fi
