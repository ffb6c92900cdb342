#!/usr/bin/env bash
# Builds (Release) and runs every benchmark program (bench/*_bench.cc) and the start-up
# time of `rayspace`, then writes docs/benchmarks.md: the machine, and one table per
# program with its counters as it prints them (the tiler's ratio_to_remap is measured
# against cv::remap in the same run). Every number in that page comes from this script.
# When tiler_bench runs, the kernel-cost table of docs/render.md (the copy path's and
# the plane proxy's ratio_to_remap per kernel) is written too, between its markers.
#
#   scripts/bench.sh                     # 3 repetitions per case, medians
#   scripts/bench.sh --repetitions 5
#   scripts/bench.sh --filter tiler --output /tmp/tiler.md   # only bench/*tiler*_bench
# The machine is usually shared: the page records the load average before and after.
set -euo pipefail
cd "$(dirname "$0")/.."

repetitions=3
filter=""
output=docs/benchmarks.md
while [ $# -gt 0 ]; do
  case "$1" in
    --repetitions) repetitions="$2"; shift 2 ;;
    --filter) filter="$2"; shift 2 ;;
    --output) output="$2"; shift 2 ;;
    *) echo "bench.sh: unknown option $1 (expected --repetitions N, --filter NAME," \
            "--output FILE)" >&2; exit 2 ;;
  esac
done

names=()
for source in bench/*_bench.cc; do
  name=$(basename "$source" .cc)
  [[ -n "$filter" && "$name" != *"$filter"* ]] && continue
  names+=("$name")
done
[ ${#names[@]} -eq 0 ] && { echo "bench.sh: no bench/*_bench.cc matches '$filter'" >&2; exit 2; }
scripts/build-release.sh rayspace "${names[@]}" >/dev/null

results=$(mktemp -d)
trap 'rm -rf "$results"' EXIT
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
for name in "${names[@]}"; do
  echo "bench.sh: running $name" >&2
  "build/bench/$name" --benchmark_repetitions="$repetitions" \
    --benchmark_report_aggregates_only=true \
    --benchmark_out="$results/$name.json" --benchmark_out_format=json >/dev/null
done
echo "bench.sh: timing rayspace start-up" >&2
python3 scripts/bench_report.py startup build/cli/rayspace "$results/startup.json"
load_after=$(cut -d' ' -f1-3 /proc/loadavg)

python3 scripts/bench_report.py report "$results" "$output" \
  --compiler "$(grep -m1 '^CMAKE_CXX_COMPILER:' build/CMakeCache.txt | cut -d= -f2-)" \
  --load "$load_before" "$load_after" --repetitions "$repetitions"
echo "bench.sh: wrote $output" >&2

if [ -f "$results/tiler_bench.json" ]; then
  python3 scripts/bench_report.py kernel-table "$results/tiler_bench.json" docs/render.md \
    --load "$load_before" "$load_after" --repetitions "$repetitions"
  echo "bench.sh: wrote the kernel-cost table of docs/render.md" >&2
fi
