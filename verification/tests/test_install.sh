#!/usr/bin/env bash
# ctest install_tree (label install): the installed fvpm-lab works on its own (issue 18 items 1, 2).
#   test_install.sh BUILD_DIR SOURCE_DIR CMAKE CPACK WITH_PYTHON(1|0: the Python module is built)
# 1. `cmake --install BUILD_DIR --prefix` a temporary folder, then move that prefix elsewhere
#    (relocation: nothing may depend on the install path);
# 2. from another working directory, with $FVPM_DATA_DIR, $FVPM_SOURCE_DIR and $PYTHONPATH unset and,
#    where a private mount namespace is available (unshare -m: root, or -rm: user namespaces), the
#    source and build trees hidden under empty tmpfs mounts (as if the build tree were deleted and the
#    source tree moved): `fvpm cases --files`, a short run of a shipped case that reads the reference
#    tables, `fvpm study --dry-run` of every shipped study, a reduced study run for real, `import fvpm`
#    with /usr/bin/python3, and the executable copied away from its data folder must fail naming the
#    folders it tried;
# 3. `strings` of the installed executable and Python module name neither the source nor the build tree;
# 4. `cpack -G DEB` into a temporary folder: the .deb's name, fields (Depends) and contents, and its
#    extracted tree runs like an install.
# Any failed check prints FAIL: and exits 1.
set -euo pipefail

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# --- Part 2, run as `test_install.sh --installed PREFIX WORKDIR CASE_COUNT WITH_PYTHON` (possibly in
# the namespace).
if [[ "${1:-}" == "--installed" ]]; then
  prefix=$2 work=$3 case_count=$4 with_python=$5
  unset FVPM_DATA_DIR FVPM_SOURCE_DIR FVPM_BINARY PYTHONPATH
  export OMP_NUM_THREADS=1
  fvpm=$prefix/bin/fvpm
  data=$prefix/share/fvpm-lab
  cd "$work"

  # The shipped case files: the folder, then every file of it.
  "$fvpm" cases --files >cases.txt || fail "fvpm cases --files exited with $?"
  [[ "$(head -n1 cases.txt)" == "$data/cases" ]] || fail "fvpm cases --files: first line '$(head -n1 cases.txt)', expected '$data/cases'"
  listed=$(($(wc -l <cases.txt) - 1))
  ((listed == case_count)) || fail "fvpm cases --files lists $listed case files, the source tree has $case_count"
  grep -qx "$data/cases/lid_driven_cavity.toml" cases.txt || fail "fvpm cases --files does not list lid_driven_cavity.toml"
  echo "ok: fvpm cases --files lists $listed case files in $data/cases"

  # A short run of a shipped case; the cavity reads the Ghia tables (reference/) at its first output.
  run_args=(run "$data/cases/lid_driven_cavity.toml" --set discretisation.nx=16 --set time.end=0.01 --quiet)
  "$fvpm" "${run_args[@]}" --out cavity.h5 >run.log 2>&1 || fail "installed fvpm run exited with $?: $(cat run.log)"
  /usr/bin/python3 - cavity.h5 <<'EOF' || fail "the run file of the installed fvpm is not a completed run with profiles"
import sys
import h5py
with h5py.File(sys.argv[1], "r") as f:
    assert f.attrs["status"] == "completed", f.attrs["status"]
    assert "profiles/000000/u_vertical/value" in f, "no centre-line profile at the first output"
