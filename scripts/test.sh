#!/usr/bin/env bash
# The test command: builds the solver, runs the C++ tests (CTest) and the Python tests
# (figure scripts, pipeline, lint), then repeats each runner's summary at the end.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT

echo "== build"
if ! { cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j2; }; then
  echo "== summary: build FAILED (tests not run)"
  exit 1
fi

echo "== ctest"
# -LE emulated: the suite under emulated CPUs (tests/cpp/CMakeLists.txt) takes 15 min
ctest --test-dir build --output-on-failure -j2 -LE emulated 2>&1 | tee "$logs/ctest"
ctest_rc=${PIPESTATUS[0]}

echo "== pytest"
# Debian's interpreter: the one with h5py, pandas, matplotlib and snakemake.
/usr/bin/python3 -m pytest -q tests/python 2>&1 | tee "$logs/pytest"
pytest_rc=${PIPESTATUS[0]}

echo "== summary"
echo "ctest:  $(grep -E 'tests passed|No tests were found' "$logs/ctest" | tail -1) (exit $ctest_rc)"
echo "pytest: $(grep -E '(passed|failed|error|skipped|no tests ran)' "$logs/pytest" | tail -1) (exit $pytest_rc)"
# CTest exits 0 when it finds no tests; treat that as a failure, as pytest does (exit 5).
if grep -q 'No tests were found' "$logs/ctest"; then
  ctest_rc=1
fi
(( ctest_rc == 0 && pytest_rc == 0 ))
