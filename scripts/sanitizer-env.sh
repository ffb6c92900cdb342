# Sourced by scripts/sanitize.sh and scripts/fuzz.sh: sanitizer run-time options.
# Leaks are errors; scripts/lsan.supp lists the third-party allocations that
# live until exit by design.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export ASAN_OPTIONS="detect_leaks=1:detect_stack_use_after_return=0:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$root/scripts/lsan.supp:print_suppressions=0"
