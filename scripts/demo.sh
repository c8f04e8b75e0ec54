#!/usr/bin/env bash
# The main job on a fresh machine: install the Debian packages, build, run the
# shipped demo simulation (25 cells, random model) and analyse it (cells,
# defects, flow), with figures, and export it for ParaView.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
BUILD_DIR=${BUILD_DIR:-build}
OUT=${OUT:-demo-output}
CF="$BUILD_DIR"/apps/cellfield
"$CF" run data/configs/demo.toml --out "$OUT/run" --force
"$CF" analyze cells "$OUT/run/trajectory.h5" --out "$OUT/cells"
"$CF" analyze defects "$OUT/run/trajectory.h5" --out "$OUT/defects"
"$CF" analyze flow "$OUT/run/trajectory.h5" --out "$OUT/flow"
"$CF" export-vtk "$OUT/run/trajectory.h5" --out "$OUT/vtk"
echo "demo finished: trajectory in $OUT/run; tables and figures in $OUT/cells, $OUT/defects, $OUT/flow;"
echo "ParaView: open $OUT/vtk/cellfield.pvd"
