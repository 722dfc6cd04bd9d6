#!/usr/bin/env bash
# Minimum fluidization of a bed of coating-powder parcels (issue 27): `demcal lab fluidization` with
# "bed": "powder" (600 parcels of 6 x 0.212 mm, coarse-grain drag) on the paper-data set, once without
# cohesion (powder-powder surface energy 0: the drag check against Ergun / Wen-Yu of the real powder)
# and once with the set's surface energy (JKR). Prints both curves; plots dP(U) with W/A.
# Usage: experiments/airflow-validation/fluidization_powder.sh [OUT] [PROFILE]   defaults: out/fluidization-powder, quick
set -euo pipefail
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
cd "$(dirname "$0")/../.."
out=${1:-out/fluidization-powder}
profile=${2:-quick}
mkdir -p "$out"
echo '{"bed": "powder"}' > "$out/powder.json"
build/demcal lab fluidization --paper-data --profile "$profile" --config "$out/powder.json" \
  --set powder-powder.surface_energy=0 --json > "$out/cohesionless.json"
# A cohesive bed may never carry its weight (it channels); demcal then refuses to read a U_mf and says so.
if ! build/demcal lab fluidization --paper-data --profile "$profile" --config "$out/powder.json" --json \
    > "$out/cohesive.json" 2> "$out/cohesive.err"; then
  echo "cohesive (the set's surface energy): $(tail -1 "$out/cohesive.err")"
fi
grep "fluidization step" "$out/cohesive.err" | sed 's/^/  /' || true
python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
for name in ("cohesionless", "cohesive"):
    path = f"{out}/{name}.json"
    if os.path.getsize(path) == 0: continue
    r = json.load(open(path))["result"]
    d, v = r["diagnostics"], {x["name"]: x["value"] for x in r["values"]}
    print(f"{name}: U_mf {v['minimum_fluidization_velocity']:.4f} m/s; Wen-Yu {d['umf_wen_yu_m_per_s']:.4f} ({d['umf_over_wen_yu']:.2f} x); "
          f"Ergun at eps {d['voidage_at_umf']:.3f}: {d['umf_ergun_m_per_s']:.4f} ({d['umf_over_ergun']:.2f} x); plateau "
          f"{v['plateau_over_weight']:.3f} W/A; {d['grains']} parcels of {d['grain_diameter_mm']:.3f} mm, {d['wall_time_s']:.0f} s wall")
    print("| U (m/s) | U / U_mf,WY | dP (Pa) | sd (Pa) | bed voidage | read |\n|---|---|---|---|---|---|")
    with open(f"{out}/{name}.dat", "w") as f:
        f.write(f"# U_m_per_s dP_Pa sd_Pa  (W/A = {d['weight_per_area_pa']:.6g} Pa)\n")
        for p in d["curve"]:
            print(f"| {p['velocity_m_per_s']:.4f} | {p['fraction_of_wen_yu']:.2f} | {p['pressure_drop_pa']:.1f} | "
                  f"{p['pressure_drop_sd_pa']:.1f} | {p['bed_voidage']:.3f} | {'preparation' if p['preparation'] else 'yes'} |")
            if not p["preparation"]: f.write(f"{p['velocity_m_per_s']:.6g} {p['pressure_drop_pa']:.6g} {p['pressure_drop_sd_pa']:.6g}\n")
    print()
    open(f"{out}/weight.txt", "w").write(f"{d['weight_per_area_pa']}\n")
PY
if command -v gnuplot > /dev/null; then
  wa=$(cat "$out/weight.txt")
  gnuplot <<GP
set terminal pngcairo size 800,560
set output "$out/fluidization_powder_dp.png"
set xlabel "superficial gas velocity U (m/s)"
set ylabel "bed pressure drop {/Symbol D}P (Pa)"
set key bottom right
set grid
plot "$out/cohesionless.dat" u 1:2:3 w yerrorlines t "powder parcels, no cohesion", \
     $wa w l dt 2 t "bed weight / area W/A"
GP
  echo "figure: $out/fluidization_powder_dp.png"
fi
