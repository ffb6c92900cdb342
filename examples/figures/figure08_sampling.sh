#!/usr/bin/env bash
# Figure 8: sampling planes on a neocubist figure. The head is seen from view 2 of a
# 36-view turntable (70 degrees from the profile) as a virtual camera at that view's
# pose, so its rays are looked up in the light field, not copied; body and tail are
# views 9 and 16 as in Figure 1, blended at 20 px seams. With 16 px cells the
# uniform (s,t,u,v) interpolation inside the head's and the seams' triangles
# stretches the scene unevenly; `"sampling_planes": true` (the layout's field, as
# `render --sampling-planes`) fits a sampling depth per vertex and keeps the weights
# in the ray-looked-up regions where they reduce the within-triangle distortion.
#   examples/figures/figure08_sampling.sh [OUT]  (default out/figure08_sampling)
# Writes OUT/figure/ (36 views), OUT/before.json and OUT/after.json (the layouts),
# OUT/before.png and OUT/after.png, and in OUT/truth/ the ray-traced truth of each
# image's own rays and the reports (accuracy and the "sampling_planes" section).
source "$(dirname "$0")/common.sh"
rs synth turntable --scene figure --frames 36 --width 480 --height 360 --fov 28 -o "$out/figure"
python3 - "$repo_dir/examples/turntable/neocubist.json" "$out" <<'PY'
import json, sys
source, out = sys.argv[1:3]
layout = json.load(open(source))
views = json.load(open(out + "/figure/views.json"))["views"]
head_view = next(view for view in views if view["id"] == "000002")
layout["sequence"] = "figure/views.json"
layout["mesh"]["cell_px"] = 16
head = next(fragment for fragment in layout["fragments"] if fragment["name"] == "head")
head["source"] = {"camera": {key: head_view[key]
                             for key in ("width", "height", "intrinsics", "world_from_cam")}}
layout["comment"] = ("Figure 8: the neocubist figure of examples/turntable/neocubist.json with "
                     "the head as a virtual camera at view 2's pose (looked up, not copied) "
                     "and 16 px cells")
json.dump(layout, open(out + "/before.json", "w"), indent=2)
layout["sampling_planes"] = True
json.dump(layout, open(out + "/after.json", "w"), indent=2)
PY
mkdir -p "$out/truth"
for version in before after; do
  rs render "$out/$version.json" -o "$out/$version.png" --ground-truth "$out/truth/$version.png" \
    --report "$out/truth/$version.json" --fail-on-violations
done
python3 - "$out/truth" "$name" <<'PY'
import json, sys
folder, name = sys.argv[1:3]
before, after = (json.load(open("%s/%s.json" % (folder, v))) for v in ("before", "after"))
planes = after["sampling_planes"]
def db(report, region=None):
    accuracy = report["accuracy"] if region is None else report["accuracy"]["regions"][region]
    return accuracy["psnr_db"]
print("%s: within-triangle distortion (mean log max/min scale) %.4f -> %.4f, mean max/min - 1 "
      "%.3f -> %.3f; %d of %d ray-looked-up regions applied; PSNR %.2f -> %.2f dB (all), "
      "%.2f -> %.2f dB (ray-looked-up)" % (
          name, planes["within_triangle_log_mean_before"], planes["within_triangle_log_mean_after"],
          planes["within_triangle_mean_before"], planes["within_triangle_mean_after"],
          planes["applied_regions"], planes["region_count"], db(before), db(after),
          db(before, "ray_lookup"), db(after, "ray_lookup")), file=sys.stderr)
for region in planes["regions"]:
    print("  region %s px: %s; log distortion %.4f -> %.4f (fitted %.4f)" % (
        region["bounds_px"], region["why"], region["within_triangle_log_mean_before"],
        region["within_triangle_log_mean_after"], region["within_triangle_log_mean_fitted"]),
          file=sys.stderr)
PY
echo "$name: wrote $out/before.png and $out/after.png" >&2
