#!/usr/bin/env bash
# Numerical stability at the extremes (docs/stability.md): runs the Stability
# tests (tests/apps/stability_test.cc: one flight scaled 1e-6..1e6 and moved far
# from the origin, through layout generation, the ray mesh, the tiling check and
# the renderer) and writes their measurements, with the machine, between the
# markers of docs/stability.md (or prints them with --print).
set -euo pipefail
cd "$(dirname "$0")/.."
page=docs/stability.md
scripts/build-release.sh apps_tests
lines=$(build/tests/apps_tests --gtest_filter='Stability.*' | sed -n 's/^stability: //p')
if [ -z "$lines" ]; then
  echo "stability.sh: the Stability tests printed no measurement" >&2
  exit 1
fi
table=$(
  echo "Measured $(date -u +%Y-%m-%d) on $(uname -n) ($(lscpu | sed -n 's/^Model name: *//p')," \
    "$(nproc) cores) by \`scripts/stability.sh\`."
  echo
  echo "| transition | placement | scale | distance from the origin [m] | PSNR [dB] | covered | largest difference to metres [8-bit levels] |"
  echo "| --- | --- | --- | --- | --- | --- | --- |"
  echo "$lines" | sed -E 's/^([a-z]+) ([a-z_]+) scale=([^ ]+) offset_m=([^ ]+) psnr_db=([^ ]+) covered=([^ ]+) max_difference_levels=([^ ]+)$/| \1 | \2 | \3 | \4 | \5 | \6 | \7 |/'
)
if [ "${1:-}" = "--print" ]; then
  echo "$table"
  exit 0
fi
begin='<!-- scripts/stability.sh: begin -->'
end='<!-- scripts/stability.sh: end -->'
grep -qF "$begin" "$page" || { echo "stability.sh: $page has no marker $begin" >&2; exit 1; }
tmp=$(mktemp "$page.XXXXXX")
awk -v begin="$begin" -v end="$end" -v table="$table" '
  $0 == begin { print; print table; skip = 1; next }
  $0 == end { skip = 0 }
  !skip { print }' "$page" >"$tmp"
mv "$tmp" "$page"
echo "stability.sh: wrote $page"
