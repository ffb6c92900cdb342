#!/usr/bin/env bash
# The one build every script shares: installs what is missing, configures the
# Release build in build/ (the configuration scripts/test.sh uses, so all of them
# share one build) and builds the targets given (all targets without any).
#
#   scripts/build-release.sh rayspace            # the CLI
#   scripts/build-release.sh rayspace tiler_bench
#   scripts/build-release.sh --demo rayspace     # and runs `rayspace demo` into
#                                                # out/demo if it has not run
set -euo pipefail
cd "$(dirname "$0")/.."
demo=0
if [ "${1:-}" = "--demo" ]; then
  demo=1
  shift
fi
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DRAYSPACE_WERROR=ON >/dev/null
if [ $# -gt 0 ]; then
  targets=()
  for target in "$@"; do targets+=(--target "$target"); done
  cmake --build build -j "$(nproc)" "${targets[@]}"
else
  cmake --build build -j "$(nproc)"
fi
if [ "$demo" = 1 ] && [ ! -f out/demo/layout.json ]; then
  build/cli/rayspace demo -q -o out/demo
fi
