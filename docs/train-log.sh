#!/usr/bin/env bash
# A training run's log (its metrics.csv, written by `codesign train`) summed up: the updates,
# how many had approx_kl above 0.1 and above 1, the largest approx_kl over the run and after
# FROM steps, the best training window (success over the last 100 episodes) and where it came,
# the last entropy; then from FROM steps on, per bin of BIN steps, the mean of each update's
# success_rate, value_loss, mean_mee (J) and mean_return, and the bin's last entropy and
# learning rate. Columns are found by their header names. Usage:
#   docs/train-log.sh RUN [FROM steps, default 4000000] [BIN steps, default 500000]
# e.g. docs/train-log.sh runs/retrain/catch-mee-s2
set -euo pipefail
run=${1:?run folder}; from=${2:-4000000}; bin=${3:-500000}
log=$run/metrics.csv
[ -r "$log" ] || { echo "train-log: no readable $log" >&2; exit 2; }
awk -F, -v from="$from" -v width="$bin" '
  NR == 1 {
    for (i = 1; i <= NF; i++) c[$i] = i
    split("steps success_rate value_loss mean_mee mean_return entropy approx_kl learning_rate", need, " ")
    for (k in need) if (!(need[k] in c)) { print "train-log: no column " need[k] > "/dev/stderr"; exit 2 }
    next
  }
  {
    steps = $c["steps"]; kl = $c["approx_kl"]; n++
    if (kl > 0.1) over_tenth++
    if (kl > 1) over_one++
    if (kl > mx) mx = kl
    if (steps > from && kl > mxl) mxl = kl
    if ($c["success_rate"] > bw) { bw = $c["success_rate"]; bs = steps }
    ent = $c["entropy"]
    if (steps >= from) {
      b = int(steps / width); if (!(b in m)) order[++nb] = b; m[b]++
      su[b] += $c["success_rate"]; vl[b] += $c["value_loss"]; me[b] += $c["mean_mee"]
      re[b] += $c["mean_return"]; en[b] = ent; lr[b] = $c["learning_rate"]
    }
  }
  END {
    printf "%d updates; approx_kl > 0.1 on %d, > 1 on %d; largest %.4g, after %d steps %.4g; best window %.2f at %d steps; last entropy %.2f\n", n, over_tenth, over_one, mx, from, mxl, bw, bs, ent
    print "from steps | success | value loss | MEE J | return | entropy | learning rate"
    for (i = 1; i <= nb; i++) { b = order[i]
      printf "%d | %.2f | %.1f | %.2f | %.0f | %.2f | %s\n", b * width, su[b] / m[b], vl[b] / m[b], me[b] / m[b], re[b] / m[b], en[b], lr[b] }
  }' "$log"