EOF
  echo "ok: installed fvpm runs cases/lid_driven_cavity.toml (status completed, profiles written)"

  # The same executable away from any share/fvpm-lab: no compiled-in fallback, the search is named.
  mkdir lone
  cp "$fvpm" lone/fvpm
  if lone/fvpm "${run_args[@]}" --out lone.h5 >lone.log 2>&1; then fail "fvpm without a data folder succeeded"; fi
  grep -q "share/fvpm-lab" lone.log || fail "fvpm without a data folder does not name share/fvpm-lab: $(cat lone.log)"
  echo "ok: fvpm copied away from its data folder fails naming it"

  # Every shipped study resolves its case, tolerance and reference paths inside the data folder.
  studies=0
  for study in "$data"/verification/studies/*.toml; do
    "$fvpm" study "$study" --dry-run >study.log 2>&1 || fail "fvpm study $study --dry-run exited with $?: $(cat study.log)"
    studies=$((studies + 1))
  done
  ((studies >= 10)) || fail "only $studies shipped studies in $data/verification/studies"
  echo "ok: fvpm study --dry-run passes for the $studies shipped studies"

  # A reduced study run for real (2 Taylor-Green runs, ~5 s): tolerances.toml and the installed
  # study_figures.py; exit 0 = every check passed.
  "$fvpm" study "$data/verification/studies/taylor_green_methods_reduced.toml" --out study --jobs 1 >study.log 2>&1 ||
    fail "fvpm study taylor_green_methods_reduced exited with $?: $(tail -5 study.log)"
  grep -q "$data/study_figures.py" study.log || fail "the study did not run the installed study_figures.py"
  [[ -s study/report.md && -s study/metrics.json ]] || fail "the study wrote no report.md / metrics.json"
  figures=(study/figures/*.png)
  [[ -s "${figures[0]}" ]] || fail "the study made no figure: $(cat study/figures.log)"
  echo "ok: the shipped study taylor_green_methods_reduced runs from the install ($(tail -n1 study.log))"

  # The Python module where the installed tree puts it, with Debian's interpreter.
  ((with_python)) || exit 0
  module_dirs=("$prefix"/lib/python3*/dist-packages)
  [[ -d "${module_dirs[0]}" ]] || fail "no lib/python3*/dist-packages in $prefix"
  PYTHONPATH=${module_dirs[0]} /usr/bin/python3 - "$prefix" "$data/cases/lid_driven_cavity.toml" <<'EOF' ||
import sys
import fvpm
prefix, case = sys.argv[1], sys.argv[2]
assert fvpm.__file__.startswith(prefix + "/"), fvpm.__file__
sim = fvpm.Simulation(case, ["discretisation.nx=16", "time.end=0.01"])
result = sim.run()
assert result["ok"], result
print("ok: import fvpm from", fvpm.__file__, "runs the cavity to t =", result["time"])
EOF
    fail "import fvpm from ${module_dirs[0]}"
  exit 0
fi

