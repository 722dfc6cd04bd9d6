#!/usr/bin/env bash
# Seed-powder mixing at 2, 3.5, 5 and 8 m/s in two coating pots (issue 27): the assumed pot
# (data/geometry/coating_pot.json, 50 mm column, 5 mm gas cells) and the same pot with its radii halved
# (coating_pot_narrow.json, 3.5 mm cells: 7 across the column as the wide pot's 10), each with the paper
# profile's load (500 seeds, 5,000 parcels) at the quick profile's contact stiffness, k-epsilon gas,
# a layered start. The wide pot runs 0.5 s, the narrow 0.3 s; both are compared over 0.18-0.30 s too.
# Every pot and speed is its own run and file (OUT/<pot>-<speed>.json), two at once, one thread each;
# a run whose file exists is not repeated, so a killed experiment loses no finished run.
# Usage: experiments/airflow-validation/mixing_pots.sh [PARAMS] [OUT]
#   defaults: experiments/paper/quick/parameters.json, out/mixing-pots
set -euo pipefail
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
cd "$(dirname "$0")/../.."
params=${1:-experiments/paper/quick/parameters.json}
out=${2:-out/mixing-pots}
mkdir -p "$out"
build/demcal export --paper-data -o "$out/paper-data.json" > /dev/null
# Parcels blown against the screen at 8 m/s overlap it by more than 0.3 of their radius at the quick
# profile's stiffness (the narrow pot's first 8 m/s run stopped there): the limit is raised to 0.45.
load='"seeds_quick": 500, "powder_quick": 5000, "max_overlap_fraction": 0.45, "progress": false'
printf '{%s, "simulated_time_quick": 0.5}\n' "$load" > "$out/wide.config.json"
printf '{"geometry": "data/geometry/coating_pot_narrow.json", "cell_size": 0.0035, %s, "simulated_time_quick": 0.3}\n' "$load" \
  > "$out/narrow.config.json"
run() {  # pot speed
  local pot=$1 u=$2 f="$out/$1-$2.json"
  [ -s "$f" ] && return 0
  python3 -c "import json,sys; c=json.load(open(sys.argv[1])); c['inlet_velocities']=[float(sys.argv[2])]; print(json.dumps(c))" \
    "$out/$pot.config.json" "$u" > "$out/$pot-$u.config.json"
  OMP_NUM_THREADS=1 build/demcal lab mixing --params "$params" --complete-from "$out/paper-data.json" \
    --config "$out/$pot-$u.config.json" --json > "$f.part" 2> "$out/$pot-$u.log" && mv "$f.part" "$f"
  echo "mixing $pot pot, $u m/s: done"
}
export -f run
export out params
printf '%s\n' "wide 2" "wide 3.5" "wide 5" "wide 8" "narrow 2" "narrow 3.5" "narrow 5" "narrow 8" |
  xargs -P 2 -L 1 bash -c 'run $0 $1'
python3 experiments/airflow-validation/mixing_pots.py "$out"
