#!/bin/sh
# slurm_eval.sh DATASET OUTDIR [eval flags...] - one share of a data set per
# task of a Slurm array job: task K of N scores files K, K+N, ... of the
# sorted file list (`spikerecon eval --shard K/N`) and writes OUTDIR/part_K.csv.
# After the array, one table of every file:
#     spikerecon eval --merge OUTDIR/part_*.csv
# Submit with an array numbered 0..N-1, e.g.
#     sbatch --array=0-9 examples/slurm_eval.sh /data/reds-test out --methods mahtf,mahtf:fast,tfp
# It runs without Slurm too: SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_COUNT=2 sh examples/slurm_eval.sh ...
# (SPIKERECON names the tool, default `spikerecon` on the PATH.)
#SBATCH --job-name=spikerecon-eval
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=spikerecon-eval-%A_%a.log
set -eu
if [ $# -lt 2 ]; then echo "usage: slurm_eval.sh DATASET OUTDIR [eval flags...]" >&2; exit 1; fi
DATASET=$1; OUT=$2; shift 2
TOOL=${SPIKERECON:-spikerecon}
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
    echo "slurm_eval.sh: not an array task: set SLURM_ARRAY_TASK_ID (and SLURM_ARRAY_TASK_COUNT)" >&2; exit 1
fi
K=$SLURM_ARRAY_TASK_ID
N=${SLURM_ARRAY_TASK_COUNT:-1}
J=${SLURM_CPUS_PER_TASK:-1}   # files of this share in parallel on the task's cores
mkdir -p "$OUT"
exec "$TOOL" eval "$DATASET" --shard "$K/$N" -j "$J" --csv "$OUT/part_$K.csv" "$@"
