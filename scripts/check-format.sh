#!/usr/bin/env bash
# Fails (exit 1) when a C++ source under version control is not formatted as
# .clang-format says; prints each file and line. With --fix, formats them in place.
# Run by scripts/test.sh (and so by .ci/run) before the build.
set -euo pipefail
cd "$(dirname "$0")/.."
format=$(command -v clang-format-14 || command -v clang-format || true)
if [ -z "$format" ]; then
  echo "check-format: clang-format not found (scripts/install-deps.sh installs it)" >&2
  exit 1
fi
mapfile -t files < <(git ls-files '*.cc' '*.h')
if [ "${1:-}" = "--fix" ]; then
  "$format" -i "${files[@]}"
  exit 0
fi
if ! "$format" --dry-run -Werror "${files[@]}" 2>/tmp/rayspace-format.$$; then
  grep 'error:' /tmp/rayspace-format.$$ | sed 's/: error: code should be clang-formatted.*//' |
    sort -u | head -50 >&2
  echo "check-format: $(grep -c 'error:' /tmp/rayspace-format.$$) lines differ from" \
    ".clang-format; scripts/check-format.sh --fix formats them" >&2
  rm -f /tmp/rayspace-format.$$
  exit 1
fi
rm -f /tmp/rayspace-format.$$
