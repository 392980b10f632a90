#!/bin/bash
# The paper's comparison for all four tasks on a Slurm cluster: per task, `codesign pipeline
# --budget paper` (every policy seed in the paper's four conditions, two for Panda-UPush, the table of MTBO, BO and
# GA with sampled and mean actions, every policy's sweep, the pooled sweep figure, the training
# curves and the report) spread over a job array.
#
#   docs/slurm-paper.sh                      # submits all four tasks into runs/paper-<task>
#   docs/slurm-paper.sh scoop vpush          # only these
#
# Per task it submits three jobs, each after the one before has ended well:
#   1. an array of SHARDS tasks, `--shard I/SHARDS`: each trains its share of the policies;
#   2. the same array again: every training is done now, so each runs its share of the
#      searches, the sweeps and the pipeline's own stages;
#   3. one task without --shard: it finds everything done, assembles the tables, figures and
#      report (runs/paper-<task>/report.html, comparison.md), equal bit for bit to one
#      unsharded run.
# Any job that failed is resubmitted as it was: every piece resumes where it stopped. SHARDS
# (default 20: one training per shard with five seeds in four conditions), SEEDS (default
# 1,2,3,4,5), CODESIGN (default ./target/release/codesign) and SBATCH_FLAGS (more sbatch
# options for every job, e.g. "--partition=cpu --cpus-per-task=4") come from the environment;
# further arguments after `--` go to every `codesign pipeline` (e.g. `-- --config FILE`).
#SBATCH --job-name=cagecoopt-paper
#SBATCH --cpus-per-task=2
#SBATCH --time=08:00:00
#SBATCH --output=slurm-cagecoopt-paper-%A_%a.log
set -euo pipefail

CODESIGN=${CODESIGN:-./target/release/codesign}
SEEDS=${SEEDS:-1,2,3,4,5}

if [ -n "${CCO_PAPER_TASK:-}" ]; then
  # Inside a job: one shard of one task, or (no array) the assembling run.
  export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-2}
  flags=(pipeline --budget paper --task "$CCO_PAPER_TASK" --seeds "$SEEDS"
    --out "runs/paper-$CCO_PAPER_TASK" --quiet)
  if [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
    flags+=(--shard "$SLURM_ARRAY_TASK_ID/${SLURM_ARRAY_TASK_COUNT:?}")
  fi
  exec "$CODESIGN" "${flags[@]}" "$@"
fi

tasks=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do tasks+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
[ ${#tasks[@]} -gt 0 ] || tasks=(catch vpush scoop panda-upush)
shards=${SHARDS:-20}
script=$(realpath "$0")
read -r -a extra <<< "${SBATCH_FLAGS:-}"
for task in "${tasks[@]}"; do
  # The jobs take this environment (SEEDS holds commas, which --export=NAME=VALUE would split).
  export CCO_PAPER_TASK=$task SEEDS CODESIGN
  env=(--export=ALL "${extra[@]}")
  train=$(sbatch --parsable "${env[@]}" --array="0-$((shards - 1))" "$script" "$@")
  work=$(sbatch --parsable "${env[@]}" --dependency="afterok:$train" \
    --array="0-$((shards - 1))" "$script" "$@")
  done_=$(sbatch --parsable "${env[@]}" --dependency="afterok:$work" "$script" "$@")
  echo "$task: trainings $train, searches and sweeps $work, assembly $done_ (runs/paper-$task)"
done
