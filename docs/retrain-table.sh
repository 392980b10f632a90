#!/usr/bin/env bash
# The lower-level table of the retrained policies (docs/retrain.sh): each finished run's
# deterministic success on 250 episodes of random designs and shapes at the task's training
# disturbance (each run's folder: its task's policy of record, Panda-UPush's best.bin, the
# others' checkpoint.bin), then per task and condition the mean and the sample standard
# deviation over seeds, as a Markdown table. Usage:
#   docs/retrain-table.sh [episodes] [tasks] [conditions] [seeds] [policy file] [evaluate flags..]
# Defaults: 250, all four tasks, "mee nomee", every finished seed, the run's folder. E.g. the
# runs trained without disturbance at sigma 0.5, seeds 1-3:
#   docs/retrain-table.sh 250 catch "mee-nodist nomee-nodist" "1 2 3" "" --sigma 0.5
# or the best-window models with sampled actions: docs/retrain-table.sh 250 catch "mee nomee"
# "1 2 3" best.bin --stochastic. > runs/retrain/table.md
set -euo pipefail
episodes=${1:-250}
tasks=${2:-catch vpush panda-upush scoop}
conditions=${3:-mee nomee}
seeds=${4:-}
policy=${5:-}
shift $(($# < 5 ? $# : 5))
bin=${CODESIGN:-target/release/codesign}
source "$(dirname "$0")/conditions.sh"
echo "| task | condition | seeds | success per seed | mean | std |"
echo "|---|---|---|---|---|---|"
for task in $tasks; do
  for cond in $conditions; do
    if [ -n "$seeds" ]; then
      runs=(); for s in $seeds; do runs+=("runs/retrain/$task-$cond-s$s"); done
    else
      mapfile -t runs < <(finished_runs "$task" "$cond")
    fi
    rates=()
    for run in "${runs[@]}"; do
      [ -e "$run/.done" ] || continue
      out=$("$bin" evaluate --policy "$run${policy:+/$policy}" --task "$task" --episodes "$episodes" --json --quiet "$@")
      rates+=("$(printf '%s' "$out" | sed -E 's/.*"success_rate":([0-9.eE+-]+).*/\1/')")
    done
    [ ${#rates[@]} -gt 0 ] || continue
    label=$(condition_label "$cond")
    printf '%s\n' "${rates[@]}" | awk -v task="$task" -v label="$label" '
      { x[NR] = $1; s += $1 }
      END {
        m = s / NR; v = 0
        for (i = 1; i <= NR; i++) { v += (x[i] - m) ^ 2; list = list (i > 1 ? ", " : "") sprintf("%.3f", x[i]) }
        sd = NR > 1 ? sqrt(v / (NR - 1)) : 0
        printf "| %s | %s | %d | %s | %.3f | %.3f |\n", task, label, NR, list, m, sd
      }'
  done
done
