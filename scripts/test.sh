#!/usr/bin/env bash
# The whole default test suite:
#   1. the release preset: configure, build, every test not labelled slow;
#   2. the threaded code — the server and store tests (label tsan) — under ThreadSanitizer;
#   3. every layer under ASan + UBSan: engine, codec, study, store, server and CLI tests and the
#      fuzz corpus replay (all but the slow ones, the heavy ones — long runs of engine paths the
#      others cover — and the install test).
# Long physics runs: `ctest --preset slow` after this.
set -euo pipefail
cd "$(dirname "$0")/.."
export OPENBLAS_NUM_THREADS=1
cmake --workflow --preset release
cmake --workflow --preset tsan
cmake --workflow --preset asan
