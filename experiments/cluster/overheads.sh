#!/usr/bin/env bash
# What running on MPI processes costs, and what a paper-scale Table 2 would cost on a cluster, measured on
# this machine (docs/cluster.md quotes its output):
#   - per-unit times of one process with one thread: an env-2 training scene collected (10 rollouts), a
#     Naive and an Ours evaluation episode (the median of EPISODES), a training epoch per scene for the small
#     and the paper preset;
#   - the MPI overheads on NP processes: start-up (mpirun of a 1-episode eval against the plain process),
#     the merge of the blocks (eval of EPISODES episodes: EPISODES blocks), the wait for the slowest rank
#     (the imbalance), and the gradient gather per training step for both presets;
#   - the model: the paper's Table 2 work (below) over 16, 64 and 256 processes.
#   experiments/cluster/overheads.sh [OUT=out/overheads] [EPISODES=40] [NP=2]
#     environment: WTS=build/default/experiments/wts, MPIRUN="mpirun --oversubscribe"
set -euo pipefail
OUT=${1:-out/overheads}
EPISODES=${2:-40}
NP=${3:-2}
WTS=${WTS:-build/default/experiments/wts}
MPIRUN=${MPIRUN:-mpirun --oversubscribe}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
rm -rf "$OUT"
mkdir -p "$OUT"
now() { date +%s.%N; }

# Per-unit times, one process, one thread.
t=$(now)
"$WTS" collect --skill grasp --env 2 --scenes 8 --configs-per-scene 10 --seed 11 --threads 1 \
  --out "$OUT/data.h5" 2> "$OUT/collect.log" > "$OUT/collect.json"
collect_s=$(echo "$(now) - $t" | bc -l)
eval_args="--skill grasp --env 2 --episodes $EPISODES --seed 7"
"$WTS" eval --method naive $eval_args --threads 1 --out "$OUT/naive.jsonl" 2> /dev/null > "$OUT/naive.json"
"$WTS" eval --method ours --model models/grasp_small.wtsm $eval_args --threads 1 --out "$OUT/ours.jsonl" \
  2> /dev/null > "$OUT/ours.json"
for preset in small paper; do
  "$WTS" train --data "$OUT/data.h5" --model graph --preset $preset --epochs 2 --batch 32 --seed 1 \
    --val-fraction 0.25 --threads 1 --out "$OUT/$preset.wtsm" 2> /dev/null > "$OUT/train_$preset.json"
  $MPIRUN -n "$NP" "$WTS" train --data "$OUT/data.h5" --model graph --preset $preset --epochs 2 --batch 32 \
    --seed 1 --val-fraction 0.25 --out "$OUT/${preset}_mpi.wtsm" 2> "$OUT/train_${preset}_mpi.log" > /dev/null
done

# MPI overheads.
t=$(now)
"$WTS" eval --method naive --skill grasp --env 2 --episodes 1 --seed 7 --threads 1 --out "$OUT/one.jsonl" \
  > /dev/null 2>&1
plain_s=$(echo "$(now) - $t" | bc -l)
t=$(now)
$MPIRUN -n "$NP" "$WTS" eval --method naive --skill grasp --env 2 --episodes 1 --seed 7 \
  --out "$OUT/one_mpi.jsonl" > /dev/null 2>&1
mpi_s=$(echo "$(now) - $t" | bc -l)
$MPIRUN -n "$NP" "$WTS" eval --method naive $eval_args --out "$OUT/naive_mpi.jsonl" 2> "$OUT/naive_mpi.log" \
  > "$OUT/naive_mpi.json"
$MPIRUN -n "$NP" "$WTS" eval --method ours --model models/grasp_small.wtsm $eval_args --out "$OUT/ours_mpi.jsonl" \
  2> "$OUT/ours_mpi.log" > "$OUT/ours_mpi.json"

/usr/bin/python3 - "$OUT" "$collect_s" "$plain_s" "$mpi_s" "$NP" << 'PY'
import json, math, random, re, sys
from pathlib import Path
out, collect_s, plain_s, mpi_s, n = Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
last = lambda name: json.loads((out / name).read_text().strip().splitlines()[-1])
episode_s = {m: [json.loads(l)["ms"]["total"] / 1000 for l in (out / f"{m}.jsonl").read_text().splitlines()]
             for m in ("naive", "ours")}
