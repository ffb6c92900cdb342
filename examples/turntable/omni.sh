#!/bin/sh
# Figure 11c: an omni-perspective image of the teapot, every side once, from a
# 36-view turntable (640 x 480 views); rendered with the ray-traced truth of the
# same rays, the accuracy report and the layout map. Writes only into OUT
# (default out/examples/omni; the sequence folder must be new). Run with
# `rayspace` on the PATH; prints the PSNR, the Table 2 violations, the seams and
# the azimuth span of the view directions.
set -eu
out=${1:-out/examples/omni}
rayspace synth turntable --scene teapot --frames 36 -o "$out/teapot"
rayspace layout omni "$out/teapot/views.json" -o "$out/omni.json" 2> "$out/omni_summary.json"
rayspace render "$out/omni.json" -o "$out/omni.png" --layout-map "$out/omni_map.png" \
  --ground-truth "$out/omni_truth.png" --report "$out/omni_report.json" --fail-on-violations -q
python3 - "$out/omni_report.json" "$out/omni_summary.json" <<'PY'
import json, sys
report, summary = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
print("PSNR against the ray tracer: %.2f dB" % report["accuracy"]["psnr_db"])
print("Table 2 violations:", report["tiling"]["violation_count"])
print("seams:", report["tiling"].get("seams"))
print("view directions span %.1f degrees of azimuth" % summary["direction_azimuth_span_deg"])
PY
