#!/bin/bash
# The paper's table (`codesign table`) with its searches spread over a Slurm job array: array
# task I of N runs searches I, I+N, I+2N, ... (`codesign table --shard I/N`; the order is by
# method, then w/ before w/o MEE, then policy), each an `optimize` folder under OUT. When the
# array is done, the same `codesign table` line without --shard finds every search finished and
# writes table.json and table.md, equal to an unsharded run's.
#
#   sbatch --wait --array=0-17 docs/slurm-table.sh catch runs/table-catch \
#       runs/catch-mee/seed-1/checkpoint.bin,runs/catch-mee/seed-2/checkpoint.bin,runs/catch-mee/seed-3/checkpoint.bin \
#       runs/catch-nomee/seed-1/checkpoint.bin,runs/catch-nomee/seed-2/checkpoint.bin,runs/catch-nomee/seed-3/checkpoint.bin \
#       --stochastic
#   ./target/release/codesign table --task catch --out runs/table-catch --mee-policies ... --no-mee-policies ... --stochastic
#
# Further arguments go to `codesign table` (--methods, --iterations, --stochastic, --seed); give
# the assembling run the same ones. 3 methods x 2 conditions x 3 policies are 18 searches: an
# array of 18 runs one search a task. A task that failed is rerun alone with the number of
# shards in all (its searches resume where they stopped):
#   sbatch --array=5 --export=ALL,SHARDS=18 docs/slurm-table.sh ...
# CODESIGN names the binary (default ./target/release/codesign).
#SBATCH --job-name=cagecoopt-table
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=slurm-cagecoopt-table-%A_%a.log
set -euo pipefail

TASK=${1:?usage: sbatch --array=0-(N-1) docs/slurm-table.sh TASK OUT MEE_POLICIES NOMEE_POLICIES [table flags]}
OUT=${2:?folder of the searches}
MEE=${3:?checkpoints trained with MEE, comma-separated}
NOMEE=${4:?checkpoints trained without MEE, comma-separated}
shift 4
I=${SLURM_ARRAY_TASK_ID:?run this under sbatch --array}
N=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?run this under sbatch --array}}
CODESIGN=${CODESIGN:-./target/release/codesign}

export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-2}
"$CODESIGN" table --task "$TASK" --out "$OUT" --mee-policies "$MEE" --no-mee-policies "$NOMEE" \
    --shard "$I/$N" --quiet "$@"
