#!/usr/bin/env bash
# The lower-level table of the retrained policies (docs/retrain.sh): each finished run's
# deterministic success on 250 episodes of random designs and shapes at the task's training
# disturbance (each run's folder: its task's policy of record, Panda-UPush's best.bin, the
# others' checkpoint.bin), then per task and condition the mean and the sample standard
# deviation over seeds, as a Markdown table. Usage: docs/retrain-table.sh [episodes] > runs/retrain/table.md
set -euo pipefail
episodes=${1:-250}
bin=${CODESIGN:-target/release/codesign}
echo "| task | condition | seeds | success per seed | mean | std |"
echo "|---|---|---|---|---|---|"
for task in catch vpush panda-upush scoop; do
  for cond in mee nomee; do
    rates=()
    for run in runs/retrain/$task-$cond-s*; do
      [ -e "$run/.done" ] || continue
      out=$("$bin" evaluate --policy "$run" --task "$task" --episodes "$episodes" --json --quiet)
      rates+=("$(printf '%s' "$out" | sed -E 's/.*"success_rate":([0-9.eE+-]+).*/\1/')")
    done
    [ ${#rates[@]} -gt 0 ] || continue
    printf '%s\n' "${rates[@]}" | awk -v task="$task" -v cond="$cond" '
      { x[NR] = $1; s += $1 }
      END {
        m = s / NR; v = 0
        for (i = 1; i <= NR; i++) { v += (x[i] - m) ^ 2; list = list (i > 1 ? ", " : "") sprintf("%.3f", x[i]) }
        sd = NR > 1 ? sqrt(v / (NR - 1)) : 0
        printf "| %s | %s | %d | %s | %.3f | %.3f |\n", task, cond == "mee" ? "w/ MEE" : "w/o MEE", NR, list, m, sd
      }'
  done
done
