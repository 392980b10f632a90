# shellcheck shell=bash
# The training conditions of docs/retrain.sh and the runs they make, sourced by the scripts that
# read those runs (docs/retrain.sh, retrain-table.sh, paper-table.sh, paper-sweeps.sh,
# hil-check.sh). A condition is `mee` (the task's defaults) or `nomee` (w/o MEE), followed by any
# of these parts, in this order:
#   -nodist        trained without disturbance, sigma 0 (the paper's sweep's other two curves)
#   -authors-lr    the authors' learning rate, docs/authors-lr.json: 3e-4 constant,
#                  Stable-Baselines3's default, in place of the task's
#   -sb3-loss      Stable-Baselines3's value loss, docs/sb3-loss.json: no value clipping and
#                  0.5 x MSE, in place of CleanRL's clipped 0.25 x MSE; the task's own rate
#   -authors-batch the authors' batch, docs/authors-batch.json: one environment x 2,048 steps
#                  per update, in place of 8 x 256 (the same samples per update)
#   -authors-shaping  the authors' form of the intrinsic reward, docs/authors-shaping.json
#                  (Catch only: the landing point fixed at the start, the basket's frame origin;
#                  docs/tasks.md, Catch, r_int)
#   -in-flight-shaping  our intrinsic reward while the object is in flight and none while it
#                  lies in the basket, docs/in-flight-shaping.json (Catch only; docs/tasks.md,
#                  Catch, r_int)
#   -rest-shaping  ours while the object is in flight; while it lies in the basket, the basket's
#                  centre closing on it and the action approaching rest, docs/rest-shaping.json
#                  (Catch only; docs/tasks.md, Catch, r_int). Catch's default since 2026-12-24,
#                  so its runs are the same, bit for bit, as those of the condition without it
#   -ours-shaping  ours throughout, docs/ours-shaping.json (Catch only): Catch's default until
#                  2026-12-24, whose landing prediction runs ahead of a ball in the basket; every
#                  Catch run before then was trained on it, whatever its condition's name
#   -authors-landed-shaping  ours while the object is in flight, the authors' while it lies in
#                  the basket, docs/authors-landed-shaping.json (Catch only; docs/tasks.md,
#                  Catch, r_int)
#   -still-shaping  the rest form, and while the object lies in the basket a charge of one
#                  pay unit per world unit the basket travels, docs/still-shaping.json (Catch
#                  only; docs/tasks.md, Catch, r_int)
#   -<N>m          N million training steps in place of the task's default, the rate annealed
#                  over them (e.g. -10m: Catch's default before 2026-12-23)
# e.g. mee, nomee-nodist, mee-sb3-loss-10m. A run is runs/retrain/<task>-<condition>-s<seed>.

# One line per part of a condition: "<its `codesign train` flags>|<its label>"; status 2 (with
# a message) on a part not listed above.
condition_parts() {
  local rest
  case $1 in
    nomee*) echo "--no-mee|w/o MEE"; rest=${1#nomee} ;;
    mee*) echo "|w/ MEE"; rest=${1#mee} ;;
    *) echo "condition $1: must start with mee or nomee" >&2; return 2 ;;
  esac
  while [ -n "$rest" ]; do
    case $rest in
      -nodist*) echo "--sigma 0|w/o dist."; rest=${rest#-nodist} ;;
      -authors-lr*) echo "--config docs/authors-lr.json|authors' learning rate"; rest=${rest#-authors-lr} ;;
      -sb3-loss*) echo "--config docs/sb3-loss.json|SB3's value loss"; rest=${rest#-sb3-loss} ;;
      -authors-batch*) echo "--config docs/authors-batch.json|authors' batch"; rest=${rest#-authors-batch} ;;
      -authors-landed-shaping*) echo "--config docs/authors-landed-shaping.json|authors' shaping once landed"; rest=${rest#-authors-landed-shaping} ;;
      -authors-shaping*) echo "--config docs/authors-shaping.json|authors' shaping"; rest=${rest#-authors-shaping} ;;
      -in-flight-shaping*) echo "--config docs/in-flight-shaping.json|in-flight shaping"; rest=${rest#-in-flight-shaping} ;;
      -rest-shaping*) echo "--config docs/rest-shaping.json|rest shaping"; rest=${rest#-rest-shaping} ;;
      -ours-shaping*) echo "--config docs/ours-shaping.json|ours shaping"; rest=${rest#-ours-shaping} ;;
      -still-shaping*) echo "--config docs/still-shaping.json|still shaping"; rest=${rest#-still-shaping} ;;
      *) if [[ $rest =~ ^-([0-9]+)m(.*)$ ]]; then
           echo "--steps ${BASH_REMATCH[1]}000000|${BASH_REMATCH[1]} M steps"; rest=${BASH_REMATCH[2]}
         else
           echo "condition $1: unknown part $rest (see docs/conditions.sh)" >&2; return 2
         fi ;;
    esac
  done
}

# A condition's `codesign train` flags, space-separated (none holds a space); status 2 on a
# condition with two parts that each give a config file (`train` takes one --config).
condition_flags() {
  local parts
  parts=$(condition_parts "$1") || return 2
  if [ "$(printf '%s\n' "$parts" | grep -c -- '--config')" -gt 1 ]; then
    echo "condition $1: at most one part that gives a config file (--config; see docs/conditions.sh)" >&2
    return 2
  fi
  printf '%s\n' "$parts" | cut -d'|' -f1 | tr '\n' ' '
}

# A condition's label for tables, e.g. mee-nodist: "w/ MEE, w/o dist."; the name itself when it
# is not a condition.
condition_label() {
  local parts
  parts=$(condition_parts "$1" 2> /dev/null) || { echo "$1"; return 0; }
  printf '%s\n' "$parts" | cut -d'|' -f2 | paste -sd, - | sed 's/,/, /g'
}

# The finished runs (those with a `.done`) of a task and condition, one folder a line, in seed
# order as the shell sorts them: the order in which paper-table.sh numbers its searches.
finished_runs() {
  local run
  for run in runs/retrain/"$1-$2"-s[0-9]*; do
    [ -e "$run/.done" ] && echo "$run"
  done
  return 0
}
