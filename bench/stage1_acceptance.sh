#!/usr/bin/env bash
# Stage 1 acceptance figures: converts every model of the data folder at default settings (and the
# clean ones at --resolution 256) and summarises the verification, distance and quality figures.
# Usage: bench/stage1_acceptance.sh [extra convert options]   (results in bench/results/stage1/)
set -uo pipefail
cd "$(dirname "$0")/.."
DATA="${SIMREADY_DATA_DIR:-../shared/data}"
OUT="${STAGE1_OUT:-bench/results/stage1}"
mkdir -p "$OUT"
: > "$OUT/runs.tsv"
find "$DATA" -type f \( -name '*.obj' -o -name '*.off' -o -name '*.stl' -o -name '*.ply' -o -name '*.glb' \) | sort |
while read -r model; do
  name=$(basename "${model%.*}")
  start=$(date +%s.%N)
  /usr/bin/time -f "%M" -o "$OUT/$name.rss" ./build/simready convert "$model" -o "$OUT/$name.obj" \
    --report "$OUT/$name.json" -q "$@" > "$OUT/$name.log" 2>&1
  code=$?
  end=$(date +%s.%N)
  printf '%s\t%s\t%s\t%.2f\t%s\n' "$name" "$model" "$code" "$(awk -v a="$start" -v b="$end" 'BEGIN{print b-a}')" "$(tail -1 "$OUT/$name.rss")" >> "$OUT/runs.tsv"
  echo "$name: exit $code"
done
python3 bench/summarize_stage1.py "$OUT"
