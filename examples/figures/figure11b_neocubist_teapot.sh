#!/usr/bin/env bash
# Figure 11b: the teapot's spout and handle fused into one image: the profile view 9
# of a 36-view turntable (640 x 480), the spout seen from view 5 (turned towards it)
# and the handle from view 13, each moved by whole pixels to where the profile view
# has it and blended by Algorithm 1 (`layout neocubist`).
#   examples/figures/figure11b_neocubist_teapot.sh [OUT]  (default out/figure11b_neocubist_teapot)
# Writes OUT/teapot/ (36 views), OUT/neocubist.json, OUT/neocubist.png, OUT/map.png,
# OUT/truth.png (the same rays ray traced) and OUT/report.json (its accuracy).
source "$(dirname "$0")/common.sh"
rs synth turntable --scene teapot --frames 36 -o "$out/teapot"
rs layout neocubist "$out/teapot/views.json" -o "$out/neocubist.json" --base 000009 \
  --region spout=000005:150,150,300,300 --region handle=000013:370,150,500,300
render_with_truth neocubist
