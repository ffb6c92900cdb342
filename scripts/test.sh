#!/usr/bin/env bash
# Installs what is missing, checks the formatting, builds (Release) and runs the whole
# test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/check-format.sh
scripts/build-release.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
