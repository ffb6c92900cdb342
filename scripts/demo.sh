#!/usr/bin/env bash
# Installs what is missing, builds (Release) and runs the main job on its built-in
# default: `rayspace demo`, a multiperspective panorama of a virtual flight over
# the procedural city, written to out/demo.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
# Same configuration as scripts/test.sh, so the two commands share one build.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DRAYSPACE_WERROR=ON >/dev/null
cmake --build build -j "$(nproc)" --target rayspace
build/cli/rayspace demo -o out/demo "$@"
