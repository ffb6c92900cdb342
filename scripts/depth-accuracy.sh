#!/usr/bin/env bash
# Accuracy of `rayspace depth` against ray-traced depth (docs/depth.md): the
# 31-view 640x480 synthetic city flight (the demo's), depth maps withheld, at the
# default setting; coverage, median and 90th percentile of the relative error,
# and the time taken. Names the machine and its load first.
# Extra arguments go to the benchmark (e.g. --benchmark_filter=Knobs/default).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j 2 --target depth_bench >/dev/null
echo "machine: $(uname -n), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores," \
  "load average $(cut -d' ' -f1-3 /proc/loadavg)"
filter="--benchmark_filter=Flight31/default"
for arg in "$@"; do [[ "$arg" == --benchmark_filter=* ]] && filter=""; done
taskset -c 0,1 build/bench/depth_bench --benchmark_counters_tabular=true ${filter:+"$filter"} "$@"
