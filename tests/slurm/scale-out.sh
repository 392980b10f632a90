#!/usr/bin/env bash
# The scale-out on a real Slurm, as a user runs it: the job arrays of docs/slurm-evaluate.sh,
# docs/slurm-train.sh, docs/slurm-optimize-ga.sh and docs/slurm-paper.sh, waited on with `sbatch --wait` or `squeue`,
# then merged; every merged result must equal the unsharded run's bit for bit, and an array
# task cancelled with `scancel` must be named by `codesign merge` and completed by resubmitting
# it alone. Needs a working Slurm (tests/slurm/setup-single-node.sh makes a one-node one) and a
# built codesign (CODESIGN, default target/debug/codesign, which `cargo test` builds). The work
# is sized for a test (a 2,048-step policy, 40 episodes); it takes about two minutes here.
#
#   tests/slurm/scale-out.sh          # prints each step with its elapsed time, then PASSED
set -euo pipefail

repo=$(cd "$(dirname "$0")/../.." && pwd)
export CODESIGN=${CODESIGN:-$repo/target/debug/codesign}
if [ ! -x "$CODESIGN" ]; then
    echo "scale-out.sh: no codesign binary at $CODESIGN (cargo build -p codesign, or set CODESIGN)" >&2
    exit 2
fi
command -v sbatch >/dev/null || { echo "scale-out.sh: no sbatch (tests/slurm/setup-single-node.sh)" >&2; exit 2; }

work=$(mktemp -d "${TMPDIR:-/tmp}/cagecoopt-slurm.XXXXXX")
cd "$work"
started=$(date +%s)
step() { echo "== $(($(date +%s) - started)) s: $*"; }
fail() {
    echo "FAILED: $*" >&2
    echo "(the work folder $work is kept; Slurm's logs are in it)" >&2
    exit 1
}
same() { cmp -s "$1" "$2" || fail "$1 and $2 differ"; }
# Waits until none of job $1's tasks is in the queue.
wait_job() { while [ -n "$(squeue -h -j "$1" 2>/dev/null)" ]; do sleep 0.5; done; }
c() { "$CODESIGN" "$@"; }

step "a barely trained VPush policy and its blob (the design 1.2 rad)"
c train --task vpush --steps 2048 --seed 1 --out policy --quiet >/dev/null
c export --policy policy/checkpoint.bin --morphology 1.2 --states 500 --episodes 10 \
    --out policy.blob --quiet >/dev/null
c evaluate --blob policy.blob --task vpush --episodes 40 --json --quiet > whole-eval.json

step "evaluate: an array of 4 tasks (sbatch --wait), merged"
sbatch --wait --quiet --array=0-3 --cpus-per-task=1 \
    "$repo/docs/slurm-evaluate.sh" policy.blob vpush 40 >/dev/null
ls runs/shards/shard-{0,1,2,3}.json >/dev/null || fail "an array task left no shard"
c merge runs/shards/shard-*.json --json > merged-eval.json
same merged-eval.json whole-eval.json

step "evaluate again with task 2 cancelled (scancel) before it ran"
rm -rf runs/shards
job=$(sbatch --parsable --hold --array=0-3 --cpus-per-task=1 \
    "$repo/docs/slurm-evaluate.sh" policy.blob vpush 40)
scancel "${job}_2"
scontrol release "$job"
wait_job "$job"
[ ! -e runs/shards/shard-2.json ] || fail "the cancelled task 2 wrote its shard"
if c merge runs/shards/shard-*.json --json > /dev/null 2> merge.err; then
    fail "merge accepted 3 of 4 shards"
fi
grep -q "shards missing: 2" merge.err || fail "merge did not name shard 2: $(cat merge.err)"
echo "   merge said: $(cat merge.err)"
sbatch --wait --quiet --array=2 --cpus-per-task=1 --export=ALL,SHARDS=4 \
    "$repo/docs/slurm-evaluate.sh" policy.blob vpush 40 >/dev/null
