#!/usr/bin/env bash
# The paper's airflow validation (section 4) on a calibrated parameter set: suspension speeds per drag
# law (Figure 7's 2 and 8 m/s observations) and seed–powder mixing in the coating pot at 2, 3.5, 5 and
# 8 m/s (Figure 8). The set is a campaign's export; pairs the campaign did not calibrate (seed–seed,
# seed–steel) are completed from the paper's Table 3 (demcal export --paper-data).
# Usage: experiments/airflow-validation/run.sh [PARAMS] [OUT] [PROFILE]
#   defaults: experiments/paper/quick/parameters.json, out/airflow-validation, quick
set -euo pipefail
# Threads that wait at OpenMP barriers sleep instead of spinning: on a machine whose cores are busy
# with other work, spinning made a 0.01 s pot run take 87 s instead of 4 s (2 cores, 2026-12-14).
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
cd "$(dirname "$0")/../.."
params=${1:-experiments/paper/quick/parameters.json}
out=${2:-out/airflow-validation}
profile=${3:-quick}
mkdir -p "$out"
build/demcal export --paper-data -o "$out/paper-data.json" > /dev/null
build/demcal lab suspension --params "$params" --complete-from "$out/paper-data.json" --plots "$out/figures" \
  --json > "$out/suspension.json"
build/demcal lab suspension --params "$params" --complete-from "$out/paper-data.json" | grep -v '^  laws'
build/demcal lab mixing --params "$params" --complete-from "$out/paper-data.json" --profile "$profile" \
  --plots "$out/figures" --json > "$out/mixing.json"
python3 - "$out/mixing.json" <<'PY' 2>/dev/null || cat "$out/mixing.json" | head -c 2000
import json, sys
r = json.load(open(sys.argv[1]))["result"]
for v in r["values"]: print(f"  {v['name']} = {v['value']:.4g} {v['unit']}")
d = r["diagnostics"]
for k in ("seeds", "powder_parcels", "gas_cells", "gas", "bin_size_mm", "simulated_time_s", "dem_steps", "wall_time_s"):
    print(f"  {k}: {d[k]}")
for s in d["speeds"]:
    print(f"  {s['inlet_velocity_m_per_s']:>4} m/s: final M {s['final_lacey']:.3f}, C_v {s['final_powder_cv']:.3f}, "
          f"seeds at {s['mean_seed_height_mm']:.1f} mm, powder at {s['mean_powder_height_mm']:.1f} mm, {s['wall_time_s']:.0f} s")
PY
echo "figures: $out/figures"
