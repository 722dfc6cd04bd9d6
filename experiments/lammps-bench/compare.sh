#!/usr/bin/env bash
# demcal against LAMMPS on the bench bed, on this machine, runs alternated (the VM's speed drifts
# by 25-35 % within minutes, so only figures taken side by side compare). Needs the Debian package
# lammps (apt-get install lammps: /usr/bin/lmp, with the GRANULAR package, and mpirun).
#   experiments/lammps-bench/compare.sh [rounds=2] [size=25] [timed steps=8000] [models="hertz jkr"]
# Prints one line per run and the ratio demcal / LAMMPS per round, model and core count.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
demcal=${DEMCAL:-$root/build/demcal}
rounds=${1:-2} size=${2:-25} steps=${3:-8000} models=${4:-hertz jkr}
command -v lmp > /dev/null || { echo "compare.sh: lmp not found (apt-get install lammps)" >&2; exit 2; }
[ -x "$demcal" ] || { echo "compare.sh: $demcal not built" >&2; exit 2; }
# Particle-steps per second of one LAMMPS run on $1 processes (MPI ranks), model $2.
lammps_rate() {
  local out
  out=$(cd "$here" && mpirun --allow-run-as-root --oversubscribe -np "$1" lmp -in "bed_$2.in" -log none \
        -var n "$size" -var timed "$steps" -echo none -nocite 2>&1)
  echo "$out" | awk -v steps="$steps" '
    /^Loop time/ { loop = $4; atoms = $(NF - 1) }
    $1 ~ /^[0-9]+$/ && NF == 4 { cont = $4 }
    END { printf "%.2f %.2f\n", atoms * steps / loop / 1e6, cont }'
}
demcal_rate() {  # $1 threads, $2 model: best of one run
  "$demcal" bench --steps "$steps" --size "$size" --model "$2" --threads "$1" \
    | awk '/particle-steps\/s/ && !/best/ { for (k = 1; k <= NF; ++k) { if ($k == "M" && r == "") r = $(k - 1); if ($k == "contacts/particle") c = $(k - 1) } }
           END { print r, c }'
}
printf "%-6s %-5s %-6s %12s %10s %12s %10s %7s\n" round model cores "demcal M/s" "contacts" "LAMMPS M/s" "contacts" ratio
for ((k = 1; k <= rounds; ++k)); do
  for m in $models; do
    for c in 1 2; do
      read -r dr dc < <(demcal_rate "$c" "$m")
      read -r lr lc < <(lammps_rate "$c" "$m")
      printf "%-6s %-5s %-6s %12s %10s %12s %10s %7.2f\n" "$k" "$m" "$c" "$dr" "$dc" "$lr" "$lc" "$(awk -v a="$dr" -v b="$lr" 'BEGIN { print a / b }')"
    done
  done
done
