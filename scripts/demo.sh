#!/usr/bin/env bash
# The main job on a fresh machine: install the Debian packages, build, run the
# shipped demo simulation (25 cells, random model) and analyse it, with figures.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
BUILD_DIR=${BUILD_DIR:-build}
OUT=${OUT:-demo-output}
"$BUILD_DIR"/apps/cellfield run data/configs/demo.toml --out "$OUT/run"
"$BUILD_DIR"/apps/cellfield analyze cells "$OUT/run/trajectory.h5" --out "$OUT/cells"
echo "demo finished: trajectory in $OUT/run, tables and figures in $OUT/cells"
