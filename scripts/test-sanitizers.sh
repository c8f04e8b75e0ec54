#!/usr/bin/env bash
# Builds the test suite with AddressSanitizer + UndefinedBehaviorSanitizer
# (CELLFIELD_SANITIZE=ON) in ${BUILD_DIR:-build-asan} and runs it with ctest.
#   scripts/test-sanitizers.sh          the quick subset: every test except the
#                                       long solver runs listed in SLOW below
#                                       (132 of the 171 tests, about 90 s)
#   scripts/test-sanitizers.sh --full   every test: 171 of 171 passed in 365 s
#                                       of ctest time with JOBS=1 (2026-12-13,
#                                       2 cores, the other one busy)
# The sanitizer build comes on top of CI's normal build (~10 min): rebuilding
# build-asan after a change in io/ took about 10 min at -j1, so CI does not run
# it; run --full by hand after changes to io/, solver/ or analysis/ (README,
# "Sanitizers and fuzzing").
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
# One OpenMP thread per ctest job, waiting passively (as scripts/test.sh; the
# times above were measured so).
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
# Long runs of the solver (39 tests, 274 of the 365 s of the full run under the
# sanitizers; the longest, Crash.KilledAndResumedRunMatchesUninterruptedRun,
# 48 s) whose code paths the subset still covers through shorter tests
# (Determinism.*, Derivatives.*, Errors.*).
SLOW='^(Confinement|Polar|Nematic|Elongation|Dynamics|AreaDrift|ModelDerivatives|Crash|Sweep|Figures)\.|KilledRun'
cd "$BUILD_DIR"
if [ "${1:-}" = "--full" ]; then
  ctest --output-on-failure -j "${JOBS:-2}" --timeout 3600
else
  ctest --output-on-failure -j "${JOBS:-2}" --timeout 900 -E "$SLOW"
fi
