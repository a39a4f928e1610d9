#!/usr/bin/env bash
# The whole default test suite: configure, build (release preset) and run ctest without the
# slow label. Long physics runs: `ctest --preset slow` after this.
set -euo pipefail
cd "$(dirname "$0")/.."
export OPENBLAS_NUM_THREADS=1
cmake --workflow --preset release
