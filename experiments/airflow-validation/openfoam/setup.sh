#!/usr/bin/env bash
# Installs OpenFOAM (Debian's package, v1912) and checks that its solvers run. Idempotent.
# Usage: experiments/airflow-validation/openfoam/setup.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if ! command -v simpleFoam >/dev/null 2>&1; then
    SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq openfoam
fi
for tool in gnuplot python3; do
    command -v "$tool" >/dev/null 2>&1 || echo "setup.sh: warning: $tool not found (compare.py needs gnuplot for figures)" >&2
done
. "$here/env.sh"
# A solver that starts without the etc/ files fails with "Could not find mandatory etc entry 'controlDict'".
simpleFoam -help >/dev/null
echo "OpenFOAM $WM_PROJECT_VERSION ready (binaries in $(dirname "$(command -v simpleFoam)"), WM_PROJECT_DIR=$WM_PROJECT_DIR)"
