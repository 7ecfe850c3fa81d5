#!/usr/bin/env bash
# Issue 5's figures: every model of the data folder converted at default settings with --tet
# (TetGen through the library API, quality -q2), the tet/surface volume agreement and the tet
# quality per model; then `simulate` for 100 steps on the converted sofa_tongue and makehuman body.
# Usage: bench/tet_acceptance.sh [extra convert options]   (results in bench/results/tet/)
# MODELS="path ..." limits the models; SIMULATE=0 skips the simulations.
set -uo pipefail
cd "$(dirname "$0")/.."
DATA="${SIMREADY_DATA_DIR:-../shared/data}"
OUT="${TET_OUT:-bench/results/tet}"
mkdir -p "$OUT"
if [ -z "${MODELS:-}" ]; then
  MODELS=$(find "$DATA" -type f \( -name '*.obj' -o -name '*.off' -o -name '*.stl' -o -name '*.ply' -o -name '*.glb' \) | sort)
fi
: > "$OUT/runs.tsv"
for model in $MODELS; do
  name=$(basename "${model%.*}")
  start=$(date +%s.%N)
  ./build/simready convert "$model" -o "$OUT/$name.obj" --tet "$OUT/$name.vtu" --report "$OUT/$name.json" -q "$@" \
    > "$OUT/$name.log" 2>&1
  code=$?
  end=$(date +%s.%N)
  printf '%s\t%s\t%s\t%.2f\n' "$name" "$model" "$code" "$(awk -v a="$start" -v b="$end" 'BEGIN{print b-a}')" >> "$OUT/runs.tsv"
  echo "$name: exit $code"
done
if [ "${SIMULATE:-1}" != 0 ]; then
  # Units: the tongue model is 3.1 units long (a 9 cm tongue at 3 cm per unit), MakeHuman works
  # in decimeters. Tongue: soft tissue (50 kPa); body: a rubber-like 1 MPa so that a standing
  # body fixed at the feet carries its weight.
  run_sim() {  # name vtu options...
    local name=$1 vtu=$2
    shift 2
    if [ -f "$vtu" ]; then
      ./build/simready simulate "$vtu" --steps 100 -q --report "$OUT/sim_$name.json" "$@" > "$OUT/sim_$name.log" 2>&1
      echo "simulate $name: exit $? ($(tail -1 "$OUT/sim_$name.log"))"
    fi
  }
  run_sim sofa_tongue "$OUT/sofa_tongue.vtu" --fix-bottom 0.2 --unit-scale 0.03 --young 5e4
  run_sim makehuman_body "$OUT/makehuman_body_only_EXTRACTED.vtu" --fix-bottom 0.05 --unit-scale 0.1 --young 1e6
fi
python3 bench/summarize_tet.py "$OUT"
