#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer (leaks on) build with clang in
# build-asan/: libraries, the rayspace binary, the test suite and the fuzzers
# (libraries also carry libFuzzer coverage, so one build serves both). Then runs
# ctest there; arguments go to ctest (e.g. -R calib, or -L io). With --ci it
# runs the subset CI runs (docs/reliability.md).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
ci_subset=0
if [ "${1:-}" = "--ci" ]; then
  ci_subset=1
  shift
fi
# shellcheck source=scripts/sanitizer-env.sh
source scripts/sanitizer-env.sh
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
sanitize="-fsanitize=address,undefined -fno-sanitize-recover=undefined"
# -gline-tables-only: file:line in sanitizer reports without full debug info,
# which makes the build markedly slower on two cores.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS="-O1 -gline-tables-only -fno-omit-frame-pointer $sanitize -fsanitize=fuzzer-no-link" \
  -DCMAKE_EXE_LINKER_FLAGS="$sanitize" -DRAYSPACE_BUILD_BENCHMARKS=OFF \
  -DRAYSPACE_BUILD_FUZZERS=ON "${launcher[@]}" >/dev/null
cmake --build build-asan -j "$(nproc)"
if [ "$ci_subset" = 1 ]; then
  # Everything but the end-to-end demo and the ray-traced scene renders, which
  # take several minutes each under ASan on 2 cores (they run in scripts/test.sh).
  set -- -E '^(DemoTest|DemoEstimatedTest|E2e|RenderViewTest|BuiltinScenes)' "$@"
fi
ctest --test-dir build-asan --output-on-failure -j "$(nproc)" "$@"
