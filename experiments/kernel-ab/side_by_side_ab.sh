#!/usr/bin/env bash
# Two demcal binaries timed at the same moment, one thread each, one per vCPU, then swapped; prints
# both rates per run and the geometric mean of the two A/B ratios (the swap cancels the vCPUs'
# difference in speed, which reached 27 % on this machine kind; the run-to-run drift of the host
# cancels because both run at once).
#   MODEL=hertz|jkr SIZE=25|50 STEPS=8000 experiments/kernel-ab/side_by_side_ab.sh rounds binA binB
set -euo pipefail
MODEL=${MODEL:-hertz} SIZE=${SIZE:-25} STEPS=${STEPS:-8000}
[ $# -eq 3 ] || { echo "usage: side_by_side_ab.sh rounds binA binB" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
rate() { awk '/particle-steps\/s/ { for (k = 1; k <= NF; ++k) if ($k == "M") { print $(k - 1); exit } }' "$1"; }
run() { taskset -c "$1" "$2" bench --steps "$STEPS" --size "$SIZE" --model "$MODEL" --threads 1 > "$3" 2>&1; }
for ((r = 1; r <= $1; ++r)); do
  run 0 "$2" "$tmp/a0" & run 1 "$3" "$tmp/b1" & wait
  run 1 "$2" "$tmp/a1" & run 0 "$3" "$tmp/b0" & wait
  a0=$(rate "$tmp/a0") b1=$(rate "$tmp/b1") a1=$(rate "$tmp/a1") b0=$(rate "$tmp/b0")
  echo "round $r: A cpu0 $a0, B cpu1 $b1 | A cpu1 $a1, B cpu0 $b0 | A/B $(awk -v a0="$a0" -v b1="$b1" -v a1="$a1" -v b0="$b0" 'BEGIN { printf "%.3f", sqrt((a0 / b1) * (a1 / b0)) }')"
done
