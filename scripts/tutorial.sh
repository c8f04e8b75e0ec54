#!/usr/bin/env bash
# The reduced-size versions of the paper's runs that docs/tutorial.md reports:
# the four models in a periodic 60 x 60 box (36 cells, the paper's density of
# one cell per 100 area units) at the medium activity, and the polar and random
# models in a circle of radius 25 (18 cells), each at the toolkit's default
# resolution and the preset's time step, shortened in time. Then every analysis.
# Run scripts/demo.sh (or scripts/build.sh) first. About 30 minutes on 2 cores:
# two runs at a time, one thread each. A run that stops early (for example a
# cell reaching its patch edge) keeps its frames; the analyses then use them and
# the failure is in OUT/NAME.log.
#   OUT=dir CF=path/to/cellfield bash scripts/tutorial.sh
set -euo pipefail
cd "$(dirname "$0")/.."
CF=${CF:-build/apps/cellfield}
OUT=${OUT:-tutorial-output}
C=data/configs
mkdir -p "$OUT"
BOX=(--set domain.lx=60 --set domain.ly=60 --set init.n_cells=36)
CIRCLE=(--set domain.lx=56 --set domain.ly=56 --set confinement.radius=25 --set init.n_cells=18)

run() {  # name config t_end frame_dt extra...
  local name=$1 cfg=$2 t_end=$3 dt=$4
  shift 4
  if [[ -f "$OUT/$name/done" ]]; then return 0; fi
  local resume=(--force)
  [[ -f "$OUT/$name/checkpoint.h5" ]] && resume=(--resume)
  if "$CF" run "$C/$cfg" --out "$OUT/$name" -j1 "${resume[@]}" --set init.relax_time=0.25 \
    --set run.t_end="$t_end" --set output.dt="$dt" --set output.checkpoint_dt="$(awk "BEGIN{print $t_end/5}")" \
    "$@" 2> "$OUT/$name.log"; then
    touch "$OUT/$name/done"
  else
    echo "run $name stopped early: $(tail -n 1 "$OUT/$name.log")" >&2
  fi
}

# Two queues of about the same cost (measured: 15-25 ms per step per queue).
(
  run random_periodic random_periodic_medium.toml 6 0.2 "${BOX[@]}"
  run nematic_periodic nematic_periodic_medium.toml 1.5 0.05 "${BOX[@]}"
  run random_circle random_circle_medium.toml 6 0.1 "${CIRCLE[@]}"
) &
q1=$!
(
  run polar_periodic polar_periodic_medium.toml 6 0.2 "${BOX[@]}"
  run elongation_periodic elongation_periodic_medium.toml 1 0.02 "${BOX[@]}"
  run polar_circle polar_circle_medium.toml 6 0.1 "${CIRCLE[@]}"
) &
q2=$!
wait $q1
wait $q2

for m in random polar nematic elongation; do
  t="$OUT/${m}_periodic/trajectory.h5"
  [[ -f "$t" ]] || continue
  "$CF" analyze cells "$t" --out "$OUT/an/${m}_cells"
  # The variants docs/tutorial.md reports beside the defaults.
  "$CF" analyze cells "$t" --out "$OUT/an/${m}_cells_atia" --kgamma-variable atia --no-figures
  "$CF" analyze cells "$t" --out "$OUT/an/${m}_cells_gap1" --max-gap 1.0 --no-figures
  "$CF" analyze defects "$t" --out "$OUT/an/${m}_defects"
  "$CF" analyze defects "$t" --out "$OUT/an/${m}_defects_every5" --every 5 --no-figures
  "$CF" analyze flow "$t" --out "$OUT/an/${m}_flow"
done
for m in random polar; do
  t="$OUT/${m}_circle/trajectory.h5"
  [[ -f "$t" ]] || continue
  "$CF" analyze confinement "$t" --out "$OUT/an/${m}_circle"
  "$CF" analyze cells "$t" --out "$OUT/an/${m}_circle_cells"
done
echo "tutorial runs finished: tables and figures in $OUT/an"
