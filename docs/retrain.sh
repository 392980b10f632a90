#!/usr/bin/env bash
# Retrains the lower level: one universal policy per task and condition, per seed, each into
# runs/retrain/<task>-<condition>-s<seed>; the conditions are described in docs/conditions.sh
# (e.g. mee, nomee-nodist, mee-sb3-loss-10m).
# Resumable: a finished run has a `.done` file and is skipped; an unfinished one continues from
# its last checkpoint (bit-identical to never stopping). Usage:
#   docs/retrain.sh "<tasks>" "<conditions>" "<seeds>", e.g.
#   docs/retrain.sh "panda-upush vpush catch scoop" "mee" "1 2 3" > runs/retrain-mee.log 2>&1 &
# Two such lanes share a 2-core machine well.
set -euo pipefail
tasks=${1:?tasks}; conditions=${2:?conditions (described in docs/conditions.sh)}; seeds=${3:?seeds}
bin=${CODESIGN:-target/release/codesign}
source "$(dirname "$0")/conditions.sh"
for cond in $conditions; do condition_flags "$cond" > /dev/null || exit 2; done
for seed in $seeds; do
  for task in $tasks; do
    for cond in $conditions; do
      out=runs/retrain/$task-$cond-s$seed
      [ -e "$out/.done" ] && continue
      # shellcheck disable=SC2207 # the flags hold no spaces
      flags=(--task "$task" --seed "$seed" --out "$out" --quiet $(condition_flags "$cond"))
      [ -e "$out/checkpoint.bin" ] && flags+=(--resume)
      start=$(date +%s)
      echo "$(date -Is) start $out"
      "$bin" train "${flags[@]}"
      echo "$(( $(date +%s) - start )) s" > "$out/.done"
      echo "$(date -Is) done $out in $(cat "$out/.done")"
    done
  done
done
