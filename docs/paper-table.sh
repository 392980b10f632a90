#!/usr/bin/env bash
# The paper's upper-level table for one task from the retrained policies (docs/retrain.sh):
# MTBO, BO and GA, each with the policies trained w/ and w/o MEE of every finished seed, actions
# sampled as the authors' rollouts sample them (--stochastic), episodes per query and per test as
# the authors run them (codesign table's defaults). Each run is given as its folder, which
# stands for its task's policy of record (Panda-UPush's best.bin, the others' checkpoint.bin). Resumable: every search is an `optimize`
# folder under runs/table/<task>[-mean], continued where it stopped.
# Usage: docs/paper-table.sh <task> [stochastic|mean] [more `codesign table` flags]
#   (mean: the mean action instead, for the figures beside; e.g. `docs/paper-table.sh panda-upush
#   stochastic --methods mtbo,bo` as RESULTS.md ran Panda-UPush)
set -euo pipefail
task=${1:?task}; mode=${2:-stochastic}; shift $(( $# < 2 ? $# : 2 ))
bin=${CODESIGN:-target/release/codesign}
source "$(dirname "$0")/conditions.sh"
list() { finished_runs "$task" "$1" | paste -sd, -; }
mee=$(list mee); nomee=$(list nomee)
[ -n "$mee" ] && [ -n "$nomee" ] || { echo "no finished runs of $task in runs/retrain" >&2; exit 1; }
flags=(--task "$task" --mee-policies "$mee" --no-mee-policies "$nomee" --quiet)
case $mode in
  mean) flags+=(--out "runs/table/$task-mean") ;;
  stochastic) flags+=(--out "runs/table/$task" --stochastic) ;;
  *) echo "mode must be stochastic or mean, not '$mode'" >&2; exit 2 ;;
esac
flags+=("$@")
start=$(date +%s)
"$bin" table "${flags[@]}"
echo "$task ($mode): $(( $(date +%s) - start )) s"
