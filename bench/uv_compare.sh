#!/usr/bin/env bash
# Issue 4's comparison: every UV transfer mode on every UV-mapped model, side by side.
#   bench/uv_compare.sh                       all modes on the UV-mapped models of ../shared/data
#   MODES="cut" MODELS="classic_uv/spot_triangulated.obj" bench/uv_compare.sh
# Reports go to $UV_OUT (default build/uv_compare); the table is printed by summarize_uv.py.
# If Blender is on the PATH its voxel remesh + Data Transfer would be the outside baseline; it is
# reported as missing otherwise.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
modes="${MODES:-nearest island cut}"
# shellcheck source=uv_common.sh
source "$here/uv_common.sh"
for model in $models; do
  name="$(basename "${model%.*}")"
  for mode in $modes; do
    report="$out/${name}_${mode}.json"
    start=$(date +%s.%N)
    if "$bin" convert "$data/$model" -o "$out/${name}_${mode}.obj" --uv-transfer "$mode" --report "$report" -q \
        > "$out/${name}_${mode}.log" 2>&1; then status=ok; else status="exit $?"; fi
    end=$(date +%s.%N)
    echo "$name $mode $status $(echo "$end - $start" | bc) s" >&2
  done
done
command -v blender > /dev/null || echo "Blender is not installed here: no Data Transfer baseline in this run" >&2
python3 "$here/summarize_uv.py" "$out"
