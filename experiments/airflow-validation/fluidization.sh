#!/usr/bin/env bash
# Minimum fluidization of the seed bed (issue 27): the defluidization curve dP(U) of `demcal lab
# fluidization` on the paper-data set with the model-B drag coefficient (the default) and with the model-A one
# the coupling used before 2026-12-25 ("model_b_drag": false); the table of both and a plot of dP against U with W/A.
# Usage: experiments/airflow-validation/fluidization.sh [OUT] [PROFILE]   defaults: out/fluidization, quick
set -euo pipefail
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
cd "$(dirname "$0")/../.."
out=${1:-out/fluidization}
profile=${2:-quick}
mkdir -p "$out"
echo '{"model_b_drag": false}' > "$out/model_a.json"
# CPU seconds of each run (user + system) go to $out/<name>.cpu.
/usr/bin/time -f "%U %S" -o "$out/fluidization.cpu" \
  build/demcal lab fluidization --paper-data --profile "$profile" --config "$out/model_a.json" --json > "$out/fluidization.json"
/usr/bin/time -f "%U %S" -o "$out/fluidization_model_b.cpu" \
  build/demcal lab fluidization --paper-data --profile "$profile" --json > "$out/fluidization_model_b.json"
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
runs = [("model-A coefficient (model_b_drag false)", "fluidization"), ("model-B (default)", "fluidization_model_b")]
for label, name in runs:
    d = json.load(open(f"{out}/{name}.json"))["result"]["diagnostics"]
    v = {x["name"]: x["value"] for x in json.load(open(f"{out}/{name}.json"))["result"]["values"]}
    print(f"{label}: U_mf {v['minimum_fluidization_velocity']:.3f} m/s; Wen-Yu {d['umf_wen_yu_m_per_s']:.3f} "
          f"({d['umf_over_wen_yu']:.2f} x); Ergun at eps {d['voidage_at_umf']:.3f}, psi {d['sphericity']:.3f}: "
          f"{d['umf_ergun_m_per_s']:.3f} ({d['umf_over_ergun']:.2f} x); plateau {d['plateau_pa']:.1f} Pa over "
          f"{d['plateau_points']} steps vs W/A {d['weight_per_area_pa']:.1f} Pa ({v['plateau_over_weight']:.3f}); "
          f"line {d['fixed_bed_line_pa']} Pa on {d['fixed_bed_points']} steps; {d['grains']} {d['bed']}, {d['wall_time_s']:.0f} s wall, "
          f"{sum(map(float, open(f'{out}/{name}.cpu').read().split())):.0f} CPU s")
    print("| U (m/s) | U / U_mf,WY | dP (Pa) | sd (Pa) | bed voidage | bed height (mm) |\n|---|---|---|---|---|---|")
    with open(f"{out}/{name}.dat", "w") as f:
        f.write(f"# U_m_per_s dP_Pa sd_Pa  (W/A = {d['weight_per_area_pa']:.6g} Pa)\n")
        for p in d["curve"]:
            print(f"| {p['velocity_m_per_s']:.3f} | {p['fraction_of_wen_yu']:.1f} | {p['pressure_drop_pa']:.1f} | "
                  f"{p['pressure_drop_sd_pa']:.1f} | {p['bed_voidage']:.3f} | {p['bed_height_mm']:.1f} |")
            f.write(f"{p['velocity_m_per_s']:.6g} {p['pressure_drop_pa']:.6g} {p['pressure_drop_sd_pa']:.6g}\n")
    print()
PY
wa=$(python3 -c "import json;print(json.load(open('$out/fluidization.json'))['result']['diagnostics']['weight_per_area_pa'])")
if command -v gnuplot > /dev/null; then
  gnuplot <<GP
set terminal pngcairo size 800,560
set output "$out/fluidization_dp.png"
set xlabel "superficial gas velocity U (m/s)"
set ylabel "bed pressure drop {/Symbol D}P (Pa)"
set key top left
set grid
plot "$out/fluidization.dat" u 1:2:3 w yerrorlines t "model-A {/Symbol b} in a -{/Symbol \321}p gas (before 2026-12-25)", \
     "$out/fluidization_model_b.dat" u 1:2:3 w yerrorlines t "model\\\_b\\\_drag ({/Symbol b}/{/Symbol e})", \
     $wa w l dt 2 t "W/A"
GP
  echo "figure: $out/fluidization_dp.png"
fi
