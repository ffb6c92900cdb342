#!/usr/bin/env bash
# Figure 11c: an omni-perspective image of the teapot, every side once, from a 36-view
# turntable (640 x 480): `layout omni` lays a strip of every view side by side over
# several two-plane frames, continuous across the frames' seams.
#   examples/figures/figure11c_omni.sh [OUT]              (default out/figure11c_omni)
# Writes OUT/teapot/ (36 views), OUT/omni.json, OUT/omni.png, OUT/map.png,
# OUT/truth.png (the same rays ray traced), OUT/report.json (its accuracy) and
# OUT/layout.json (what `layout omni` chose: frames, azimuth span of the views).
source "$(dirname "$0")/common.sh"
rs synth turntable --scene teapot --frames 36 -o "$out/teapot"
"$rayspace" layout omni "$out/teapot/views.json" -o "$out/omni.json" 2>"$out/layout.json"
render_with_truth omni
