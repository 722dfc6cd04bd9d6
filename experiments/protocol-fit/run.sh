#!/usr/bin/env bash
# demcal protocol-fit on two sweeps: (1) rolling's release_height recovered from a rolling sweep demcal made itself
# at 50 mm with seeds the fit does not use; (2) the drop height the paper's Table 4 rebound sweep asks of demcal's
# seed clump. Usage: experiments/protocol-fit/run.sh [out-dir]   (from the repository root, after setup; ~4.5 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-experiments/protocol-fit/last}
mkdir -p "$out"
echo '{"release_height": 0.05}' > "$out/rolling-50mm.json"
values=(0.05 0.20 0.35)
means=() ; ses=()
for mu in "${values[@]}"; do
  # The reference: the mean of 4 seeded runs (seeds 101..104) at 50 mm, its se as the reference's sd.
  json=$(build/demcal lab rolling --paper-data --config "$out/rolling-50mm.json" --set seed-powder.rolling_friction="$mu" \
           --replicates 4 --seed 101 --json 2>/dev/null)
  means+=("$(python3 -c 'import json,sys; print("%.4f" % (json.load(sys.stdin)["responses"][0]["mean"] * 1e3))' <<<"$json")")
  ses+=("$(python3 -c 'import json,sys; print("%.4f" % (json.load(sys.stdin)["responses"][0]["se"] * 1e3))' <<<"$json")")
done
join() { local IFS=,; echo "$*"; }
{
  echo "# demcal protocol-fit experiments (quick profile)"
  echo
  echo "## 1. rolling: release_height from demcal's own sweep at 50 mm (reference seeds 101..104)"
  echo
  build/demcal protocol-fit rolling --paper-data --parameter seed-powder.rolling_friction --values "$(join "${values[@]}")" \
    --reference "$(join "${means[@]}")" --reference-sd "$(join "${ses[@]}")" \
    --protocol release_height --range 0.03,0.08 --points 5 --replicates 4 --plots "$out/rolling"
  echo
  echo "## 2. rebound: the drop height of the paper's Table 4 sweep, seed clump in random orientations"
  echo
  build/demcal protocol-fit rebound --paper-data --parameter seed-powder.restitution \
    --values 0.10,0.15,0.20,0.25,0.30,0.35 --reference 2.499,4.615,6.09,8.502,9.809,13.39 \
    --protocol drop_height --range 0.06,0.25 --points 7 --replicates 4 --plots "$out/rebound"
  echo
  echo "## 3. rolling: the incline angle of the paper's Table 4 rolling sweep"
  echo
  build/demcal protocol-fit rolling --paper-data --parameter seed-powder.rolling_friction \
    --values 0.20,0.22,0.24,0.26,0.28,0.30 --reference 114.6,93.12,81.51,63.08,56,39.88 \
    --protocol incline_angle_deg --range 20,40 --points 6 --replicates 4 --plots "$out/rolling-paper"
} | tee "$out/output.md"
