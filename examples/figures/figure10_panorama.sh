#!/usr/bin/env bash
# Figure 10: a multiperspective panorama of a flight over the built-in city, and its
# layout map (pinholes blue, cross-slits red, pushbrooms green). Key views every
# few frames, explicit pushbroom strips between them (`layout panorama
# --transition pushbroom`), blended with the keys by Algorithm 1.
#   examples/figures/figure10_panorama.sh [OUT]       (default out/figure10_panorama)
# Writes OUT/flight/ (30 views), OUT/panorama.json, OUT/panorama.png, OUT/map.png,
# OUT/truth.png (the same rays ray traced) and OUT/report.json (its accuracy).
source "$(dirname "$0")/common.sh"
rs synth flight -o "$out/flight" --frames 30 --from -90 0 --to 90 0 --width 480 --height 360
rs layout panorama "$out/flight/views.json" -o "$out/panorama.json" --transition pushbroom
render_with_truth panorama
