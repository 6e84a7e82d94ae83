#!/usr/bin/env bash
# The `graph` affordance model (paper preset, float32), ours (bench_learning) against PyTorch
# (torch_graph_bench.py), on the same synthetic scenes and thread count, one after the other; prints both
# JSON lines and the ratios torch / ours for (a) deployment (cached encoding, one Score with d logit / d K)
# and (b) a training step (4 scenes x 8 configurations, forward + backward + Adam).
#
#   bench/learning_vs_torch.sh [--build DIR] [--threads N] [--reps N] [--scene FILE]
#
# DIR is a configured build folder with bench_learning built (default build/default):
#   cmake --build DIR --target bench_learning
# Needs Debian's python3-torch (/usr/bin/python3). Ratios are given for the median wall time and for the
# median process CPU time: on a shared machine the CPU time is the steadier of the two.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="$repo/build/default"
threads=1
reps=50
scene=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --reps) reps=$2; shift 2 ;;
    --scene) scene=(--scene "$2"); shift 2 ;;
    *) echo "learning_vs_torch.sh: unknown argument '$1' (expected --build DIR --threads N --reps N --scene FILE)" >&2
       exit 2 ;;
  esac
done
ours_exe="$build/bench/bench_learning"
if [[ ! -x "$ours_exe" ]]; then
  echo "learning_vs_torch.sh: $ours_exe not found (cmake --build $build --target bench_learning)" >&2
  exit 2
fi
if ! /usr/bin/python3 -c "import torch" 2>/dev/null; then
  echo "learning_vs_torch.sh: /usr/bin/python3 cannot import torch (apt-get install python3-torch)" >&2
  exit 2
fi
scene_eq=()
if [[ ${#scene[@]} -gt 0 ]]; then scene_eq=("--scene=${scene[1]}"); fi

ours=$("$ours_exe" --threads="$threads" --reps="$reps" "${scene_eq[@]}")
torch=$(/usr/bin/python3 "$repo/bench/torch_graph_bench.py" --threads "$threads" --reps "$reps" "${scene[@]}")
echo "ours:  $ours"
echo "torch: $torch"
/usr/bin/python3 - "$ours" "$torch" <<'EOF'
import json, sys
ours, torch = json.loads(sys.argv[1]), json.loads(sys.argv[2])
print(f"graph model, preset {ours['preset']}, {ours['threads']} thread(s) (torch {torch['threads']}), "
      f"scene {ours['scene']['target_points']} target + {ours['scene']['obstacle_points']} obstacle points, "
      f"torch {torch['torch_version']}; our float products built for "
      f"{ours.get('products_target') or 'the compiler default'} (cmake/WtsArch.cmake)")
for key, what in (("deploy_ms", "(a) deploy: Score + d logit/dK, encoding cached"),
                  ("train_ms", "(b) train step: 32 samples (4 scenes x 8), fwd + bwd + Adam")):
    o, t = ours[key], torch[key]
    print(f"{what}: ours {o['median']:.3f} ms (p90 {o['p90']:.3f}, cpu {o['cpu_median']:.3f}), "
          f"torch {t['median']:.3f} ms (p90 {t['p90']:.3f}, cpu {t['cpu_median']:.3f}); "
          f"torch/ours wall {t['median'] / o['median']:.2f}x, cpu {t['cpu_median'] / o['cpu_median']:.2f}x")
EOF