scene_s = [float(x) for x in re.findall(r"done \(\d+/\d+\) in ([\d.]+) s", (out / "collect.log").read_text())]
median = lambda v: sorted(v)[len(v) // 2]
epoch, params, wait, gather = {}, {}, {}, {}
for preset in ("small", "paper"):
    t = last(f"train_{preset}.json")
    params[preset] = t["parameters"]
    epoch[preset] = t["train_seconds"] / 2 / 8  # a scene an epoch (validation included)
    m = re.search(r"([\d.]+) ms a step waiting for the slowest rank, ([\d.]+) ms in the gather",
                  (out / f"train_{preset}_mpi.log").read_text())
    wait[preset], gather[preset] = (float(m.group(1)), float(m.group(2))) if m else (math.nan, math.nan)
def ranks_of(name):
    log = (out / name).read_text()
    busy = [float(b) for b in re.findall(r"blocks done after ([\d.]+) s", log)]
    merge = re.search(r"merged (\d+) blocks in ([\d.]+) s", log)
    return busy, (int(merge.group(1)), float(merge.group(2))) if merge else (0, math.nan)
startup = mpi_s - plain_s
rows = [("collect, a training scene (10 rollouts), median", f"{median(scene_s):.2f} s"),
        ("eval, a Naive episode, median (min-max)", f"{median(episode_s['naive']):.3f} s ({min(episode_s['naive']):.2f}-{max(episode_s['naive']):.2f})"),
        ("eval, an Ours episode, median (min-max)", f"{median(episode_s['ours']):.3f} s ({min(episode_s['ours']):.2f}-{max(episode_s['ours']):.2f})"),
        ("train small preset, a scene an epoch", f"{epoch['small']:.3f} s ({params['small']} parameters)"),
        ("train paper preset, a scene an epoch", f"{epoch['paper']:.3f} s ({params['paper']} parameters)"),
        (f"mpirun -n {n} start-up (a 1-episode eval, against the plain process)", f"{startup:.2f} s")]
for name, label in (("naive_mpi.log", "Naive"), ("ours_mpi.log", "Ours")):
    busy, (blocks, merge_s) = ranks_of(name)
    rows.append((f"eval {label} on {n} processes: the merge of {blocks} blocks", f"{merge_s:.3f} s"))
    if busy:
        rows.append((f"eval {label} on {n} processes: each rank busy, slowest / mean",
                     f"{' '.join(f'{b:.1f} s' for b in busy)}, {max(busy) / (sum(busy) / len(busy)):.2f}"))
for preset in ("small", "paper"):
    rows.append((f"train {preset} on {n} processes, a step: waiting for the slowest rank / the gather",
                 f"{wait[preset]:.2f} ms / {gather[preset]:.2f} ms"))
print("| measured | value |\n|---|---|")
for k, v in rows:
    print(f"| {k} | {v} |")

# The paper's Table 2 at its scale, Naive and Ours rows: 2 skills x 6 env types x 6 seeds = 72 cells; per
# cell a dataset of 50 scenes x 10 rollouts, a model trained on the other five env types' datasets (250
# scenes, 40 epochs, small preset, batches of 32 samples) and 500 evaluation episodes per method.
# Each run of collect and eval is simulated on N processes as wts runs it: its units (times drawn from the
# ones measured above, seeded) in min(units, 1024) blocks of every B-th unit, block j on rank j % N, the run
# taking its slowest rank plus the start-up; runs one after the other, as the table scripts do.
rng = random.Random(1)
def run_s(units, times, cores):
    blocks = min(units, 1024)
    rank = [0.0] * cores
    for k in range(units):
        rank[(k % blocks) % cores] += rng.choice(times)
    return max(rank) + startup
cells = 72
batches = 250 * 10 * 40 / 32
train_one = 250 * 40 * epoch["small"]
step_s = train_one / batches
work = cells * (50 * median(scene_s) + 500 * (median(episode_s["naive"]) + median(episode_s["ours"])) + train_one)
print(f"\nTable 2 (Naive + Ours) at the paper's scale: {work / 3600:.1f} core-hours of work, "
      f"of which training {cells} x {train_one / 60:.1f} min")
print("| cores | collect | eval | training, each on all cores | training, side by side | total (side by side) |")
print("|---|---|---|---|---|---|")
for cores in (16, 64, 256):
    collect = sum(run_s(50, scene_s, cores) for _ in range(cells))
    evals = sum(run_s(500, episode_s[m], cores) for m in ("naive", "ours") for _ in range(cells))
    # A training on P processes splits each batch's 3.2 scenes (10 samples a scene): at most 3.2 times
    # faster, plus the gather (measured here on shared memory; between nodes add the 3.2 scenes' gradients
    # over 10 Gb/s).
    network_s = 3.2 * params["small"] * 4 / 1.25e9
    on_all = cells * batches * (step_s / min(cores, 3.2) + gather["small"] / 1000 + network_s)
    # ... or the 72 trainings side by side, one process each, no gather.
    side = math.ceil(cells / cores) * train_one
    print(f"| {cores} | {collect / 3600:.2f} h | {evals / 3600:.2f} h | {on_all / 3600:.2f} h | {side / 3600:.2f} h | "
          f"{(collect + evals + side) / 3600:.2f} h |")
PY
