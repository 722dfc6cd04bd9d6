#!/usr/bin/env bash
# Two demcal binaries timed one after the other (A B, then B A, ...) with T threads each (default 2,
# where side-by-side runs are impossible: each run needs both vCPUs); prints both rates and A/B per
# round. Noisier than side_by_side_ab.sh: the host's speed drifts between the two runs of a round.
#   MODEL=hertz|jkr SIZE=25|50 STEPS=8000 T=2 experiments/kernel-ab/alternated_ab.sh rounds binA binB
set -euo pipefail
MODEL=${MODEL:-hertz} SIZE=${SIZE:-25} STEPS=${STEPS:-8000} T=${T:-2}
[ $# -eq 3 ] || { echo "usage: alternated_ab.sh rounds binA binB" >&2; exit 2; }
rate() {
  "$1" bench --steps "$STEPS" --size "$SIZE" --model "$MODEL" --threads "$T" |
    awk '/particle-steps\/s/ { for (k = 1; k <= NF; ++k) if ($k == "M") { print $(k - 1); exit } }'
}
for ((r = 1; r <= $1; ++r)); do
  if ((r % 2)); then a=$(rate "$2"); b=$(rate "$3"); else b=$(rate "$3"); a=$(rate "$2"); fi
  echo "round $r: A $a, B $b | A/B $(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.3f", a / b }')"
done
