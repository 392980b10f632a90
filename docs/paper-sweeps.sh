#!/usr/bin/env bash
# The paper's disturbance-sweep figure for one task from the retrained policies (docs/retrain.sh,
# all four conditions: w/ and w/o MEE, trained w/ and w/o disturbance): every finished run swept
# (its folder: its task's policy of record, Panda-UPush's best.bin, the others' checkpoint.bin)
# at the paper's sigmas, 50 episodes per point with sampled actions (as the authors' rollouts),
# on its policy seed's own episodes (`codesign sweep --policy-seed`: every seed's starts its own,
# shared by the conditions), into RUN/sweep-paper-per-seed.csv (skipped when present; the
# sweep-paper.csv of runs swept before 2026-12-25 ran every seed on the same episodes and is
# not read), then one pooled curve per condition beside
# the paper's curves in docs/figures/sweep4-<task>.svg. Other conditions (docs/conditions.sh)
# may be given in place of the four, and the figure another name.
# Usage: docs/paper-sweeps.sh <task> ["<conditions>" [<figure name>]], e.g.
#   docs/paper-sweeps.sh catch "mee-rest-shaping nomee-rest-shaping" sweep-catch-rest-shaping
set -euo pipefail
task=${1:?task}
conditions=${2:-mee nomee mee-nodist nomee-nodist}
figure=${3:-sweep4-$task}
bin=${CODESIGN:-target/release/codesign}
curves=()
source "$(dirname "$0")/conditions.sh"
for run in $(for c in $conditions; do finished_runs "$task" "$c"; done); do
  csv=$run/sweep-paper-per-seed.csv
  if [ ! -e "$csv" ]; then
    start=$(date +%s)
    "$bin" sweep --policy "$run" --task "$task" --episodes 50 --stochastic \
      --policy-seed "${run##*-s}" --csv "$csv.tmp" > /dev/null
    mv "$csv.tmp" "$csv"
    echo "$run: $(( $(date +%s) - start )) s"
  fi
  curves+=(--sweep "$run=$csv")
done
[ ${#curves[@]} -gt 0 ] || { echo "no finished runs of $task" >&2; exit 1; }
"$bin" sweep-figure --task "$task" --pool "${curves[@]}" --out "docs/figures/$figure"
