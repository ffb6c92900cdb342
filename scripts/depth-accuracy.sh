#!/usr/bin/env bash
# Accuracy of `rayspace depth` against ray-traced depth (docs/depth.md): the
# 31-view 640x480 synthetic city flight (the demo's), depth maps withheld, at the
# default setting; coverage, median and 90th percentile of the relative error,
# and the time taken. Names the machine and its load first.
# Extra arguments go to the benchmark (e.g. --benchmark_filter=Knobs/default).
set -euo pipefail
filter="--benchmark_filter=Flight31/default"
for arg in "$@"; do [[ "$arg" == --benchmark_filter=* ]] && filter=""; done
exec "$(dirname "$0")/depth_bench.sh" ${filter:+"$filter"} "$@"
