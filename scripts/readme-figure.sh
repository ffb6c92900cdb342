#!/usr/bin/env bash
# Regenerates the README's picture, docs/figures/demo_panorama.png: `rayspace demo` on its
# built-in default, its panorama scaled to 960 px wide (oiiotool, from openimageio-tools).
set -euo pipefail
cd "$(dirname "$0")/.."
rayspace=${RAYSPACE:-build/cli/rayspace}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$rayspace" demo -o "$work/demo" -q
mkdir -p docs/figures
oiiotool "$work/demo/panorama.png" --resize 960x0 --ch R,G,B -o docs/figures/demo_panorama.png
echo "readme-figure: wrote docs/figures/demo_panorama.png" >&2
