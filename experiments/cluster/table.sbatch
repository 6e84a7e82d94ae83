#!/usr/bin/env bash
#SBATCH --job-name=wts-table
#SBATCH --ntasks=16
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --output=wts-table-%j.log
# A table script of experiments/scripts/ on a Slurm allocation: every wts collect, train and eval of the
# script runs as one MPI job over all the job's tasks (one thread each), and the script's own loop, tables
# and resumption are unchanged. Submit from the repository (built with MPI: docs/cluster.md):
#
#   sbatch experiments/cluster/table.sbatch                         # ours_vs_naive.sh, its defaults
#   sbatch --ntasks=64 --export=ALL,PAPER_SCALE=1 experiments/cluster/table.sbatch 200 10 40
#   sbatch --export=ALL,SCRIPT=experiments/scripts/naive_table.sh experiments/cluster/table.sbatch 500
#
# Arguments go to the script; so does the environment (SKILLS, ENVS, SEEDS, OUT, ...). SCRIPT picks the
# script (default experiments/scripts/ours_vs_naive.sh); LAUNCHER the launcher (default "mpirun -n
# $SLURM_NTASKS", which Open MPI places on the allocation's nodes; "srun --mpi=pmix" where Slurm has PMIx).
# A job stopped by its time limit or a failed node leaves every finished output and the .partial ones:
# submit it again to continue, with any number of tasks. Outside Slurm the same file runs with bash, with
# SLURM_NTASKS set to the processes wanted (tests/CMakeLists.txt runs it so).
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-.}"
: "${SLURM_NTASKS:?the number of processes: run under sbatch, or set SLURM_NTASKS}"
export LAUNCHER=${LAUNCHER:-"mpirun -n $SLURM_NTASKS"}
export THREADS=${THREADS:-1}
SCRIPT=${SCRIPT:-experiments/scripts/ours_vs_naive.sh}
echo "wts table: $SCRIPT $* on $SLURM_NTASKS processes ($LAUNCHER)" >&2
exec bash "$SCRIPT" "$@"
