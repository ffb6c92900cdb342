#!/bin/sh
# Renders the layouts of this folder straight from their 3D models (no sequence,
# no synth step) into OUT (default out/models under the current directory):
# the image, the layout map (GLC types) and the report of each.
#   examples/models/render.sh [OUT]       (RAYSPACE=path/to/rayspace to pick a binary)
set -eu
here=$(dirname "$0")
out=${1:-out/models}
rayspace=${RAYSPACE:-rayspace}
mkdir -p "$out"
for name in teapot_two_cameras plaza_xslit; do
  "$rayspace" render "$here/$name.json" -o "$out/$name.png" \
    --layout-map "$out/${name}_map.png" --report "$out/$name.json" -q
  echo "$out/$name.png"
done
