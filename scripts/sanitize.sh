#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (the debug-sanitize preset:
# clang, -O1, undefined behaviour fatal, leaks reported), then every fuzz target replayed once over its seed
# corpus (scripts/fuzz.sh --runs 0: the targets build and the project's own files load cleanly). Exit 0 only
# when the build, every test and every replay are clean. CI runs it after the default build's tests.
#
#   bash scripts/sanitize.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
cmake --preset debug-sanitize
cmake --build --preset debug-sanitize
ctest --preset debug-sanitize
bash scripts/fuzz.sh --runs 0
