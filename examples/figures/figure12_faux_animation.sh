#!/usr/bin/env bash
# Figure 12: a faux animation of the built-in figure on a turntable: the head turns
# from view 4 to view 14 and back while the hind quarters swing between views 6 and
# 12 half a loop out of step, and the body keeps view 9
# (examples/turntable/faux_base.json, faux_animation.json).
#   examples/figures/figure12_faux_animation.sh [OUT] (default out/figure12_faux_animation)
# Writes OUT/figure/ (36 views), OUT/frames/frame_NNNN.png, OUT/faux.mp4 (H.264) and
# OUT/sheet.png (every frame as a thumbnail).
source "$(dirname "$0")/common.sh"
rs synth turntable --scene figure --frames 36 --width 480 --height 360 --fov 28 -o "$out/figure"
copy_json "$repo_dir/examples/turntable/faux_base.json" "$out/faux_base.json" sequence \
  figure/views.json
copy_json "$repo_dir/examples/turntable/faux_animation.json" "$out/faux_animation.json" layout \
  faux_base.json
rs animate "$out/faux_animation.json" -o "$out/frames" --video "$out/faux.mp4" \
  --contact-sheet "$out/sheet.png"
echo "$name: wrote $out/frames/, $out/faux.mp4 and $out/sheet.png" >&2
