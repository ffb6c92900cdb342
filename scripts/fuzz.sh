#!/usr/bin/env bash
# Runs every libFuzzer harness of build-asan/ (scripts/sanitize.sh builds them):
# first each committed regression input (fuzz/regressions/NAME/), then fuzzing
# for FUZZ_SECONDS (default 60) per harness from the seed corpus fuzz/corpus/NAME
# plus what earlier runs found (build-asan/fuzz-corpus/NAME). Stops at the first
# finding and names the input it saved (build-asan/fuzz-artifacts/).
# FUZZ_SEED fixes libFuzzer's random seed (CI sets 1, so that a run can be
# repeated exactly; unset or 0 draws a new seed each run).
# Arguments: harness names to run (default: all).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/sanitizer-env.sh
source scripts/sanitizer-env.sh
seconds="${FUZZ_SECONDS:-60}"
seed="${FUZZ_SEED:-0}"
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for seeds in fuzz/corpus/*/; do names+=("$(basename "$seeds")"); done
fi
mkdir -p build-asan/fuzz-artifacts
for name in "${names[@]}"; do
  fuzzer="build-asan/fuzz/${name}_fuzzer"
  if [ ! -x "$fuzzer" ]; then
    echo "fuzz: $fuzzer is missing (run scripts/sanitize.sh first)" >&2
    exit 1
  fi
  regressions=(fuzz/regressions/"$name"/*)
  if [ -e "${regressions[0]}" ]; then
    "$fuzzer" -rss_limit_mb=4096 -timeout=30 "${regressions[@]}" >/dev/null 2>build-asan/fuzz-artifacts/"$name".log ||
      { cat build-asan/fuzz-artifacts/"$name".log >&2; echo "fuzz: $name: a regression input fails" >&2; exit 1; }
  fi
  mkdir -p build-asan/fuzz-corpus/"$name"
  echo "fuzz: $name for ${seconds} s"
  if ! "$fuzzer" -max_total_time="$seconds" -seed="$seed" -timeout=30 -rss_limit_mb=4096 -max_len=16384 \
      -print_final_stats=1 -artifact_prefix=build-asan/fuzz-artifacts/"$name"- \
      build-asan/fuzz-corpus/"$name" fuzz/corpus/"$name" \
      >build-asan/fuzz-artifacts/"$name".log 2>&1; then
    tail -n 60 build-asan/fuzz-artifacts/"$name".log >&2
    echo "fuzz: $name found a problem; the input is in build-asan/fuzz-artifacts/$name-*" >&2
    exit 1
  fi
  grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' build-asan/fuzz-artifacts/"$name".log |
    tr '\n' ' ' | sed "s/^/fuzz: $name: /;s/\$/\n/"
done
echo "fuzz: ${#names[@]} harnesses clean"
