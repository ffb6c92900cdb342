#!/usr/bin/env bash
# Scaling of a render split into parts (rayspace render --part K/N + rayspace
# merge) on this machine, against one process; prints the machine and a
# Markdown table (the numbers in docs/cluster.md come from this script).
#
# Usage: scripts/bench_parts.sh [RAYSPACE_BINARY] [SAMPLES]
#   Renders examples/layouts/key_views.json (640x320 from a 12-view flight,
#   synthesised into a temporary folder) with SAMPLES x SAMPLES supersampling
#   (default 4). Parts run with -j 1, as many at once as there are cores, like
#   an array of one-CPU Slurm tasks on this machine.
set -euo pipefail
cd "$(dirname "$0")/.."
rayspace=$(realpath "${1:-build/cli/rayspace}")
samples=${2:-4}
cores=$(nproc)
dir=$(mktemp -d /tmp/rayspace_bench_parts.XXXXXX)
trap 'rm -rf "$dir"' EXIT

now() { date +%s.%N; }
elapsed() { echo "$(now) - $1" | bc; }

echo "machine: $(hostname), $cores cores ($(lscpu | sed -n 's/^Model name: *//p' | head -n 1)), $(date -u +%Y-%m-%d)"
echo "load average before the runs: $(cut -d" " -f1-3 /proc/loadavg) (other processes share the cores)"
"$rayspace" synth flight -o "$dir/out/flight" --frames 12 --from -60 0 --to 60 0 --width 320 \
  --height 240 -q
mkdir -p "$dir/examples/layouts"
cp examples/layouts/key_views.json "$dir/examples/layouts/"
layout="$dir/examples/layouts/key_views.json"

t=$(now); "$rayspace" --version >/dev/null; startup=$(elapsed "$t")
t=$(now); "$rayspace" render "$layout" -o "$dir/whole.exr" --samples "$samples" -q -j "$cores"
whole=$(elapsed "$t")
t=$(now); "$rayspace" render "$layout" -o "$dir/whole1.exr" --samples "$samples" -q -j 1
whole1=$(elapsed "$t")
echo "process start (rayspace --version): ${startup} s"
echo "one process: ${whole} s with -j $cores, ${whole1} s with -j 1 (640x320, ${samples}x${samples} samples)"
echo
echo "| parts N | wall time, parts ($cores at once) + merge | of which merge | speed-up vs one process -j $cores |"
echo "|---|---|---|---|"
for n in 1 2 4 8; do
  rm -f "$dir"/part-*.exr
  t=$(now)
  seq 1 "$n" | xargs -P "$cores" -I @@ \
    "$rayspace" render "$layout" -o "$dir/part-@@.exr" --part "@@/$n" --samples "$samples" -q -j 1
  m=$(now)
  "$rayspace" merge "$dir"/part-*.exr -o "$dir/merged.exr" -q
  merge=$(elapsed "$m")
  wall=$(elapsed "$t")
  cmp -s "$dir/merged.exr" "$dir/whole.exr" || { echo "merged image of $n parts differs" >&2; exit 1; }
  printf '| %d | %.2f s | %.2f s | %.2fx |\n' "$n" "$wall" "$merge" "$(echo "$whole / $wall" | bc -l)"
done
# Per-part overhead: 4 parts one after another, -j 1, against the one -j 1 process.
n=4
t=$(now)
for k in $(seq 1 "$n"); do
  "$rayspace" render "$layout" -o "$dir/seq-$k.exr" --part "$k/$n" --samples "$samples" -q -j 1
done
sum=$(elapsed "$t")
echo
printf 'per-part overhead: %d parts one after another (-j 1) take %.2f s, one process %.2f s: %.2f s per part\n' \
  "$n" "$sum" "$whole1" "$(echo "($sum - $whole1) / $n" | bc -l)"
