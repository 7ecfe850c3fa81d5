#!/usr/bin/env bash
# Runs the inspect benchmark and keeps its JSON in bench/results/. Usage: bench/run_inspect_bench.sh
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p bench/results
./build/bench/bench_inspect --benchmark_out=bench/results/inspect.json --benchmark_out_format=json "$@"
echo "CLI, whole command (read + inspect + print), on the 184k-triangle heart:"
/usr/bin/time -f "  %e s wall, %M KB peak" ./build/simready inspect "${SIMREADY_DATA_DIR:-../shared/data}/anatomical_nouv/chai3d_heart_CONVERTED_from3ds.obj" >/dev/null
