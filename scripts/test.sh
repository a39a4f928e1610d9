#!/usr/bin/env bash
# The whole default test suite:
#   1. the release preset: configure, build, every test not labelled slow;
#   2. the server and store tests (label tsan) again under ThreadSanitizer and under ASan + UBSan.
# Long physics runs: `ctest --preset slow` after this.
set -euo pipefail
cd "$(dirname "$0")/.."
export OPENBLAS_NUM_THREADS=1
cmake --workflow --preset release
cmake --workflow --preset tsan
cmake --workflow --preset asan
