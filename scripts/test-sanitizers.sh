#!/usr/bin/env bash
# Builds the test suite with AddressSanitizer + UndefinedBehaviorSanitizer
# (CELLFIELD_SANITIZE=ON) in ${BUILD_DIR:-build-asan} and runs it with ctest.
#   scripts/test-sanitizers.sh          the CI subset: every test except the long
#                                       solver runs listed in SLOW below (minutes)
#   scripts/test-sanitizers.sh --full   every test (the long solver runs take ~3x
#                                       their 10 minutes of Release time)
# Installs nothing beyond scripts/install-deps.sh (gcc's libasan/libubsan come
# with build-essential).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${SKIP_DEPS:-0}" != "1" ]; then bash scripts/install-deps.sh; fi
BUILD_DIR=${BUILD_DIR:-build-asan}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCELLFIELD_SANITIZE=ON \
  -DCELLFIELD_NATIVE=OFF ${CMAKE_ARGS:-}
cmake --build "$BUILD_DIR" -j "${JOBS:-2}"
# Leaks are reported too; halt on the first UBSan finding (also compiled in).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# Long runs of the solver (Release: 2-250 s each) whose code paths the subset
# still covers through shorter tests (Determinism.*, Derivatives.*, Errors.*).
SLOW='^(Confinement|Polar|Nematic|Elongation|Dynamics|AreaDrift|ModelDerivatives|Crash|Sweep|Figures)\.|KilledRun'
cd "$BUILD_DIR"
if [ "${1:-}" = "--full" ]; then
  ctest --output-on-failure -j "${JOBS:-2}" --timeout 3600
else
  ctest --output-on-failure -j "${JOBS:-2}" --timeout 900 -E "$SLOW"
fi
