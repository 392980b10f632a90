#!/usr/bin/env bash
# Retrains the lower level: one universal policy per task and condition, per seed, each into
# runs/retrain/<task>-<condition>-s<seed>. Conditions (each w/ MEE, or w/o with the `no` prefix):
#   mee, nomee                    the task's defaults
#   mee-nodist, nomee-nodist      trained without disturbance, sigma 0 (the paper's sweep's
#                                 other two curves)
#   mee-authors-lr, ...           the authors' learning rate, docs/authors-lr.json: 3e-4
#                                 constant, Stable-Baselines3's default, in place of the task's
#   mee-sb3-loss, ...             Stable-Baselines3's value loss, docs/sb3-loss.json: no value
#                                 clipping and 0.5 x MSE, in place of CleanRL's clipped
#                                 0.25 x MSE; the task's own rate
#   mee-5m, ...                   5 M training steps, the authors' default budget, the rate
#                                 annealed over them
# Resumable: a finished run has a `.done` file and is skipped; an unfinished one continues from
# its last checkpoint (bit-identical to never stopping). Usage:
#   docs/retrain.sh "<tasks>" "<conditions>" "<seeds>", e.g.
#   docs/retrain.sh "panda-upush vpush catch scoop" "mee" "1 2 3" > runs/retrain-mee.log 2>&1 &
# Two such lanes share a 2-core machine well.
set -euo pipefail
tasks=${1:?tasks}; conditions=${2:?conditions (listed at the top of docs/retrain.sh)}; seeds=${3:?seeds}
bin=${CODESIGN:-target/release/codesign}
for seed in $seeds; do
  for task in $tasks; do
    for cond in $conditions; do
      out=runs/retrain/$task-$cond-s$seed
      [ -e "$out/.done" ] && continue
      flags=(--task "$task" --seed "$seed" --out "$out" --quiet)
      case $cond in
        mee) ;;
        nomee) flags+=(--no-mee) ;;
        mee-nodist) flags+=(--sigma 0) ;;
        nomee-nodist) flags+=(--no-mee --sigma 0) ;;
        mee-authors-lr) flags+=(--config docs/authors-lr.json) ;;
        nomee-authors-lr) flags+=(--no-mee --config docs/authors-lr.json) ;;
        mee-sb3-loss) flags+=(--config docs/sb3-loss.json) ;;
        nomee-sb3-loss) flags+=(--no-mee --config docs/sb3-loss.json) ;;
        mee-5m) flags+=(--steps 5000000) ;;
        nomee-5m) flags+=(--no-mee --steps 5000000) ;;
        *) echo "unknown condition $cond" >&2; exit 2 ;;
      esac
      [ -e "$out/checkpoint.bin" ] && flags+=(--resume)
      start=$(date +%s)
      echo "$(date -Is) start $out"
      "$bin" train "${flags[@]}"
      echo "$(( $(date +%s) - start )) s" > "$out/.done"
      echo "$(date -Is) done $out in $(cat "$out/.done")"
    done
  done
done
