#!/usr/bin/env bash
# Install the Debian packages, build, and run the whole test suite with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
BUILD_DIR=${BUILD_DIR:-build}
cd "$BUILD_DIR"
# ctest runs two tests at a time on 2 cores: one OpenMP thread each (the tests
# that compare thread counts set theirs explicitly), and idle threads sleep
# instead of spinning, so that the tests do not starve each other.
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
ctest --output-on-failure -j 2 --timeout 900
