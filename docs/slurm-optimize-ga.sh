#!/bin/bash
# The GA baseline of `codesign optimize` with every generation's population spread over a Slurm
# job array; the saved search ends bit for bit as an unsharded `codesign optimize --method ga`.
#
#   docs/slurm-optimize-ga.sh runs/vpush-mee-s1/checkpoint.bin vpush runs/ga-vpush 4 [SEED] [GENERATIONS]
#
# Run it where `sbatch` works (a login node): per generation it submits an array of N shard
# tasks and waits for it (`sbatch --wait`), merges the shard lines into the folder's state
# (`codesign merge --optimize`), and once every generation is done re-evaluates the best design
# (`codesign optimize --resume`, which writes best.json). Killed at any point, rerun it with the
# same arguments: a generation whose shards were merged is not run again (if it was killed right
# after the last merge, the shard tasks say "all N generations are done": run the final
# `codesign optimize ... --resume` line by hand). Paths must not contain spaces. CODESIGN names
# the binary (default ./target/release/codesign).
set -euo pipefail

POLICY=${1:?usage: docs/slurm-optimize-ga.sh POLICY TASK OUT N [SEED] [GENERATIONS]}
TASK=${2:?task (catch, vpush, panda-upush, scoop)}
OUT=${3:?output folder of the search}
N=${4:?shards per generation (the population is 4: N <= 4 keeps every task busy)}
SEED=${5:-0}
GENERATIONS=${6:-}
CODESIGN=${CODESIGN:-./target/release/codesign}
ARGS=(optimize --task "$TASK" --policy "$POLICY" --method ga --seed "$SEED" --out "$OUT" --quiet)
if [ -n "$GENERATIONS" ]; then ARGS+=(--iterations "$GENERATIONS"); fi

mkdir -p "$OUT/shards"
while true; do
    if [ -f "$OUT/done" ]; then break; fi
    # This attempt's shard files get their own prefix: a killed attempt's leftovers are not
    # merged.
    GEN=$(date +%s%N)
    sbatch --wait --array=0-$((N - 1)) --job-name=cagecoopt-ga --cpus-per-task=2 \
        --time=01:00:00 --output="$OUT/shards/slurm-%A_%a.log" --wrap \
        "export RAYON_NUM_THREADS=\${SLURM_CPUS_PER_TASK:-2}; \
         $CODESIGN ${ARGS[*]} --shard \$SLURM_ARRAY_TASK_ID/$N > $OUT/shards/$GEN-\$SLURM_ARRAY_TASK_ID.tmp \
         && mv $OUT/shards/$GEN-\$SLURM_ARRAY_TASK_ID.tmp $OUT/shards/$GEN-\$SLURM_ARRAY_TASK_ID.json"
    SUMMARY=$("$CODESIGN" merge --optimize "$OUT" --json "$OUT"/shards/"$GEN"-*.json)
    echo "$SUMMARY"
    case "$SUMMARY" in *'"finished":true'*) touch "$OUT/done" ;; esac
done
"$CODESIGN" "${ARGS[@]}" --resume
