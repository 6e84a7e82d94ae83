#!/usr/bin/env bash
# experiments/cluster/table.sbatch outside Slurm on 2 MPI processes, at a tiny scale: the Ours vs Naive
# script runs every collect, train and eval through the launcher and writes its table with both rows (two
# seeds); then the same script with the two trainings side by side as plain processes (TRAIN_JOBS=2,
# TRAIN_LAUNCHER="") gives the same models.
#   tests/cluster/sbatch_test.sh WTS_EXE WORK_DIR
set -euo pipefail
WTS_EXE=$1
WORK=$2
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
rm -rf "$WORK"
mkdir -p "$WORK"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1  # CI containers run as root
# Open MPI's shared-memory single-copy mode needs ptrace rights containers often lack.
export OMPI_MCA_btl_vader_single_copy_mechanism=${OMPI_MCA_btl_vader_single_copy_mechanism:-none}
# In the sanitizer build: Open MPI keeps blocks of its unloaded components at exit, which LeakSanitizer
# reports (wts's own code is leak-checked by the single-process tests).
if [[ -n "${ASAN_OPTIONS:-}" ]]; then export ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0"; fi
cd "$ROOT"
SLURM_NTASKS=2 LAUNCHER="mpirun --oversubscribe -n 2" SKILLS=grasp ENVS=2 SEEDS="1 2" WTS="$WTS_EXE" \
  bash experiments/cluster/table.sbatch 4 3 1 2 "$WORK/out" 2> "$WORK/stderr.log" ||
  { echo "table.sbatch failed:"; tail -n 20 "$WORK/stderr.log"; exit 1; }
csv="$WORK/out/table.csv"
[[ -s "$csv" ]] || { echo "no $csv"; exit 1; }
for method in ours naive; do
  grep -q "^$method,grasp,2,2," "$csv" || { echo "no $method row over 2 seeds in $csv:"; cat "$csv"; exit 1; }
done
grep -q "on 2 processes" "$WORK/stderr.log" || { echo "the job line is missing"; exit 1; }
# The launcher really split the run: the processes' merge left no blocks behind, and train saw 2 processes.
grep -q "x 2 processes" "$WORK/out/grasp_env2_seed1.train.log" ||
  { echo "train did not run on 2 processes:"; cat "$WORK/out/grasp_env2_seed1.train.log"; exit 1; }
if compgen -G "$WORK/out/*.parts" > /dev/null; then echo "blocks left behind"; exit 1; fi
# Trainings side by side, as plain processes, from the same datasets: the same models, byte for byte apart
# from the run's own facts in the header (compared by the table, which must be the same).
mkdir -p "$WORK/side"
cp "$WORK"/out/*.h5 "$WORK/side/"
TRAIN_JOBS=2 TRAIN_LAUNCHER="" LAUNCHER="mpirun --oversubscribe -n 2" SKILLS=grasp ENVS=2 SEEDS="1 2" \
  WTS="$WTS_EXE" THREADS=1 bash experiments/scripts/ours_vs_naive.sh 4 3 1 2 "$WORK/side" > /dev/null 2> "$WORK/side.log" ||
  { echo "side by side failed:"; tail -n 20 "$WORK/side.log"; exit 1; }
cmp "$csv" "$WORK/side/table.csv" || { echo "the side-by-side trainings gave another table"; exit 1; }
grep -q "x 1 processes" "$WORK/side/grasp_env2_seed1.train.log" || { echo "the training was not a plain process"; exit 1; }
echo "table.sbatch: ok"
