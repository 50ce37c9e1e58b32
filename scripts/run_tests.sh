#!/usr/bin/env bash
# Runs every suite (C++, Python, Blender); fails if any fails or collects no test.
set -uo pipefail
BUILD_DIR=${1:-build}
# The interpreter and Blender the Makefile names (make test passes them).
PYTHON=${PYTHON:-/usr/bin/python3}
BLENDER=${BLENDER:-blender}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"

failed=()
run_suite() {
  local name=$1
  shift
  echo "=== suite: $name ==="
  if "$@"; then
    echo "=== suite $name: passed ==="
  else
    echo "=== suite $name: FAILED ==="
    failed+=("$name")
  fi
}

run_suite cpp ctest --test-dir "$BUILD_DIR" --output-on-failure --no-tests=error -j2
# pytest exits 5 when it collects nothing, so an empty suite fails here too.
run_suite python env PYTHONPATH="$ROOT/python" "$PYTHON" -m pytest -q python/tests
run_suite blender env OMP_WAIT_POLICY=PASSIVE "$BLENDER" -b --factory-startup --python-exit-code 1 \
  --python blender_tests/run.py -- -q

if ((${#failed[@]})); then
  echo "FAILED suites: ${failed[*]}"
  exit 1
fi
echo "all suites passed"