# --- Parts 1, 3, 4.
(($# == 5)) || fail "usage: test_install.sh BUILD_DIR SOURCE_DIR CMAKE CPACK WITH_PYTHON"
build=$(realpath "$1") source=$(realpath "$2") cmake=$3 cpack=$4 with_python=$5
unset FVPM_DATA_DIR FVPM_SOURCE_DIR FVPM_BINARY PYTHONPATH  # ctest's paths into the build and source trees
tmp=$(mktemp -d "${TMPDIR:-/tmp}/fvpm_install_test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
case "$tmp/" in
  "$source"/* | "$build"/*) fail "the temporary folder $tmp is inside the source or build tree (set TMPDIR)" ;;
esac

"$cmake" --install "$build" --prefix "$tmp/stage" >"$tmp/install.log" || fail "cmake --install: $(tail -5 "$tmp/install.log")"
mkdir -p "$tmp/moved/elsewhere"
mv "$tmp/stage" "$tmp/moved/elsewhere/prefix"
prefix=$tmp/moved/elsewhere/prefix
[[ -x "$prefix/bin/fvpm" ]] || fail "no bin/fvpm in the install"
echo "ok: installed into a temporary prefix, moved to $prefix"

case_count=$(find "$source/cases" -maxdepth 1 -name '*.toml' | wc -l)
mkdir "$tmp/work"
cp "$0" "$tmp/test_install.sh"  # part 2 runs a copy: the source tree may be hidden
hide="mount -t tmpfs tmpfs '$build' && mount -t tmpfs tmpfs '$source' && test ! -e '$source/CMakeLists.txt'"
part2=(bash "$tmp/test_install.sh" --installed "$prefix" "$tmp/work" "$case_count" "$with_python")
if unshare -m true 2>/dev/null; then ns=(unshare -m --propagation private)
elif unshare -rm true 2>/dev/null; then ns=(unshare -rm --propagation private)
else ns=()
fi
if ((${#ns[@]})) && "${ns[@]}" sh -c "$hide" 2>/dev/null; then
  echo "ok: source and build trees hidden (${ns[*]}, tmpfs over $source and $build)"
  "${ns[@]}" sh -c "$hide && exec \"\$@\"" sh "${part2[@]}" || exit 1
else
  echo "note: no private mount namespace here; the source and build trees stay visible (the data folder is still checked to be the moved prefix's)"
  "${part2[@]}" || exit 1
fi

# Part 3: no compiled-in source or build path (strings of every installed binary).
binaries=("$prefix/bin/fvpm")
while IFS= read -r -d '' so; do binaries+=("$so"); done < <(find "$prefix/lib" -name '*.so' -print0)
((${#binaries[@]} >= 1 + with_python)) || fail "no Python extension (*.so) in $prefix/lib"
for b in "${binaries[@]}"; do
  if strings -a "$b" | grep -F -e "$source" -e "$build"; then fail "$b contains the source or build path"; fi
done
echo "ok: strings of ${binaries[*]#"$prefix"/} name neither $source nor $build"

# Part 4: the Debian package.
(cd "$build" && "$cpack" -G DEB -B "$tmp/deb" >"$tmp/cpack.log" 2>&1) || fail "cpack -G DEB: $(tail -5 "$tmp/cpack.log")"
debs=("$tmp"/deb/fvpm-lab_*_amd64.deb)
((${#debs[@]} == 1)) && [[ -f "${debs[0]}" ]] || fail "cpack made no single fvpm-lab_<version>_amd64.deb: $(ls "$tmp/deb")"
deb=${debs[0]}
version=$(dpkg-deb -f "$deb" Version)
[[ "$(basename "$deb")" == "fvpm-lab_${version}_amd64.deb" ]] || fail "package file name $(basename "$deb")"
[[ "$(dpkg-deb -f "$deb" Package)" == fvpm-lab && "$(dpkg-deb -f "$deb" Architecture)" == amd64 ]] ||
  fail "Package/Architecture: $(dpkg-deb -f "$deb" Package Architecture)"
depends=$(dpkg-deb -f "$deb" Depends)
required=(python3 python3-numpy python3-h5py)
# dpkg-shlibdeps adds the shared libraries: HDF5, OpenMP, the C library.
if command -v dpkg-shlibdeps >/dev/null && command -v file >/dev/null; then
  required+=(libc6 libgomp1 "libhdf5-[0-9a-z-]*")
else
  echo "note: no dpkg-shlibdeps or file here: the package lists no shared libraries"
fi
for p in "${required[@]}"; do
  grep -Eq "(^|, )$p( \(|,|$)" <<<"$depends" || fail "Depends lacks $p: $depends"
done
echo "ok: $(basename "$deb"), Depends: $depends"
dpkg-deb -c "$deb" | awk '{print $6}' >"$tmp/contents.txt"
for f in ./usr/bin/fvpm ./usr/share/fvpm-lab/cases/taylor_green.toml ./usr/share/fvpm-lab/tolerances.toml \
  ./usr/share/fvpm-lab/reference/ghia1982_u_vertical_centreline_x0.5.csv \
  ./usr/share/fvpm-lab/verification/studies/taylor_green_methods_reduced.toml \
  ./usr/share/fvpm-lab/scripts/plot_dam_break.py; do
  grep -qx "$f" "$tmp/contents.txt" || fail "the package lacks $f"
done
# The module: the extension fvpm.cpython-*.so or the package fvpm/ with _core.cpython-*.so.
if ((with_python)); then
  grep -Eq '^\./usr/lib/python3/dist-packages/fvpm(/_core)?\.cpython-[^/]*\.so$' "$tmp/contents.txt" ||
    fail "the package has no Python module in /usr/lib/python3/dist-packages"
fi
((case_count == $(grep -c '^\./usr/share/fvpm-lab/cases/.*\.toml$' "$tmp/contents.txt"))) ||
  fail "the package does not ship the $case_count case files"
dpkg-deb -x "$deb" "$tmp/debroot"
first=$("$tmp/debroot/usr/bin/fvpm" cases --files | head -n1)
[[ "$first" == "$tmp/debroot/usr/share/fvpm-lab/cases" ]] || fail "the packaged fvpm finds '$first'"
if ((with_python)); then
  (cd "$tmp/work" && PYTHONPATH="$tmp/debroot/usr/lib/python3/dist-packages" \
    /usr/bin/python3 -c "import fvpm, sys; sys.exit(not fvpm.__file__.startswith('$tmp/debroot/'))") ||
    fail "import fvpm from the extracted package"
fi
echo "ok: the package holds usr/bin/fvpm, the module, share/fvpm-lab; extracted, it finds its data folder"
echo "install_tree: all checks passed"
