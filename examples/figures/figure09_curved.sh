#!/usr/bin/env bash
# Figure 9: curved building outlines, as in Escher's prints, from a straight nadir
# flight over the built-in city: one cross-slit strip (rays through the flight line
# and through a second, across-track line beyond the ground), so that the outlines
# of the buildings bend while the streets on the ground stay straight.
#   examples/figures/figure09_curved.sh [OUT]         (default out/figure09_curved)
# Writes OUT/flight/ (24 views), OUT/curved.json, OUT/curved.png, OUT/map.png,
# OUT/truth.png (the same rays ray traced) and OUT/report.json (its accuracy).
source "$(dirname "$0")/common.sh"
rs synth flight -o "$out/flight" --frames 24 --from -60 0 --to 60 0 --width 480 --height 360
rs layout strip "$out/flight/views.json" -o "$out/curved.json" --kind xslit
render_with_truth curved
