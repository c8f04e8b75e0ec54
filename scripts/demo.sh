#!/usr/bin/env bash
# The main job on a fresh machine: install the Debian packages, build, run the
# shipped demo simulation (30 cells, random model) and analyse it (cells,
# defects, flow), with figures, export it for ParaView, then a small confined
# run of the polar model and its kymographs.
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
# A small circular confinement (7 polar cells in a circle of radius 16, t = 1)
# and its kymographs (docs/tutorial.md has the larger version).
"$CF" run data/configs/polar_circle_medium.toml --out "$OUT/circle" --force \
  --set domain.lx=36 --set domain.ly=36 --set confinement.radius=16 --set init.n_cells=7 \
  --set run.t_end=1 --set output.dt=0.05 --set output.checkpoint_dt=0.5 --set init.relax_time=0.25
"$CF" analyze confinement "$OUT/circle/trajectory.h5" --out "$OUT/confinement"
echo "demo finished: trajectory in $OUT/run; tables and figures in $OUT/cells, $OUT/defects, $OUT/flow,"
echo "and $OUT/confinement for the confined run in $OUT/circle;"
echo "ParaView: open $OUT/vtk/cellfield.pvd"
echo "the last frame's phase fields: $OUT/cells/phasefields.png"
