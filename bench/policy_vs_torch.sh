#!/usr/bin/env bash
# The behaviour-cloning policy network (paper size, float32, one thread), ours (bench_policy) against
# PyTorch (torch_policy_bench.py), on the same synthetic sequence, one after the other; prints both JSON
# lines and the ratios torch / ours for (a) a training step on one sequence of T steps (forward + BPTT +
# Adam), (b) the sequence forward alone and (c) one deployment step (Act: one cloud -> action, the LSTM state
# carried), with (c) against the 33 ms of a 30 Hz control loop.
#
#   bench/policy_vs_torch.sh [--build DIR] [--reps N] [--steps T] [--points N]
#
# DIR is a configured build folder with bench_policy built (default build/default):
#   cmake --build DIR --target bench_policy
# Needs Debian's python3-torch (/usr/bin/python3). Ratios are given for the median wall time and for the
# median process CPU time: on a shared machine the CPU time is the steadier of the two.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="$repo/build/default"
reps=20
steps=10
points=1024
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --points) points=$2; shift 2 ;;
    *) echo "policy_vs_torch.sh: unknown argument '$1' (expected --build DIR --reps N --steps T --points N)" >&2
       exit 2 ;;
  esac
done
ours_exe="$build/bench/bench_policy"
if [[ ! -x "$ours_exe" ]]; then
  echo "policy_vs_torch.sh: $ours_exe not found (cmake --build $build --target bench_policy)" >&2
  exit 2
fi
if ! /usr/bin/python3 -c "import torch" 2>/dev/null; then
  echo "policy_vs_torch.sh: /usr/bin/python3 cannot import torch (apt-get install python3-torch)" >&2
  exit 2
fi

ours=$("$ours_exe" --reps="$reps" --steps="$steps" --points="$points")
torch=$(/usr/bin/python3 "$repo/bench/torch_policy_bench.py" --reps "$reps" --steps "$steps" --points "$points")
echo "ours:  $ours"
echo "torch: $torch"
/usr/bin/python3 - "$ours" "$torch" <<'PY'
import json, sys
ours, torch = json.loads(sys.argv[1]), json.loads(sys.argv[2])
seq = ours["sequence"]
print(f"policy network, {ours['parameters']} parameters (torch {torch['parameters']}), 1 thread each, "
      f"sequence of {seq['steps']} steps x {seq['points']} points, torch {torch['torch_version']} "
      f"(BLAS {torch['blas']}); our float products built for "
      f"{ours.get('products_target') or 'the compiler default'} (cmake/WtsArch.cmake)")
for key, what in (("train_ms", "(a) train step: one sequence, fwd + BPTT + Adam"),
                  ("forward_ms", "(b) sequence forward"),
                  ("act_ms", "(c) act: one cloud -> action, state carried")):
    o, t = ours[key], torch[key]
    print(f"{what}: ours {o['median']:.2f} ms (p90 {o['p90']:.2f}, cpu {o['cpu_median']:.2f}), "
          f"torch {t['median']:.2f} ms (p90 {t['p90']:.2f}, cpu {t['cpu_median']:.2f}); "
          f"torch/ours wall {t['median'] / o['median']:.2f}x, cpu {t['cpu_median'] / o['cpu_median']:.2f}x")
o, t = ours["act_ms"], torch["act_ms"]
print(f"act against 33.3 ms (30 Hz): ours {o['median'] / 33.33:.2f} of the budget, torch {t['median'] / 33.33:.2f}")
PY
