#!/usr/bin/env bash
# The HIL check at MTBO's designs for one task: each finished w/ MEE run of docs/retrain.sh at
# the design its MTBO search of the sampled table chose (docs/paper-table.sh; the I-th run in
# that table's order searched in runs/table/<task>/mtbo-mee-pI), its policy of record quantised
# to an int8 blob (runs/table/<task>/hil/mee-sS.blob), then the same E episodes (default 200) at
# the run's training sigma, random shapes, in three worlds: the float policy in the training
# world, the blob in the training world, and the blob on the HIL control path (`--fidelity arm`:
# the robot of `firmware-sim serve` and the runtime's controller, in this process). Prints a
# Markdown table: each success with its 95 % interval, and the int8 error that export measured
# (p99 / max, % of the action range). Usage: docs/hil-check.sh <task> [episodes]
set -euo pipefail
task=${1:?task}; episodes=${2:-200}
bin=${CODESIGN:-target/release/codesign}
dir=runs/table/$task
mkdir -p "$dir/hil"
rate() { # evaluate's --json summary as "rate (low-high)"
  local json; json=$("$bin" evaluate --task "$task" --episodes "$episodes" --json --quiet "$@")
  field() { printf '%s' "$json" | sed -E "s/.*\"$1\":([0-9.eE+-]+).*/\1/"; }
  printf '%.3f (%.3f-%.3f)' "$(field success_rate)" "$(field ci_low)" "$(field ci_high)"
}
echo "| run | MTBO's design | float, training world | int8, training world | int8, HIL control path | int8 error p99 / max |"
echo "|---|---|---|---|---|---|"
i=0
source "$(dirname "$0")/conditions.sh"
for run in $(finished_runs "$task" mee); do
  search=$dir/mtbo-mee-p$i; i=$((i + 1))
  [ -e "$search/best.json" ] || { echo "$search: no best.json (run docs/paper-table.sh $task first)" >&2; exit 1; }
  design=$(tr -d ' \n' < "$search/best.json" | sed -E 's/.*"morphology":\[([^]]*)\].*/\1/')
  blob=$dir/hil/$(basename "$run" | sed "s/^$task-//").blob
  error=$("$bin" export --policy "$run" --from-optimize "$search" --out "$blob" --quiet |
    sed -nE '/max [0-9.]+ %, p99 [0-9.]+ %/{s/.*max ([0-9.]+) %, p99 ([0-9.]+) %.*/\2 \/ \1 %/p;q}')
  float=$(rate --policy "$run" --morphology "$design")
  int8=$(rate --blob "$blob")
  arm=$(rate --blob "$blob" --fidelity arm)
  echo "| $run | $design | $float | $int8 | $arm | $error |"
done
