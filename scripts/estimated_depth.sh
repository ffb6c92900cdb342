#!/usr/bin/env bash
# Renders with depth estimated from the images (docs/lightfield.md, docs/depth.md)
# against the same renders with the ray-traced depth maps and with the plane, and
# prints the PSNR against the ray tracer of each: all covered pixels and the
# ray-looked-up ones (the pixels the light field resamples). Names the machine first.
#   1. `rayspace demo --depth estimated`: the built-in 31-view city flight.
#   2. The built-in figure on a 36-view turntable (480x360), `rayspace depth` on it,
#      and the neocubist layout of examples/turntable/neocubist.json.
# Estimated depth is rendered with the views' consensus (the default) and with the
# nearest hit ("consensus_views": 0).
#   scripts/estimated_depth.sh [OUT]      (default out/estimated_depth; new or empty)
set -euo pipefail
repo_dir="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-out/estimated_depth}"
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "estimated_depth.sh: $out: directory is not empty" >&2
  exit 2
fi
mkdir -p "$out"
rayspace="${RAYSPACE:-$repo_dir/build/cli/rayspace}"
[ -x "$rayspace" ] || { echo "estimated_depth.sh: no $rayspace (build it, or set RAYSPACE)" >&2; exit 2; }
echo "machine: $(uname -n), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores," \
  "load average $(cut -d' ' -f1-3 /proc/loadavg)"

"$rayspace" demo --depth estimated -q -o "$out/demo"
# The demo's estimated-depth layout again with the nearest hit instead of the consensus.
python3 - "$out/demo/layout.json" "$out/demo/layout_nearest_hit.json" <<'PY'
import json, sys
layout = json.load(open(sys.argv[1]))
layout["radiance"]["consensus_views"] = 0
json.dump(layout, open(sys.argv[2], "w"), indent=2)
PY
"$rayspace" render "$out/demo/layout_nearest_hit.json" -o "$out/demo/panorama_nearest_hit.png" \
  --ground-truth "$out/demo/truth_nearest_hit.png" --report "$out/demo/report_nearest_hit.json" -q
python3 - "$out/demo/report.json" "$out/demo/report_nearest_hit.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
e = r["depth_estimate"]
print("demo flight, transition bands: estimated depth %.2f dB, ray-traced depth %.2f dB, "
      "plane %.2f dB; all pixels %.2f / %.2f / %.2f dB" %
      (r["psnr_db"], r["psnr_db_ray_traced_depth"], r["psnr_db_plane_proxy"],
       r["psnr_db_all_pixels"], r["psnr_db_ray_traced_depth_all_pixels"],
       r["psnr_db_plane_proxy_all_pixels"]))
nearest = json.load(open(sys.argv[2]))["accuracy"]["regions"]["ray_lookup"]["psnr_db"]
print("demo flight, transition bands with the nearest hit (consensus_views 0): %.2f dB" % nearest)
print("demo flight, estimate: coverage %.3f, median error %.2f %%, p90 %.2f %%; depth stage %.1f s"
      % (e["coverage"], 100 * e["median_relative_error"], 100 * e["p90_relative_error"],
         r["timings_s"]["depth_estimate_s"]))
PY

"$rayspace" synth turntable --scene figure --frames 36 --width 480 --height 360 --fov 28 \
  -o "$out/figure" -q
"$rayspace" depth "$out/figure/views.json" -o "$out/figure_depth" -q
# name:sequence:proxy:consensus_views (the nearest hit: 0).
for case in estimated:figure_depth/views.json:depth_maps:6 \
  estimated_nearest_hit:figure_depth/views.json:depth_maps:0 \
  ray_traced:figure/views.json:depth_maps:6 plane:figure/views.json:plane:6; do
  IFS=: read -r name sequence proxy consensus <<<"$case"
  python3 - "$repo_dir/examples/turntable/neocubist.json" "$out/neocubist_$name.json" \
    "$sequence" "$proxy" "$consensus" <<'PY'
import json, sys
layout = json.load(open(sys.argv[1]))
layout["sequence"], layout["radiance"]["proxy"] = sys.argv[3], sys.argv[4]
layout["radiance"]["consensus_views"] = int(sys.argv[5])
json.dump(layout, open(sys.argv[2], "w"), indent=2)
PY
  "$rayspace" render "$out/neocubist_$name.json" -o "$out/neocubist_$name.png" \
    --ground-truth "$out/truth_$name.png" --report "$out/report_$name.json" -q
  python3 - "$out/report_$name.json" "$name" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))["accuracy"]
print("turntable neocubist, %s: ray-looked-up pixels %.2f dB, all pixels %.2f dB" %
      (sys.argv[2], a["regions"]["ray_lookup"]["psnr_db"], a["psnr_db"]))
PY
done
