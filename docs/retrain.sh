#!/usr/bin/env bash
# Retrains the lower level: one universal policy per task and condition, per seed, each into
# runs/retrain/<task>-<condition>-s<seed>. A condition is `mee` (the task's defaults) or `nomee`
# (w/o MEE), followed by any of these parts, in this order:
#   -nodist        trained without disturbance, sigma 0 (the paper's sweep's other two curves)
#   -authors-lr    the authors' learning rate, docs/authors-lr.json: 3e-4 constant,
#                  Stable-Baselines3's default, in place of the task's
#   -sb3-loss      Stable-Baselines3's value loss, docs/sb3-loss.json: no value clipping and
#                  0.5 x MSE, in place of CleanRL's clipped 0.25 x MSE; the task's own rate
#   -authors-batch the authors' batch, docs/authors-batch.json: one environment x 2,048 steps
#                  per update, in place of 8 x 256 (the same samples per update)
#   -<N>m          N million training steps in place of the task's default, the rate annealed
#                  over them (e.g. -10m: Catch's default before 2026-12-23)
# e.g. mee, nomee-nodist, mee-sb3-loss-10m.
# Resumable: a finished run has a `.done` file and is skipped; an unfinished one continues from
# its last checkpoint (bit-identical to never stopping). Usage:
#   docs/retrain.sh "<tasks>" "<conditions>" "<seeds>", e.g.
#   docs/retrain.sh "panda-upush vpush catch scoop" "mee" "1 2 3" > runs/retrain-mee.log 2>&1 &
# Two such lanes share a 2-core machine well.
set -euo pipefail
tasks=${1:?tasks}; conditions=${2:?conditions (described at the top of docs/retrain.sh)}; seeds=${3:?seeds}
bin=${CODESIGN:-target/release/codesign}
# A condition's `codesign train` flags, from its parts; exits on an unknown part.
flags_of() {
  local cond=$1 rest
  case $cond in
    nomee*) echo --no-mee; rest=${cond#nomee} ;;
    mee*) rest=${cond#mee} ;;
    *) echo "condition $cond: must start with mee or nomee" >&2; return 2 ;;
  esac
  while [ -n "$rest" ]; do
    case $rest in
      -nodist*) echo --sigma 0; rest=${rest#-nodist} ;;
      -authors-lr*) echo --config docs/authors-lr.json; rest=${rest#-authors-lr} ;;
      -sb3-loss*) echo --config docs/sb3-loss.json; rest=${rest#-sb3-loss} ;;
      -authors-batch*) echo --config docs/authors-batch.json; rest=${rest#-authors-batch} ;;
      *) if [[ $rest =~ ^-([0-9]+)m(.*)$ ]]; then
           echo --steps "${BASH_REMATCH[1]}000000"; rest=${BASH_REMATCH[2]}
         else
           echo "condition $cond: unknown part $rest (see the top of docs/retrain.sh)" >&2; return 2
         fi ;;
    esac
  done
}
for cond in $conditions; do flags_of "$cond" > /dev/null || exit 2; done
for seed in $seeds; do
  for task in $tasks; do
    for cond in $conditions; do
      out=runs/retrain/$task-$cond-s$seed
      [ -e "$out/.done" ] && continue
      # shellcheck disable=SC2207 # the flags hold no spaces
      flags=(--task "$task" --seed "$seed" --out "$out" --quiet $(flags_of "$cond"))
      [ -e "$out/checkpoint.bin" ] && flags+=(--resume)
      start=$(date +%s)
      echo "$(date -Is) start $out"
      "$bin" train "${flags[@]}"
      echo "$(( $(date +%s) - start )) s" > "$out/.done"
      echo "$(date -Is) done $out in $(cat "$out/.done")"
    done
  done
done
