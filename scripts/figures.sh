#!/usr/bin/env bash
# Renders the paper's figures with the examples in examples/figures/ (each in a folder
# of its own under a temporary directory) and writes small PNGs of them to
# docs/figures/, which the README shows. Uses build/cli/rayspace (or $RAYSPACE).
#   scripts/figures.sh                 # every figure
#   scripts/figures.sh figure10        # the scripts whose name contains figure10
set -euo pipefail
cd "$(dirname "$0")/.."
export RAYSPACE="${RAYSPACE:-$PWD/build/cli/rayspace}"
[ -x "$RAYSPACE" ] || { echo "figures: $RAYSPACE missing (scripts/demo.sh builds it)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p docs/figures
# shrink IN OUT: an RGB PNG at most 640 px wide (oiiotool, from openimageio-tools);
# transparent pixels (holes: rays no source view sees) over white, as on the page.
shrink() {
  local width resize=()
  width=$(oiiotool --info "$1" | sed -E 's/.*: *([0-9]+) x +[0-9]+.*/\1/')
  [ "$width" -gt 640 ] && resize=(--resize 640x0)
  if [ "$(oiiotool --info "$1" | grep -c '4 channel')" -gt 0 ]; then
    oiiotool "$1" --pattern constant:color=1,1,1,1 "{TOP.width}x{TOP.height}" 4 --over \
      "${resize[@]}" --ch R,G,B -o "$2"
  else
    oiiotool "$1" "${resize[@]}" --ch R,G,B -o "$2"
  fi
}
for script in examples/figures/figure*.sh; do
  name=$(basename "$script" .sh)
  [[ -n "${1:-}" && "$name" != *"$1"* ]] && continue
  echo "figures: $name" >&2
  "$script" "$work/$name"
  for image in "$work/$name"/*.png; do
    base=$(basename "$image" .png)
    [ "$base" = truth ] && continue
    shrink "$image" "docs/figures/${name}_${base}.png"
  done
done
echo "figures: wrote docs/figures/" >&2
