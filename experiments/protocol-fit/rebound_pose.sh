#!/usr/bin/env bash
# demcal protocol-fit on the paper's Table 4 rebound sweep with the release pose as the protocol: the seed
# lying flat, tilted from the vertical by up to tilt_max_deg (0: dropped flat, 180: uniform), at the
# default 150 mm drop and at the drop height given as $2 (mm). Quick profile, 4 seeds per grid point.
# Usage: experiments/protocol-fit/rebound_pose.sh [out-dir] [drop-mm]   (from the repository root, after setup)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-experiments/protocol-fit/last}
drop_mm=${2:-250}
mkdir -p "$out"
values=0.10,0.15,0.20,0.25,0.30,0.35
reference=2.499,4.615,6.09,8.502,9.809,13.39
python3 -c "import json; print(json.dumps({'drop_height': $drop_mm / 1000}))" > "$out/rebound-drop.json"
{
  echo "# The rebound release pose against the paper's Table 4 (quick profile, 4 seeds per grid point)"
  echo
  echo "## drop height 150 mm (the default)"
  echo
  build/demcal protocol-fit rebound --paper-data --parameter seed-powder.restitution --values "$values" \
    --reference "$reference" --protocol tilt_max_deg --range 0,180 --points 7 --replicates 4 --plots "$out/rebound-pose"
  echo
  echo "## drop height $drop_mm mm"
  echo
  build/demcal protocol-fit rebound --paper-data --config "$out/rebound-drop.json" --parameter seed-powder.restitution \
    --values "$values" --reference "$reference" --protocol tilt_max_deg --range 0,180 --points 7 --replicates 4 \
    --plots "$out/rebound-pose-$drop_mm"
} | tee "$out/rebound-pose.md"
