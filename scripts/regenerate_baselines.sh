#!/usr/bin/env bash
# Regenerate the regression tier's baselines (verification/baselines/*.csv) after an intended
# change of the numerics: builds the test, runs it in writing mode, then once more to check, and
# shows what changed. Commit the files with a message saying why the numbers moved.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)" --target test_regression
export OMP_NUM_THREADS=1  # the results do not depend on it; one thread keeps the machine free
# The paths the tests take from ctest (verification/tests/test_paths.hpp, solver/data_dir.hpp).
export FVPM_SOURCE_DIR="$PWD" FVPM_DATA_DIR="$PWD/build/share/fvpm-lab" FVPM_BINARY="$PWD/build/fvpm"
FVPM_REGENERATE_BASELINES=1 build/verification/tests/test_regression
build/verification/tests/test_regression
git --no-pager diff --stat -- verification/baselines || true
