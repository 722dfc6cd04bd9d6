#!/usr/bin/env bash
# The empty coating pot's gas field at 2, 3.5, 5 and 8 m/s (demcal lab pot-flow), written as the CSV
# files the OpenFOAM comparison reads (openfoam/compare.py): OUT/profiles.csv, OUT/pressure.csv,
# OUT/runs.csv.
# Usage: experiments/airflow-validation/pot_flow.sh [OUT] [TURBULENCE] [CELL_MM]
#   defaults: out/pot-flow/demcal-k-epsilon, k-epsilon, 5 (the mixing test's grid)
set -euo pipefail
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
cd "$(dirname "$0")/../.."
turbulence=${2:-k-epsilon}
cell_mm=${3:-5}
out=${1:-out/pot-flow/demcal-$turbulence}
mkdir -p "$out"
for u in 2 3.5 5 8; do
  printf '{"inlet_velocity": %s, "turbulence": "%s", "cell_size": %s, "progress": false}\n' "$u" "$turbulence" \
    "$(python3 -c "print($cell_mm / 1000)")" > "$out/config-$u.json"
  build/demcal lab pot-flow --paper-data --config "$out/config-$u.json" --json > "$out/pot-flow-$u.json"
  echo "pot-flow $u m/s ($turbulence, $cell_mm mm cells): done"
done
python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
speeds = ["2", "3.5", "5", "8"]
with open(os.path.join(out, "profiles.csv"), "w") as p, open(os.path.join(out, "pressure.csv"), "w") as q, \
     open(os.path.join(out, "runs.csv"), "w") as runs:
    p.write("speed_m_s,line,z_mm,r_mm,u_z_m_s,u_r_m_s,k_m2_s2\n")
    q.write("speed_m_s,dp_pa\n")
    runs.write("speed_m_s,solver,cells,iterations,wall_s,converged\n")
    cell = lambda v: "" if v is None else f"{v:.6g}"
    for s in speeds:
        r = json.load(open(os.path.join(out, f"pot-flow-{s}.json")))["result"]
        d = r["diagnostics"]
        c = d["centre"]
        for z, uz, ur, k in zip(c["z_mm"], c["u_z"], c["u_r"], c["k"]):
            p.write(f"{s},centre,{z:.4g},0,{cell(uz)},{cell(ur)},{cell(k)}\n")
        for line in ("radial_z060", "radial_z140", "radial_z180"):
            l = d[line]
            for rr, uz, ur, k in zip(l["r_mm"], l["u_z"], l["u_r"], l["k"]):
                p.write(f"{s},{line},{l['z_mm']:.4g},{rr:.4g},{cell(uz)},{cell(ur)},{cell(k)}\n")
        dp = next(v["value"] for v in r["values"] if v["name"] == "pressure_drop")
        q.write(f"{s},{dp:.6g}\n")
        runs.write(f"{s},demcal {d['gas']['model']},{d['gas_cells']},{d['gas_steps']},{d['wall_time_s']:.1f},"
                   f"averaged over {d['averaged_over_s']:.3g} s\n")
        print(f"  {s:>4} m/s: dp {dp:7.3f} Pa; centre u_z " +
              ", ".join(f"{v['value']:.3f}" for v in r["values"] if v["name"].startswith("centre")) +
              f" m/s at 60/140/180 mm; {d['gas_steps']} steps, {d['wall_time_s']:.0f} s")
PY
