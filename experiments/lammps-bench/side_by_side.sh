#!/usr/bin/env bash
# demcal against LAMMPS on one core each, at the same time: LAMMPS on one vCPU and demcal on the
# other, then swapped. Alternated runs (compare.sh) are taken minutes apart, and this VM's speed
# drifts by 25-35 % between them; run side by side, both see the same minute, and the swap cancels
# the two vCPUs' own difference. Needs the Debian package lammps, as compare.sh.
#   experiments/lammps-bench/side_by_side.sh [rounds=2] [model=hertz] [timed steps=16000] [size=25]
# (size 25: 5,000 spheres, 50: 20,000). demcal starts at LAMMPS's step START_STEP (default 15,000,
# a multiple of LAMMPS's thermo interval, 5,000).
# Prints one line per run: the vCPUs, both rates, the ratio, and each run's timed window (seconds
# from the run's start): a run counts only if demcal's window lies inside LAMMPS's.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
demcal=${DEMCAL:-$root/build/demcal}
rounds=${1:-2} model=${2:-hertz} steps=${3:-16000} size=${4:-25}
start_step=${START_STEP:-15000}
lammps_steps=$((steps * 3 / 2))  # LAMMPS's timed run is longer, so that it spans demcal's
command -v lmp > /dev/null || { echo "side_by_side.sh: lmp not found (apt-get install lammps)" >&2; exit 2; }
[ -x "$demcal" ] || { echo "side_by_side.sh: $demcal not built" >&2; exit 2; }
[ "$(nproc)" -ge 2 ] || { echo "side_by_side.sh: needs 2 vCPUs" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
now() { date +%s.%N; }
# LAMMPS on vCPU $1 in the background, writing its thermo lines to $tmp/lmp.out as they come.
start_lammps() {
  (cd "$here" && OMP_NUM_THREADS=1 taskset -c "$1" stdbuf -oL lmp -in "bed_$model.in" -log none -var n "$size" -var timed "$lammps_steps" \
     -echo none -nocite > "$tmp/lmp.out" 2>&1; now > "$tmp/lmp.end") &
}
printf "%-6s %-12s %-12s %10s %10s %7s  %s\n" round "demcal vCPU" "LAMMPS vCPU" "demcal M/s" "LAMMPS M/s" ratio "timed windows [s]"
for ((k = 1; k <= rounds; ++k)); do
  for cpus in "0 1" "1 0"; do
    read -r dc lc <<< "$cpus"
    rm -f "$tmp/lmp.end"
    t0=$(now)
    start_lammps "$lc"
    # demcal settles in about half of LAMMPS's settling time (39,000 steps): start it at LAMMPS's
    # thermo line of step $start_step, so that demcal's two timed runs fall inside LAMMPS's one.
    until grep -qE "^ +$start_step " "$tmp/lmp.out" 2> /dev/null; do sleep 0.2; done
    td=$(now)
    OMP_NUM_THREADS=1 taskset -c "$dc" "$demcal" bench --steps "$((steps / 2))" --repeat 2 --model "$model" \
      --size "$size" --threads 1 > "$tmp/demcal.out"
    td_end=$(now)
    wait
    read -r lr lloop < <(awk -v steps="$lammps_steps" '/^Loop time/ { loop = $4; atoms = $(NF - 1) }
      END { printf "%.2f %.3f\n", atoms * steps / loop / 1e6, loop }' "$tmp/lmp.out")
    # demcal's figure over its two timed runs together: spheres × steps / their seconds.
    particles=$(awk '/^bed/ { for (f = 1; f <= NF; ++f) if ($f == "=") { print $(f + 1); exit } }' "$tmp/demcal.out")
    dtimed=$(awk '/1 thread/ && / steps in / && !/best/ {
        for (f = 1; f < NF; ++f) if ($f == "steps" && $(f + 1) == "in") s += $(f + 2) } END { print s }' "$tmp/demcal.out")
    dr=$(awk -v p="$particles" -v n="$steps" -v s="$dtimed" 'BEGIN { printf "%.2f", p * n / s / 1e6 }')
    lend=$(cat "$tmp/lmp.end")
    windows=$(awk -v t0="$t0" -v td="$td_end" -v dt="$dtimed" -v le="$lend" -v ll="$lloop" \
      'BEGIN { printf "demcal %.0f-%.0f, LAMMPS %.0f-%.0f", td - dt - t0, td - t0, le - ll - t0, le - t0 }')
    printf "%-6s %-12s %-12s %10s %10s %7.2f  %s\n" "$k" "$dc" "$lc" "$dr" "$lr" \
      "$(awk -v a="$dr" -v b="$lr" 'BEGIN { print a / b }')" "$windows"
  done
done
