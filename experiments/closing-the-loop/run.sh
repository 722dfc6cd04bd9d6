#!/usr/bin/env bash
# Runs every case of this experiment: synthetic data from a truth (demcal synth), then the loop.
# Usage: experiments/closing-the-loop/run.sh [OUT]   (default OUT: out/closing-the-loop)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-out/closing-the-loop}
mkdir -p "$out"
run() {  # name truth config
  build/demcal synth "experiments/closing-the-loop/$2" -o "$out/$1-measurements.json" > /dev/null
  echo "== $1: $2 with $3"
  build/demcal loop "experiments/closing-the-loop/$3" "$out/$1-measurements.json" --out "$out/$1" --quiet | grep -v '^figure:'
  grep '^Wall time' "$out/$1/report.md"
}
run drag truth-drag.json config.json
run restitution truth-restitution.json config.json
run none truth-none.json config.json
run drag-not-a-candidate truth-drag.json config-no-drag.json
run moisture truth-moisture.json config-incline.json
run adhesion truth-adhesion.json config.json
run offset truth-offset.json config-two-tests.json
# The real seed clump (4 random orientations per run, the same at every parameter value).
run drag-seed truth-drag-seed.json config-seed.json
run restitution-seed truth-restitution-seed.json config-seed.json
run none-seed truth-none-seed.json config-seed.json
