#!/usr/bin/env bash
# Two threads with the team sizer against the fixed team, alone and beside one busy process
# (`yes`, as a second job or another user's run), alternated in each round; one thread for scale.
#   experiments/kernel-split/team_sizer_ab.sh [rounds=2] [size=25] [steps=20000] [model=hertz]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
demcal=${DEMCAL:-$root/build/demcal}
rounds=${1:-2} size=${2:-25} steps=${3:-20000} model=${4:-hertz}
rate() {  # M particle-steps/s and the team share of one bench run; arguments go to demcal bench
  "$demcal" bench --size "$size" --steps "$steps" --model "$model" "$@" \
    | awk '/particle-steps\/s/ { for (k = 1; k <= NF; ++k) if ($k == "M") { r = $(k - 1); break }
                                  t = "-"; if (match($0, /full team [0-9]+ %/)) t = substr($0, RSTART + 10, RLENGTH - 12) "%" }
           END { print r, t }'
}
printf "%-6s %-8s %-22s %10s %10s\n" round load variant "M/s" "full team"
for ((k = 1; k <= rounds; ++k)); do
  for load in none yes; do
    pid=
    if [ "$load" = yes ]; then yes > /dev/null & pid=$!; sleep 1; fi
    for variant in "--threads 2" "--threads 2 --fixed-team" "--threads 1"; do
      # shellcheck disable=SC2086
      read -r r t < <(rate $variant)
      printf "%-6s %-8s %-22s %10s %10s\n" "$k" "$load" "$variant" "$r" "$t"
    done
    [ -n "$pid" ] && kill "$pid" && wait "$pid" 2> /dev/null || true
  done
done
