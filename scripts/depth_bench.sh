#!/usr/bin/env bash
# Measures the depth stage (docs/depth.md): speed and accuracy per knob setting
# on the synthetic 31-view 640x480 city flight, on 2 cores, naming the machine.
# Extra arguments go to the benchmark (e.g. --benchmark_filter=Flight31).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build-release.sh depth_bench >/dev/null
echo "machine: $(uname -n), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores," \
  "load average $(cut -d' ' -f1-3 /proc/loadavg)"
taskset -c 0,1 build/bench/depth_bench --benchmark_counters_tabular=true "$@"
