#!/usr/bin/env bash
# Figure 1 (and 8): a neocubist image of the built-in figure on a turntable. The head
# from view 2 (nearly facing the camera), the body in profile (view 9) and the tail
# from behind (view 16), side by side above a profile base; Algorithm 1 blends the
# 20 px overlaps (examples/turntable/neocubist.json).
#   examples/figures/figure01_neocubism.sh [OUT]      (default out/figure01_neocubism)
# Writes OUT/figure/ (36 views), OUT/neocubism.json, OUT/neocubism.png, OUT/map.png.
source "$(dirname "$0")/common.sh"
rs synth turntable --scene figure --frames 36 --width 480 --height 360 --fov 28 -o "$out/figure"
copy_json "$repo_dir/examples/turntable/neocubist.json" "$out/neocubism.json" sequence \
  figure/views.json
rs render "$out/neocubism.json" -o "$out/neocubism.png" --layout-map "$out/map.png" \
  --report "$out/report.json" --fail-on-violations
echo "$name: wrote $out/neocubism.png and $out/map.png" >&2
