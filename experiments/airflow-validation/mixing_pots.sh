#!/usr/bin/env bash
# Seed-powder mixing at 2, 3.5, 5 and 8 m/s in two coating pots (issue 27): the assumed pot
# (data/geometry/coating_pot.json, 50 mm column, 5 mm gas cells) and the same pot with its radii halved
# (coating_pot_narrow.json, 3.5 mm cells: 7 across the column as the wide pot's 10), each with the paper
# profile's load (500 seeds, 5,000 parcels) at the quick profile's contact stiffness, k-epsilon gas,
# a layered start. The wide pot runs 0.5 s, the narrow 0.3 s; both are compared over 0.18-0.30 s too.
# The two pots run at once, one thread each; a pot whose JSON exists is not rerun.
# Usage: experiments/airflow-validation/mixing_pots.sh [PARAMS] [OUT]
#   defaults: experiments/paper/quick/parameters.json, out/mixing-pots
set -euo pipefail
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
cd "$(dirname "$0")/../.."
params=${1:-experiments/paper/quick/parameters.json}
out=${2:-out/mixing-pots}
mkdir -p "$out"
build/demcal export --paper-data -o "$out/paper-data.json" > /dev/null
printf '{"seeds_quick": 500, "powder_quick": 5000, "simulated_time_quick": 0.5}\n' > "$out/wide.config.json"
printf '{"geometry": "data/geometry/coating_pot_narrow.json", "cell_size": 0.0035, "seeds_quick": 500, "powder_quick": 5000, "simulated_time_quick": 0.3}\n' \
  > "$out/narrow.config.json"
for pot in wide narrow; do
  [ -s "$out/$pot.json" ] && continue
  OMP_NUM_THREADS=1 build/demcal lab mixing --params "$params" --complete-from "$out/paper-data.json" \
    --config "$out/$pot.config.json" --plots "$out/$pot-figures" --json > "$out/$pot.json.part" 2> "$out/$pot.log" &&
    mv "$out/$pot.json.part" "$out/$pot.json" &
done
wait
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
def window_mean(s, t0, t1):
    v = [m for t, m in zip(s["time_s"], s["lacey"]) if m is not None and t0 - 1e-9 <= t <= t1 + 1e-9]
    return sum(v) / len(v) if v else float("nan")
print("| pot | inlet speed (m/s) | Lacey M, last 40 % | M over 0.18-0.30 s | peak M (at s) | powder C_v, last 40 % | seeds' mean height (mm) | powder's (mm) | wall s |")
print("|---|---|---|---|---|---|---|---|---|")
for pot in ("wide", "narrow"):
    r = json.load(open(f"{out}/{pot}.json"))["result"]
    d = r["diagnostics"]
    best = next(v["value"] for v in r["values"] if v["name"] == "best_inlet_velocity")
    for s in d["speeds"]:
        ms = [(m, t) for t, m in zip(s["time_s"], s["lacey"]) if m is not None]
        peak = max(ms) if ms else (float("nan"), float("nan"))
        print(f"| {pot} ({d['pot']}, {d['gas']['cell_size_mm']:.1f} mm cells, {d['simulated_time_s']} s) | {s['inlet_velocity_m_per_s']}"
              f"{' (best)' if s['inlet_velocity_m_per_s'] == best else ''} | {s['final_lacey']:.3f} | {window_mean(s, 0.18, 0.30):.3f} | "
              f"{peak[0]:.3f} ({peak[1]:.2f}) | {s['final_powder_cv']:.3f} | {s['mean_seed_height_mm']:.1f} | {s['mean_powder_height_mm']:.1f} | "
              f"{s['wall_time_s']:.0f} |")
    print(f"\n{pot}: {d['seeds']} seeds, {d['powder_parcels']} parcels, {d['gas_cells']} gas cells, {d['dem_steps']} DEM steps, "
          f"gas {d['gas']}, {d['wall_time_s']:.0f} s wall; best speed {best} m/s (paper: {d['paper_best_inlet_velocity_m_per_s']})\n")
PY
