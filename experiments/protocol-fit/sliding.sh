#!/usr/bin/env bash
# demcal protocol-fit on the paper's Table 4 sliding sweep (mu_s 0.70..0.80 -> 20.4..37.8 deg): which onset
# threshold, tilt rate or glued-bed sphere size makes demcal's tilting-plate curve match it. The incline test has
# no random part, so every fit states the reference's sd (0.5 deg, the printed values' reading precision; the
# paper gives none). Quick profile (seed G capped at 5e6 Pa) tilted from 0 deg, as the paper's sweep starts below
# 20 deg; --replicates is at least 2, and the two seeds of a deterministic test repeat each other.
# Usage: experiments/protocol-fit/sliding.sh [out-dir]   (from the repository root, after setup)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-experiments/protocol-fit/last}
mkdir -p "$out"
echo '{"start_angle_quick_deg": 0}' > "$out/incline-wall.json"
echo '{"start_angle_quick_deg": 0, "plate": "bed"}' > "$out/incline-bed.json"
common=(--paper-data --parameter seed-powder.static_friction --values 0.70,0.72,0.74,0.76,0.78,0.80
        --reference 20.4,22.86,24.12,29.04,32.76,37.8 --reference-sd 0.5 --replicates 2 --jobs 2)
{
  echo "# demcal protocol-fit: the paper's sliding curve (quick profile, tilted from 0°)"
  echo
  echo "## 1. incline on the powder wall: the onset threshold (displacement relative to the plate, m)"
  echo
  build/demcal protocol-fit incline "${common[@]}" --config "$out/incline-wall.json" --protocol threshold --range 0.0001,0.005 --points 6 \
    --store "$out/sliding-threshold.sqlite" --plots "$out/sliding-threshold"
  echo
  echo "## 2. incline on the powder wall: the tilt rate (deg/s)"
  echo
  build/demcal protocol-fit incline "${common[@]}" --config "$out/incline-wall.json" --protocol tilt_rate_quick_deg_per_s --range 1,10 --points 4 \
    --store "$out/sliding-tilt-rate.sqlite" --plots "$out/sliding-tilt-rate"
  echo
  echo "## 3. incline on a glued bed of powder spheres: the spheres' diameter (m)"
  echo
  build/demcal protocol-fit incline "${common[@]}" --config "$out/incline-bed.json" --protocol bed_diameter \
    --range 0.0002,0.002 --points 5 --store "$out/sliding-bed.sqlite" --plots "$out/sliding-bed"
} | tee "$out/sliding.md"
