# Sourced by the figure scripts in this folder. Each script takes one argument, its
# output folder (default out/<script name>), which must be new or empty: the script
# makes its own sequence inside it, so no two examples share or overwrite files.
# The rayspace binary: $RAYSPACE, else build/cli/rayspace of this checkout, else PATH.
set -euo pipefail
examples_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo_dir="$(cd "$examples_dir/../.." && pwd)"
name="$(basename "$0" .sh)"
out="${1:-out/$name}"
if [ -n "${RAYSPACE:-}" ]; then
  rayspace="$RAYSPACE"
elif [ -x "$repo_dir/build/cli/rayspace" ]; then
  rayspace="$repo_dir/build/cli/rayspace"
else
  rayspace="$(command -v rayspace || true)"
fi
if [ -z "$rayspace" ]; then
  echo "$name: no rayspace binary (build it, or set RAYSPACE)" >&2
  exit 2
fi
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "$name: $out: directory is not empty (each example writes into a folder of its own)" >&2
  exit 2
fi
mkdir -p "$out"
rs() { "$rayspace" "$@" -q; }

# copy_json FROM TO KEY VALUE: the example file FROM written to TO with its field KEY
# set to VALUE (a layout's "sequence", an animation spec's "layout": paths relative
# to TO's folder, as those files name them).
copy_json() {
  python3 - "$@" <<'PY'
import json, sys
source, target, key, value = sys.argv[1:5]
document = json.load(open(source))
document[key] = value
json.dump(document, open(target, "w"), indent=2)
PY
}

# render_with_truth NAME: renders OUT/NAME.json into OUT/NAME.png with its layout map
# (OUT/map.png), the ray-traced truth of the same rays (OUT/truth.png) and the
# accuracy report (OUT/report.json); fails on any Table 2 violation; prints the
# PSNR of all covered pixels and of the ray-looked-up (resampled) ones.
render_with_truth() {
  rs render "$out/$1.json" -o "$out/$1.png" --layout-map "$out/map.png" \
    --ground-truth "$out/truth.png" --report "$out/report.json" --fail-on-violations
  python3 - "$out/report.json" "$name" <<'PY'
import json, sys
report, name = json.load(open(sys.argv[1])), sys.argv[2]
accuracy = report["accuracy"]
def db(region):
    return "n/a" if region["psnr_db"] is None else "%.2f dB" % region["psnr_db"]
print("%s: PSNR against the ray tracer: %s (all pixels), %s (ray-looked-up pixels); "
      "%d Table 2 violations" % (name, db(accuracy), db(accuracy["regions"]["ray_lookup"]),
                                report["tiling"]["violation_count"]), file=sys.stderr)
PY
  echo "$name: wrote $out/$1.png and $out/map.png" >&2
}
