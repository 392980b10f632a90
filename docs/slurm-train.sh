#!/bin/bash
# Train one universal policy per seed as a Slurm job array: array task I of N trains the seeds
# I, I+N, I+2N, ... of the list (`codesign train --seeds LIST --shard I/N`) into OUT/seed-S, each
# bit for bit the run `codesign train --seed S` would make.
#
#   sbatch --array=0-4 docs/slurm-train.sh vpush runs/vpush-mee 1,2,3,4,5
#   sbatch --array=0-4 docs/slurm-train.sh vpush runs/vpush-nomee 1,2,3,4,5 --no-mee
#
# Further arguments go to `codesign train` (--no-mee, --sigma 0, --steps N, --config FILE).
# A task that failed: rerun it alone with the number of shards in all,
#   sbatch --array=3 --export=ALL,SHARDS=5 docs/slurm-train.sh vpush runs/vpush-mee 1,2,3,4,5 --resume
# (--resume continues its seeds' checkpoints). CODESIGN names the binary (default
# ./target/release/codesign). The log goes to the folder sbatch was called from: Slurm opens it
# before the script runs.
#SBATCH --job-name=cagecoopt-train
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=slurm-cagecoopt-train-%A_%a.log
set -euo pipefail

TASK=${1:?usage: sbatch --array=0-(N-1) docs/slurm-train.sh TASK OUT SEEDS [train flags]}
OUT=${2:?output folder (one seed-S folder per seed)}
SEEDS=${3:?seeds, comma-separated}
shift 3
I=${SLURM_ARRAY_TASK_ID:?run this under sbatch --array}
N=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?run this under sbatch --array}}
CODESIGN=${CODESIGN:-./target/release/codesign}

export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-2}
"$CODESIGN" train --task "$TASK" --seeds "$SEEDS" --shard "$I/$N" --out "$OUT" --quiet "$@"
