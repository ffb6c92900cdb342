#!/usr/bin/env bash
# Installs what is missing, builds (Release) and runs the main job on its built-in
# default: `rayspace demo`, a multiperspective panorama of a virtual flight over
# the procedural city, written to out/demo.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build-release.sh rayspace
build/cli/rayspace demo -o out/demo "$@"
