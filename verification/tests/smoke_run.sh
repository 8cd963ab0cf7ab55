#!/usr/bin/env bash
# smoke_<case> (ctest label smoke): one very short, coarse run of a shipped case file. Passes if
# `fvpm run` exits 0 and its file reads back with the HDF5 tools as a completed run: status
# "completed", the expected number of snapshots, each position dataset (particles, 2) with
# finite values. Usage: smoke_run.sh CASE.toml OUT.h5 SNAPSHOTS [--set key=value ...]
# (FVPM_BINARY: the executable, from ctest's environment).
set -euo pipefail
case_file=$1 out=$2 snapshots=$3
shift 3
rm -f "$out"
mkdir -p "$(dirname "$out")"
fail() { echo "smoke: $case_file: $*" >&2; exit 1; }

"$FVPM_BINARY" run "$case_file" --out "$out" --quiet "$@" || fail "fvpm run exited with status $?"
[[ -f $out ]] || fail "no output file $out"
# (outputs captured first: grep -q closing a pipe early would fail the writer under pipefail)
status=$(h5dump -a /status "$out")
[[ $status == *'"completed"'* ]] || fail "status is not \"completed\""
particles=$(h5dump -a /particles "$out" | sed -n 's/^ *(0): *\([0-9.e+]*\).*/\1/p')
[[ $particles =~ ^[0-9]+$ && $particles -gt 0 ]] || fail "bad particles attribute '$particles'"
groups=$(h5ls "$out/snapshots" | wc -l)
[[ $groups -eq $snapshots ]] || fail "$groups snapshots, expected $snapshots"
for ((k = 0; k < snapshots; ++k)); do
  ds=$(printf '/snapshots/%06d/position' "$k")
  shape=$(h5ls "$out$ds")
  [[ $shape == *"{$particles, 2}"* ]] || fail "$ds is not ($particles, 2): $shape"
  data=$(h5dump -y -d "$ds" "$out" | sed -n '/DATA {/,$p')
  [[ -n $data && ! ${data,,} =~ nan|inf ]] || fail "$ds holds non-finite values"
done
rm -f "$out"
echo "smoke: $case_file: $particles particles, $snapshots snapshots, completed"
