#!/usr/bin/env bash
# Issue 6: the benchmark suite, in one command, from scratch:
#   bench/run_all.sh
# For every model of ../shared/data: its input defects (inspect), simready convert at default
# settings with the three UV transfers measured on the same surface (--uv-compare), time and peak
# memory (/usr/bin/time -v); the clean models again at a high resolution; the peers on the same
# input (CGAL alpha_wrap_3 + isotropic_remeshing always; Blender 3.4 voxel remesh + Data Transfer
# when `blender` is installed), their outputs measured by `simready check`; scaling curves (time and
# memory vs resolution and vs input size). Then bench/summarize_all.py writes
# bench/results/summary.md, summary.json and the plots.
#
# Environment: MODELS (paths; default every model), HIGH_RES (512), HIGH_MODELS (names),
# PEERS=0 / SCALING=0 / HIGH=0 to skip parts, PEER_TIMEOUT (s, default 1800), OUT (raw runs,
# default build/run_all), RESULTS (default bench/results).
set -uo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
DATA="${SIMREADY_DATA_DIR:-../shared/data}"
OUT="${OUT:-build/run_all}"
RESULTS="${RESULTS:-bench/results}"
HIGH_RES="${HIGH_RES:-512}"
HIGH_MODELS="${HIGH_MODELS:-spot_triangulated bob_tri cgal_femur makehuman_body_only_EXTRACTED}"
PEER_TIMEOUT="${PEER_TIMEOUT:-1800}"
SCALING_MODEL="${SCALING_MODEL:-$DATA/classic_uv/spot_triangulated.obj}"
# Debian's python3 (with matplotlib) and GNU time; the peers' Blender stays optional.
bash scripts/install-deps.sh python3-matplotlib time || exit 2
PYTHON=/usr/bin/python3
bin=./build/simready
cgal=./build/bench/peer_cgal_alpha_wrap
for tool in "$bin" "$cgal" /usr/bin/time; do
  [ -x "$tool" ] || { echo "run_all: $tool is missing (make build; apt-get install time)" >&2; exit 2; }
done
mkdir -p "$OUT" "$RESULTS"
if [ -z "${MODELS:-}" ]; then
  MODELS=$(find "$DATA" -type f \( -name '*.obj' -o -name '*.off' -o -name '*.stl' -o -name '*.ply' -o -name '*.glb' \) | sort)
fi

# timed NAME COMMAND...: runs it under /usr/bin/time -v; exit code, wall seconds and peak memory go to NAME.time
timed() {
  local name=$1
  shift
  /usr/bin/time -v -o "$OUT/$name.time" "$@" > "$OUT/$name.log" 2>&1
  local code=$?
  echo "exit_code: $code" >> "$OUT/$name.time"
  return $code
}

{
  echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2/1048576}' /proc/meminfo), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
  echo "os: $(. /etc/os-release; echo "$PRETTY_NAME")"
  echo "simready: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "blender: $(command -v blender >/dev/null && blender --version 2>/dev/null | head -1 || echo 'not installed')"
  echo "scaling_model: $SCALING_MODEL"
  echo "command: bench/run_all.sh"
} > "$OUT/machine.txt"

for model in $MODELS; do
  name=$(basename "${model%.*}")
  echo "== $name"
  "$bin" inspect "$model" --json > "$OUT/$name.inspect.json" 2> "$OUT/$name.inspect.log"
  timed "$name.simready" "$bin" convert "$model" -o "$OUT/$name.simready.obj" --uv-compare --report "$OUT/$name.simready.json" \
    --report-dir "$OUT/$name.report" -q
  echo "   simready: exit $?"
  if [ "${HIGH:-1}" != 0 ] && [[ " $HIGH_MODELS " == *" $name "* ]]; then
    timed "$name.high" "$bin" convert "$model" -o "$OUT/$name.high.obj" --resolution "$HIGH_RES" --report "$OUT/$name.high.json" -q
    echo "   simready --resolution $HIGH_RES: exit $?"
  fi
  if [ "${PEERS:-1}" != 0 ]; then
    if timed "$name.cgal" timeout "$PEER_TIMEOUT" "$cgal" "$model" "$OUT/$name.cgal.obj"; then
      cp "$OUT/$name.cgal.log" "$OUT/$name.cgal.json"
      "$bin" check "$OUT/$name.cgal.obj" --source "$model" --report "$OUT/$name.cgal.check.json" > "$OUT/$name.cgal.check.log" 2>&1
      echo "   CGAL alpha wrap: checked (exit $?)"
    else
      echo "   CGAL alpha wrap: exit $? (timeout ${PEER_TIMEOUT}s = 124)"
    fi
    if command -v blender > /dev/null; then
      if timed "$name.blender" timeout "$PEER_TIMEOUT" blender -b --factory-startup --python-exit-code 1 --python bench/peer_blender.py -- \
          "$model" "$OUT/$name.blender.obj"; then
        grep '^PEER_JSON ' "$OUT/$name.blender.log" | sed 's/^PEER_JSON //' > "$OUT/$name.blender.json"
        "$bin" check "$OUT/$name.blender.obj" --source "$model" --report "$OUT/$name.blender.check.json" > "$OUT/$name.blender.check.log" 2>&1
        echo "   Blender: checked (exit $?)"
      else
        echo "   Blender: exit $? (3: a format Blender cannot read, 4: no mesh imported)"
      fi
    fi
  fi
done

if [ "${SCALING:-1}" != 0 ]; then
  echo "== scaling on $(basename "$SCALING_MODEL")"
  for res in 128 256 512; do
    timed "scaling.res$res" "$bin" convert "$SCALING_MODEL" -o "$OUT/scaling.res$res.obj" --resolution "$res" \
      --report "$OUT/scaling.res$res.json" -q
    echo "   resolution $res: exit $?"
  done
  # Denser input, the same output: the edge length of the default run held fixed.
  edge=$("$PYTHON" -c "import json,sys; print(json.load(open(sys.argv[1]))['parts'][0]['remesh']['target_edge_length'])" \
    "$OUT/scaling.res256.json")
  for level in ${SUBDIV_LEVELS:-0 1 2 3 4}; do
    "$PYTHON" bench/subdivide_obj.py "$SCALING_MODEL" "$OUT/scaling.input$level.in.obj" "$level"
    timed "scaling.input$level" "$bin" convert "$OUT/scaling.input$level.in.obj" -o "$OUT/scaling.input$level.obj" \
      --edge-length "$edge" --report "$OUT/scaling.input$level.json" -q
    echo "   subdivided $level times: exit $?"
  done
fi

"$PYTHON" bench/summarize_all.py "$OUT" "$RESULTS" README.md
