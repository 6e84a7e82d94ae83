#!/usr/bin/env bash
# Fuzzes every loader (fuzz/: scene folders, each mesh format, URDF, cuboids.json, cloud.ply, occupancy.bt,
# model checkpoints, rollout datasets, eval results) with libFuzzer under ASan + UBSan, in the
# debug-sanitize build (clang). Each target starts from the seed corpus wts_fuzz_seeds writes with the
# project's own writers and runs until it has made --runs executions or spent --time seconds, whichever comes
# first. A finding (crash, sanitizer report, an exception other than the one-line InputError / IoError,
# a hang past 10 s, memory past 4 GiB) stops that target, keeps the input under build/debug-sanitize/fuzz/
# findings/ and makes the script exit 1. One line per target at the end: executions, seconds, result.
#
#   bash scripts/fuzz.sh                            # every target, 1000000 runs or 1800 s each
#   bash scripts/fuzz.sh --runs 20000 --time 60     # a short pass
#   bash scripts/fuzz.sh --runs 0 urdf scene        # only replay the seeds and kept corpus of two targets
#   bash scripts/fuzz.sh --jobs 2                   # two targets at a time
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=1000000
TIME=1800
JOBS=1
TARGETS=()
while (($#)); do
  case "$1" in
    --runs) RUNS="$2"; shift 2 ;;
    --time) TIME="$2"; shift 2 ;;
    --jobs) JOBS="$2"; shift 2 ;;
    -*) echo "fuzz: unknown option $1 (expected --runs N, --time SECONDS, --jobs N)" >&2; exit 2 ;;
    *) TARGETS+=("$1"); shift ;;
  esac
done
ALL=(scene mesh_off mesh_obj mesh_ply mesh_stl urdf cuboids cloud occupancy checkpoint dataset results)
if ((${#TARGETS[@]} == 0)); then TARGETS=("${ALL[@]}"); fi
for t in "${TARGETS[@]}"; do
  if [[ ! " ${ALL[*]} " =~ " $t " ]]; then echo "fuzz: unknown target $t (one of ${ALL[*]})" >&2; exit 2; fi
done

BUILD=build/debug-sanitize
if [[ ! -f $BUILD/CMakeCache.txt ]]; then cmake --preset debug-sanitize >/dev/null; fi
cmake --build $BUILD --target wts_fuzz_seeds "${TARGETS[@]/#/fuzz_}"
FUZZ=$BUILD/fuzz
rm -rf "$FUZZ/seeds"
"$FUZZ/wts_fuzz_seeds" "$FUZZ/seeds" >/dev/null  # (OctoMap prints a line on stdout)
mkdir -p "$FUZZ/findings" "$FUZZ/logs"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$PWD/fuzz/lsan.supp}"  # third-party leaks, each explained
run_one() { # target -> its log; the exit status is libFuzzer's
  local t=$1
  mkdir -p "$FUZZ/corpus/$t"
  "$FUZZ/fuzz_$t" -runs="$RUNS" -max_total_time="$TIME" -timeout=10 -rss_limit_mb=4096 -close_fd_mask=1 \
    -print_final_stats=1 -artifact_prefix="$FUZZ/findings/$t-" "$FUZZ/corpus/$t" "$FUZZ/seeds/$t" \
    >"$FUZZ/logs/$t.log" 2>&1
}
status=0
pids=()
names=()
for t in "${TARGETS[@]}"; do
  run_one "$t" &
  pids+=($!)
  names+=("$t")
  while (($(jobs -rp | wc -l) >= JOBS)); do sleep 1; done
done
printf '%-12s %12s %9s  %s\n' target executions seconds result
for i in "${!pids[@]}"; do
  t=${names[$i]}
  if wait "${pids[$i]}"; then result=clean; else result="FINDING (see $FUZZ/logs/$t.log)"; status=1; fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$FUZZ/logs/$t.log" | tail -n 1)
  secs=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$FUZZ/logs/$t.log" | tail -n 1)
  printf '%-12s %12s %9s  %s\n' "$t" "${runs:--}" "${secs:--}" "$result"
done
exit $status
