#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in ${BUILD_DIR:-build-fuzz}
# and runs each for ${FUZZ_SECONDS:-180} seconds on a copy of its seed corpus
# (docs/fuzzing.md). Findings (crash-*, leak-*, oom-*, timeout-*) land in
# ${FUZZ_OUT:-fuzz-out}/<target>/.
#   scripts/fuzz.sh                   build and run all five targets
#   scripts/fuzz.sh fuzz_params       only this one
#   scripts/fuzz.sh --seeds           rewrite the binary seeds in tests/fuzz/corpus
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${SKIP_DEPS:-0}" != "1" ]; then
  bash scripts/install-deps.sh
  SUDO=""; if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
  # clang, libFuzzer (compiler-rt) and clang's OpenMP runtime: only the fuzz build needs them.
  $SUDO apt-get install -y --no-install-recommends clang libclang-rt-14-dev libomp-14-dev
fi
BUILD_DIR=${BUILD_DIR:-build-fuzz}
CC=clang CXX=clang++ cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCELLFIELD_FUZZ=ON -DCELLFIELD_SANITIZE=ON -DCELLFIELD_NATIVE=OFF -DCELLFIELD_BUILD_TESTS=OFF ${CMAKE_ARGS:-}
cmake --build "$BUILD_DIR" -j "${JOBS:-2}" --target fuzzers
CORPUS=tests/fuzz/corpus
if [ "${1:-}" = "--seeds" ]; then
  "$BUILD_DIR"/tests/fuzz/fuzz_make_seeds "$CORPUS"
  exit 0
fi
declare -A SEEDS=([fuzz_params]=params [fuzz_label_image]=label_image [fuzz_label_hdf5]=label_hdf5
  [fuzz_label_folder]=label_folder [fuzz_trajectory]=trajectory)
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then TARGETS=(fuzz_params fuzz_label_image fuzz_label_hdf5 fuzz_label_folder fuzz_trajectory); fi
OUT=${FUZZ_OUT:-fuzz-out}
BIN=$(cd "$BUILD_DIR/tests/fuzz" && pwd)
ASAN_DEFAULT=${ASAN_OPTIONS:-detect_leaks=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/fuzz/lsan.supp}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# Targets whose input goes through libhdf5 1.10.8, which itself crashes on some
# damaged files (docs/fuzzing.md): run them in fork mode, so that the run goes
# on after such a crash (each one is saved as crash-* for triage), and let
# malloc return NULL as in a normal build (libhdf5 asks for absurd sizes from
# damaged headers and handles the NULL; ASan would abort instead).
declare -A HDF5_TARGET=([fuzz_label_hdf5]=1 [fuzz_trajectory]=1)
status=0
for t in "${TARGETS[@]}"; do
  mkdir -p "$OUT/$t/corpus"
  cp -n "$CORPUS/${SEEDS[$t]}"/* "$OUT/$t/corpus/" 2>/dev/null || true
  extra=() asan=$ASAN_DEFAULT
  if [ -n "${HDF5_TARGET[$t]:-}" ]; then
    extra=(-fork=1 -ignore_crashes=1)
    if [ -z "${ASAN_OPTIONS:-}" ]; then asan="$asan:allocator_may_return_null=1"; fi
  fi
  echo "== $t for ${FUZZ_SECONDS:-180} s"
  (cd "$OUT/$t" && ASAN_OPTIONS=$asan "$BIN/$t" corpus -max_total_time="${FUZZ_SECONDS:-180}" \
    -max_len="${FUZZ_MAX_LEN:-65536}" -rss_limit_mb=2048 -timeout=20 -print_final_stats=1 \
    "${extra[@]}" ${FUZZ_ARGS:-}) || status=1
done
exit $status
