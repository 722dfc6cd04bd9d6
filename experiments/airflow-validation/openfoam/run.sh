#!/usr/bin/env bash
# OpenFOAM cross-check of demcal's gas solver in the coating pot: steady RANS (simpleFoam, standard
# k-epsilon, standard wall functions) on a 2D axisymmetric wedge, inlet speeds 2, 3.5, 5 and 8 m/s, and a
# grid study at one speed. Serial: one core, never in parallel.
#
# Usage: experiments/airflow-validation/openfoam/run.sh [OUT]
#   OUT defaults to experiments/airflow-validation/openfoam/output; the CSV files go to OUT/openfoam/.
# Inputs (environment, defaults in brackets):
#   SPEEDS ["2 3.5 5 8"] inlet plug speeds, m/s        NR [60] radial cells of the production mesh
#   GRID_SPEED [5] GRID_NR ["15 30 60"] grid study: the interior refined, the wall cell kept
#   NEARWALL_NR ["15 30 60"] the same speed on uniform radial cells: the wall cell refined too
#     (the wall functions' sensitivity to the first cell; "" skips either study)
#   TURB_I [0.05] inlet turbulence intensity          TURB_L_FACTOR [0.07] mixing length / inlet radius
#   CHUNK [500] MAX_ITER [8000] SIMPLE iterations per chunk and in all
#   WALL [standard] nut on the wall: standard (nutkWallFunction) or spalding (nutUSpaldingWallFunction)
#   WALL_CELL_MM [1.6667] radial size of the wall cell in the column (the cone and freeboard scale it
#     with the radius; 0: uniform radial cells). Refining NR refines the interior only (see README).
#   OPENFOAM_WORK [/tmp/demcal-openfoam] where the cases run (time directories stay out of the repository)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
OUT="${1:-$here/output}"
dest="$OUT/openfoam"
SPEEDS="${SPEEDS-2 3.5 5 8}"
NR="${NR:-60}"
GRID_SPEED="${GRID_SPEED:-5}"
GRID_NR="${GRID_NR-15 30 60}"
NEARWALL_NR="${NEARWALL_NR-15 30 60}"
TURB_I="${TURB_I:-0.05}"
TURB_L_FACTOR="${TURB_L_FACTOR:-0.07}"
CHUNK="${CHUNK:-500}"
MAX_ITER="${MAX_ITER:-8000}"
WORK="${OPENFOAM_WORK:-/tmp/demcal-openfoam}"
WALL="${WALL:-standard}"
WALL_CELL_MM="${WALL_CELL_MM-1.6667}"

. "$here/env.sh"
command -v simpleFoam >/dev/null || { echo "run.sh: OpenFOAM not found; run $here/setup.sh first" >&2; exit 1; }
mkdir -p "$dest" "$WORK"

now() { date +%s.%N; }

# run_case NAME SPEED NR: build, mesh, and iterate in chunks of CHUNK until simpleFoam's residualControl
# is met or the probes have settled (extract.py --drift), at most MAX_ITER iterations.
run_case() {
    local name="$1" speed="$2" nr="$3" wall_cell="${4-$WALL_CELL_MM}" dir="$WORK/$1" end t0 t1 drift
    python3 "$here/build_case.py" "$dir" --speed "$speed" --nr "$nr" --intensity "$TURB_I" \
        --length-factor "$TURB_L_FACTOR" --iterations "$CHUNK" --wall "$WALL" \
        --wall-cell-mm "$wall_cell"
    (cd "$dir" && blockMesh > log.blockMesh 2>&1 && checkMesh > log.checkMesh 2>&1 \
        && postProcess -func writeCellCentres -time 0 > log.writeCellCentres 2>&1) \
        || { echo "run.sh: meshing $name failed, see $dir/log.*" >&2; exit 1; }
    grep -q "Mesh OK" "$dir/log.checkMesh" || { echo "run.sh: checkMesh $name failed" >&2; exit 1; }
    : > "$dir/log.simpleFoam"
    end="$CHUNK"
    t0="$(now)"
    while :; do
        if ! (cd "$dir" && simpleFoam >> log.simpleFoam 2>&1); then
            tail -30 "$dir/log.simpleFoam" >&2
            echo "run.sh: simpleFoam failed for $name" >&2
            exit 1
        fi
        if grep -q "SIMPLE solution converged" "$dir/log.simpleFoam"; then
            echo "  $name: residualControl met"; break
        fi
        if drift="$(python3 "$here/extract.py" --drift "$dir")"; then
            echo "  $name: probes settled after $end iterations (drift $drift % of U_in)"; break
        fi
        if [ "$end" -ge "$MAX_ITER" ]; then
            echo "  $name: NOT converged after $end iterations (drift $drift % of U_in)"; break
        fi
        echo "  $name: $end iterations, drift $drift % of U_in: going on"
        # purgeWrite forgets the times of earlier chunks: keep 0 and the latest only
        (cd "$dir" && ls -d [0-9]* | grep -v '^0$' | sort -g | head -n -1 | xargs -r rm -rf)
        end=$((end + CHUNK))
        sed -i "s/^endTime .*/endTime         $end;/" "$dir/system/controlDict"
    done
    t1="$(now)"
    python3 -c "print(f'{$t1 - $t0:.1f}')" > "$dir/wall_s.txt"
    echo "  $name: $(cat "$dir/wall_s.txt") s"
}

cases=()
for s in $SPEEDS; do      # SPEEDS="" runs the grid study only
    name="u${s}_nr${NR}"
    echo "== U_in $s m/s, nr $NR"
    run_case "$name" "$s" "$NR"
    cases+=("$WORK/$name")
done
[ "${#cases[@]}" -eq 0 ] || python3 "$here/extract.py" "$dest" "${cases[@]}"

if [ -n "$GRID_NR" ]; then
    grid=()
    for nr in $GRID_NR; do
        name="u${GRID_SPEED}_nr${nr}"
        if [[ ! " ${cases[*]} " == *" $WORK/$name "* ]]; then
            echo "== grid study: U_in $GRID_SPEED m/s, nr $nr"
            run_case "$name" "$GRID_SPEED" "$nr"
        fi
        grid+=("$WORK/$name")
    done
    python3 "$here/extract.py" --grid "$dest/grid_study.csv" "${grid[@]}"
fi
if [ -n "$NEARWALL_NR" ]; then
    nearwall=()
    for nr in $NEARWALL_NR; do
        name="u${GRID_SPEED}_nr${nr}_uniform"
        echo "== near-wall study: U_in $GRID_SPEED m/s, nr $nr, uniform radial cells"
        run_case "$name" "$GRID_SPEED" "$nr" 0
        nearwall+=("$WORK/$name")
    done
    python3 "$here/extract.py" --grid-nogci "$dest/nearwall_study.csv" "${nearwall[@]}"
fi
{
    echo "openfoam_version,$WM_PROJECT_VERSION (Debian package $(dpkg-query -W -f='${Version}' openfoam 2>/dev/null || echo '?'))"
    echo "turbulence_intensity,$TURB_I"
    echo "mixing_length_over_inlet_radius,$TURB_L_FACTOR"
    echo "production_nr,$NR"
    echo "wall_nut,$WALL"
    echo "wall_cell_mm,$WALL_CELL_MM"
    echo "date,$(date -u +%Y-%m-%dT%H:%MZ)"
} > "$dest/settings.csv"
echo "run.sh: wrote $dest/{profiles,pressure,runs,convergence,grid_study,grid_study_gci,nearwall_study,settings}.csv"
