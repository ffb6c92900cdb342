#!/bin/sh
# Figure 11b: the teapot's spout and handle fused into one image: the profile
# view 9 of a 36-view turntable (640 x 480), the spout seen from view 5 (turned
# towards it) and the handle from view 13, each moved by whole pixels to where
# the profile view has it and blended over 16 px. Writes only into OUT (default
# out/examples/neocubist_teapot; the sequence folder must be new). Run with
# `rayspace` on the PATH; prints the PSNR against the ray tracer.
set -eu
out=${1:-out/examples/neocubist_teapot}
rayspace synth turntable --scene teapot --frames 36 -o "$out/teapot"
rayspace layout neocubist "$out/teapot/views.json" -o "$out/neocubist.json" --base 000009 \
  --region spout=000005:150,150,300,300 --region handle=000013:370,150,500,300
rayspace render "$out/neocubist.json" -o "$out/neocubist.png" --layout-map "$out/neocubist_map.png" \
  --ground-truth "$out/neocubist_truth.png" --report "$out/neocubist_report.json" \
  --fail-on-violations -q
python3 -c 'import json, sys; r = json.load(open(sys.argv[1])); print("PSNR against the ray tracer: %.2f dB, Table 2 violations: %d" % (r["accuracy"]["psnr_db"], r["tiling"]["violation_count"]))' "$out/neocubist_report.json"