c merge runs/shards/shard-*.json --json > merged-again.json
same merged-again.json whole-eval.json

step "train: seeds 1,2,3 over an array of 2 tasks, against the unsharded runs"
sbatch --wait --quiet --array=0-1 --cpus-per-task=1 \
    "$repo/docs/slurm-train.sh" vpush seeds 1,2,3 --steps 2048 >/dev/null
c train --task vpush --seeds 1,2,3 --steps 2048 --out seeds-whole --quiet >/dev/null
# (metrics.csv differs in its steps-per-second column, a wall-clock reading.)
for s in 1 2 3; do
    same "seeds/seed-$s/checkpoint.bin" "seeds-whole/seed-$s/checkpoint.bin"
done

step "GA: 3 generations, each an array of 2 tasks, against the unsharded search"
"$repo/docs/slurm-optimize-ga.sh" policy/checkpoint.bin vpush ga 2 5 3 >/dev/null
c optimize --task vpush --policy policy/checkpoint.bin --method ga --seed 5 --iterations 3 \
    --out ga-whole --quiet >/dev/null
for f in state.json history.csv best.json; do
    same "ga/$f" "ga-whole/$f"
done

step "table: 4 searches over an array of 2 tasks, then the table, against the unsharded table"
flags=(--methods random,bo --iterations 2 --episodes 1 --test-episodes 2)
sbatch --wait --quiet --array=0-1 --cpus-per-task=1 "$repo/docs/slurm-table.sh" vpush tbl \
    policy/checkpoint.bin seeds/seed-2/checkpoint.bin "${flags[@]}" >/dev/null
table() {
    c table --task vpush --out "$1" --mee-policies policy/checkpoint.bin \
        --no-mee-policies seeds/seed-2/checkpoint.bin "${flags[@]}" --quiet >/dev/null
    sed "s|$1/|OUT/|g" "$1/table.json" > "$1.json"
}
table tbl
table tbl-whole
same tbl.json tbl-whole.json

step "paper: a tiny Catch comparison (2 seeds) through docs/slurm-paper.sh's three jobs, against the unsharded pipeline"
echo '{"ppo": {"total_steps": 512, "num_envs": 4, "rollout_len": 64, "minibatches": 2, "epochs": 1, "hidden": [16, 16]}, "horizon": 40}' > tiny.json
pflags=(--config "$work/tiny.json" --iterations 2 --episodes 2 --test-episodes 2 --sweep-episodes 2)
submitted=$(SHARDS=2 SEEDS=1,2 SBATCH_FLAGS="--cpus-per-task=1" \
    "$repo/docs/slurm-paper.sh" catch -- "${pflags[@]}")
echo "   $submitted"
jobs=$(echo "$submitted" | grep -o '[0-9][0-9]*' | tr '\n' ' ')
deadline=$(($(date +%s) + 900))
for job in $jobs; do
    while [ -n "$(squeue -h -j "$job" 2>/dev/null)" ]; do
        squeue -h -j "$job" -o %r | grep -q DependencyNeverSatisfied \
            && fail "job $job waits for a job that failed (slurm-cagecoopt-paper-*.log)"
        [ "$(date +%s)" -lt "$deadline" ] || fail "job $job still queued after 15 minutes"
        sleep 0.5
    done
done
[ -e runs/paper-catch/comparison.md ] || fail "the assembling job wrote no comparison.md"
c pipeline --budget paper --task catch --seeds 1,2 --out paper-whole --quiet "${pflags[@]}" >/dev/null
for f in table/table.json table-mean/table.json figures/curves.csv policies/nomee-nodist-s2/sweep-paper-per-seed.csv; do
    sed "s|runs/paper-catch/|OUT/|g" "runs/paper-catch/$f" > sharded.out
    sed "s|paper-whole/|OUT/|g" "paper-whole/$f" > whole.out
    same sharded.out whole.out
done

step "PASSED"
rm -rf "$work"
