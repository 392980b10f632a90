#!/bin/bash
# Evaluate a policy blob over many episodes as a Slurm job array, then merge the shards into the
# result an unsharded `codesign evaluate` would print, bit for bit.
#
#   sbatch --array=0-15 docs/slurm-evaluate.sh runs/pipeline/policy.blob vpush 4000
#   # when the array has finished:
#   codesign merge runs/shards/shard-*.json
#
# Each array task runs episodes I, I+N, I+2N, ... of the same seeded evaluation (N = the array's
# size), so the shards can run in any order, on any nodes, with any number of cores each.
# `codesign merge` names the shards that are missing (a task that failed or was cancelled);
# rerun just those, saying how many shards there are in all (a one-task array would count 1):
#
#   sbatch --array=2 --export=ALL,SHARDS=16 docs/slurm-evaluate.sh runs/pipeline/policy.blob vpush 4000
#
# CODESIGN names the binary (default ./target/release/codesign; sbatch passes the environment on).
# Slurm opens the --output file before the script runs, in the folder sbatch was called from
# (the repository's root): a folder the script would create, such as runs/shards/, does not
# exist yet then, and every array task would fail to launch.
#SBATCH --job-name=cagecoopt-eval
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
#SBATCH --output=slurm-cagecoopt-eval-%A_%a.log
set -euo pipefail

BLOB=${1:?usage: sbatch --array=0-(N-1) docs/slurm-evaluate.sh BLOB TASK EPISODES [SEED]}
TASK=${2:?task (catch, vpush, panda-upush, scoop)}
EPISODES=${3:?episodes in all}
SEED=${4:-12345}
I=${SLURM_ARRAY_TASK_ID:?run this under sbatch --array}
N=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?run this under sbatch --array}}
CODESIGN=${CODESIGN:-./target/release/codesign}

mkdir -p runs/shards
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-2}
# Written to a temporary name first: a shard file is whole or absent.
"$CODESIGN" evaluate --blob "$BLOB" --task "$TASK" --episodes "$EPISODES" \
    --seed "$SEED" --shard "$I/$N" --quiet > "runs/shards/shard-$I.json.tmp"
mv "runs/shards/shard-$I.json.tmp" "runs/shards/shard-$I.json"
