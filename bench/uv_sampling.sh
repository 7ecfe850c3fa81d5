#!/usr/bin/env bash
# How far the UV figures depend on their sampling: convert's cut output of every UV-mapped model,
# measured again by `simready check` with 4 and with $SAMPLES (default 32) area-uniform samples per
# face (4 fixed ones besides). The largest error is a maximum over samples, so it is the figure
# that moves; the table shows by how much.
#   bench/uv_sampling.sh
#   SAMPLES=64 MODELS="classic_uv/spot_triangulated.obj" bench/uv_sampling.sh
# Outputs and reports go to $UV_OUT (default build/uv_compare, shared with uv_compare.sh: a cut
# output already there is measured, not made again).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
samples="${SAMPLES:-32}"
# shellcheck source=uv_common.sh
source "$here/uv_common.sh"
rows=()
for model in $models; do
  name="$(basename "${model%.*}")"
  obj="$out/${name}_cut.obj"
  if [ ! -s "$obj" ]; then
    "$bin" convert "$data/$model" -o "$obj" --report "$out/${name}_cut.json" -q > "$out/${name}_cut.log" 2>&1 ||
      { echo "$name: convert failed (exit $?), see $out/${name}_cut.log" >&2; continue; }
  fi
  for n in 4 "$samples"; do
    "$bin" check "$obj" --source "$data/$model" --uv-samples "$n" --no-tetgen --report "$out/${name}_check${n}.json" \
      > /dev/null 2>&1 || echo "$name: check with $n samples failed (exit $?)" >&2
  done
  rows+=("$name")
  echo "$name measured" >&2
done
python3 - "$out" "$samples" "${rows[@]}" <<'EOF'
import json, os, sys
out, samples, names = sys.argv[1], sys.argv[2], sys.argv[3:]
def figures(path):
    if not os.path.exists(path):
        return "missing"
    t = json.load(open(path))["total"].get("uv_fidelity", {}).get("transferred")
    if not t:
        return "no UVs"
    return "%d / %.2f / %.2f / %.2f / %d" % (t["broken_faces"], t["texels"]["p99"], t["texels"]["max"],
                                             t["density_ratio"]["inside_percent"], t["flipped_faces"])
print("transferred surface: broken faces / p99 / max texels / % density in [0.5, 2] / flipped")
print("| model | 4 samples | %s samples |" % samples)
print("|---|---|---|")
for name in names:
    print("| %s | %s | %s |" % (name, figures(f"{out}/{name}_check4.json"), figures(f"{out}/{name}_check{samples}.json")))
EOF
