#!/usr/bin/env python3
"""Build one OpenFOAM case of the coating pot from the template in ./case.

The pot (data/geometry/coating_pot.json) is axisymmetric about z; it is meshed as a 2D axisymmetric
wedge: one cell thick, half-angle WEDGE_DEG on either side of the midplane y = 0, the axis collapsed
to a line (blockMesh turns the degenerate hexes next to it into prisms). The vertices sit at
(r, +-r tan(theta), z) so that the midplane y = 0 is at radius exactly r and the sampled lines on it
run from the axis to the true wall.

Three blocks stacked in z (column, cone, freeboard), each one block across the radius, so every
level has the same number nr of radial cells; the axial size is the column's radial size h = 25/nr mm.

Usage: build_case.py CASE_DIR --speed 5 [--nr 30] [--intensity 0.05] [--length-factor 0.07]
"""
import argparse
import json
import math
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
TEMPLATE = os.path.join(HERE, "case")
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
GEOMETRY = os.path.join(REPO, "data", "geometry", "coating_pot.json")

RHO = 1.205        # kg/m3
MU = 1.81e-5       # Pa s
NU = MU / RHO      # m2/s
CMU = 0.09
WEDGE_DEG = 2.5    # half-angle of the wedge (5 degrees in all)
NUDGE = 1e-7       # m: sample points on a boundary are moved this far inside the mesh

# The lines of profiles.csv (what demcal writes too).
CENTRE_DZ = 2.5    # mm
RADIAL_Z = (60.0, 140.0, 180.0)   # mm
RADIAL_DR = 1.0    # mm


def load_profile():
    """(z, r) in mm from the geometry file, or the brief's numbers if it is not there."""
    try:
        with open(GEOMETRY) as f:
            prof = json.load(f)["profile_mm"]
        return [(float(z), float(r)) for z, r in prof]
    except (OSError, KeyError, ValueError):
        return [(0.0, 25.0), (120.0, 25.0), (160.0, 50.0), (200.0, 50.0)]


def radius_at(profile, z):
    for (z0, r0), (z1, r1) in zip(profile, profile[1:]):
        if z0 <= z <= z1:
            return r0 + (r1 - r0) * (z - z0) / (z1 - z0)
    raise ValueError(f"z = {z} mm outside the pot")


def inlet_turbulence(u_in, intensity, length):
    k = 1.5 * (intensity * u_in) ** 2
    eps = CMU ** 0.75 * k ** 1.5 / length
    return k, eps


def line_points(profile):
    """{set name: [(r_mm, z_mm), ...]} for the sampled lines (nominal coordinates)."""
    z_top = profile[-1][0]
    sets = {}
    n = int(round(z_top / CENTRE_DZ))
    sets["centre"] = [(0.0, i * CENTRE_DZ) for i in range(n + 1)]
    for z in RADIAL_Z:
        rw = radius_at(profile, z)
        pts = [(i * RADIAL_DR, z) for i in range(int(math.floor(rw / RADIAL_DR + 1e-9)) + 1)]
        if rw - pts[-1][0] > 1e-9:
            pts.append((rw, z))       # the wall itself (37.5 mm at z = 140)
        sets[f"radial_z{int(round(z)):03d}"] = pts
    return sets


def inside(profile, r_mm, z_mm):
    """Metres, moved NUDGE inside the mesh where the nominal point is on its boundary."""
    r, z = r_mm * 1e-3, z_mm * 1e-3
    z_top = profile[-1][0] * 1e-3
    z = min(max(z, NUDGE), z_top - NUDGE)
    rw = radius_at(profile, z * 1e3) * 1e-3
    r = min(max(r, NUDGE), rw - NUDGE)
    return r, z


def sets_text(profile, sets):
    out = []
    for name, pts in sets.items():
        out.append(f"            {name}")
        out.append("            {")
        out.append("                type    cloud;")
        out.append("                axis    xyz;")
        out.append("                points")
        out.append("                (")
        for r_mm, z_mm in pts:
            r, z = inside(profile, r_mm, z_mm)
            out.append(f"                    ({r:.9g} 0 {z:.9g})")
        out.append("                );")
        out.append("            }")
    return "\n".join(out)


def radial_grading(r_col, nr, wall_cell):
    """blockMesh grading across the radius: uniform, or (wall_cell > 0, mm in the column) uniform
    inside and a geometric transition (ratio <= 1.25 per cell) to a wall cell of wall_cell, so that
    refining the mesh refines the interior but keeps the wall functions' first cell where it is."""
    h_uniform = r_col / nr
    if wall_cell <= 0 or wall_cell <= h_uniform * 1.0001:
        return "1", h_uniform, [i / nr for i in range(nr + 1)]
    for n_t in range(1, nr):
        n_i = nr - n_t
        lo, hi = 1e-6, h_uniform
        for _ in range(200):                  # interior size h: n_i h + sum_k h g^k = r_col
            h = 0.5 * (lo + hi)
            g = (wall_cell / h) ** (1.0 / n_t)
            total = n_i * h + sum(h * g ** k for k in range(1, n_t + 1))
            lo, hi = (h, hi) if total < r_col else (lo, h)
        if g <= 1.25:
            length_t = sum(h * g ** k for k in range(1, n_t + 1))
            grading = (f"(({(r_col - length_t) / r_col:.9g} {n_i} 1) "
                       f"({length_t / r_col:.9g} {n_t} {g ** (n_t - 1):.9g}))")
            sizes = [h] * n_i + [h * g ** k for k in range(1, n_t + 1)]
            faces = [0.0]
            for size in sizes:
                faces.append(faces[-1] + size / r_col)
            return grading, h, faces
    raise SystemExit(f"build_case.py: no radial grading for nr {nr}, wall cell {wall_cell} mm")


def block_mesh(profile, nr, wall_cell=0.0):
    grading, h_in, faces = radial_grading(profile[0][1], nr, wall_cell)
    h = profile[0][1] / nr       # mm: the nominal size 25/nr, the axial cell size of the column
    t = math.tan(math.radians(WEDGE_DEG))
    verts = []
    for z, r in profile:                       # per level: axis, wall at +y, wall at -y
        verts += [(0.0, 0.0, z), (r, r * t, z), (r, -r * t, z)]
    a = lambda i: 3 * i
    wp = lambda i: 3 * i + 1
    wm = lambda i: 3 * i + 2
    blocks, nz = [], []
    for i in range(len(profile) - 1):
        n = max(1, int(round((profile[i + 1][0] - profile[i][0]) / h)))
        nz.append(n)
        # local x1 = radial, x2 = axial, x3 = from +y to -y (right-handed); v4 = v0, v7 = v3 collapse
        blocks.append(f"    hex ({a(i)} {wp(i)} {wp(i+1)} {a(i+1)} {a(i)} {wm(i)} {wm(i+1)} {a(i+1)}) "
                      f"({nr} {n} 1) simpleGrading ({grading} 1 1)")
    last = len(profile) - 1
    walls = [f"            ({wp(i)} {wp(i+1)} {wm(i+1)} {wm(i)})" for i in range(last)]
    fronts = [f"            ({a(i)} {a(i+1)} {wp(i+1)} {wp(i)})" for i in range(last)]
    backs = [f"            ({a(i)} {wm(i)} {wm(i+1)} {a(i+1)})" for i in range(last)]
    axes = [f"            ({a(i)} {a(i+1)} {a(i+1)} {a(i)})" for i in range(last)]
    nl = "\n"
    text = f"""
convertToMeters 0.001;     // the coordinates below are in mm

// coating pot, r(z) through {profile}; wedge half-angle {WEDGE_DEG} deg
vertices
(
{nl.join(f"    ({x:.9g} {y:.9g} {z:.9g})    // {j}" for j, (x, y, z) in enumerate(verts))}
);

blocks
(
{nl.join(blocks)}
);

edges
(
);

boundary
(
    inlet
    {{
        type patch;
        faces
        (
            ({a(0)} {wp(0)} {wm(0)} {a(0)})
        );
    }}
    outlet
    {{
        type patch;
        faces
        (
            ({a(last)} {a(last)} {wm(last)} {wp(last)})
        );
    }}
    wall
    {{
        type wall;
        faces
        (
{nl.join(walls)}
        );
    }}
    front
    {{
        type wedge;
        faces
        (
{nl.join(fronts)}
        );
    }}
    back
    {{
        type wedge;
        faces
        (
{nl.join(backs)}
        );
    }}
    axis
    {{
        type empty;     // collapsed: no faces left after blockMesh
        faces
        (
{nl.join(axes)}
        );
    }}
);

mergePatchPairs
(
);
"""
    return text, nr * sum(nz), nz, h, h_in, faces


HEADER = """/*--------------------------------*- C++ -*----------------------------------*\\
  demcal airflow cross-check: coating pot, 2D axisymmetric wedge
  (written by build_case.py)
\\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    object      blockMeshDict;
}
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case_dir")
    ap.add_argument("--speed", type=float, required=True, help="inlet plug speed U_in, m/s")
    ap.add_argument("--nr", type=int, default=30, help="radial cells (column cell size 25/nr mm)")
    ap.add_argument("--intensity", type=float, default=0.05, help="inlet turbulence intensity I")
    ap.add_argument("--length-factor", type=float, default=0.07,
                    help="inlet mixing length = factor x inlet radius")
    ap.add_argument("--iterations", type=int, default=500,
                    help="SIMPLE iterations of the first chunk (run.sh raises endTime for more)")
    ap.add_argument("--tol-p", default="1e-5")
    ap.add_argument("--tol-ke", default="1e-6")
    ap.add_argument("--simplec", choices=("yes", "no"), default="yes")
    ap.add_argument("--outlet-u", choices=("zeroGradient", "pressureInletOutletVelocity"),
                    default="zeroGradient", help="velocity condition on the outlet")
    ap.add_argument("--wall-cell-mm", type=float, default=0.0,
                    help="radial size of the wall cell in the column, mm (0: uniform radial cells)")
    ap.add_argument("--wall", choices=("standard", "spalding"), default="standard",
                    help="nut on the wall: nutkWallFunction (standard) or nutUSpaldingWallFunction")
    args = ap.parse_args(argv)

    profile = load_profile()
    r_in = profile[0][1] * 1e-3
    length = args.length_factor * r_in
    k_in, eps_in = inlet_turbulence(args.speed, args.intensity, length)
    if args.simplec == "yes":
        relax = {"RELAX_P": "1", "RELAX_U": "0.9", "RELAX_KE": "0.8"}
    else:
        relax = {"RELAX_P": "0.3", "RELAX_U": "0.7", "RELAX_KE": "0.7"}
    subs = {
        "SOLVER": "simpleFoam", "END_TIME": str(args.iterations),
        "U_IN": f"{args.speed:.9g}", "K_IN": f"{k_in:.9g}", "EPS_IN": f"{eps_in:.9g}",
        "NU": f"{NU:.9g}", "CONSISTENT": args.simplec, "TOL_P": args.tol_p, "TOL_KE": args.tol_ke,
        **relax,
    }
    if args.wall == "standard":
        subs["WALL_NUT"] = ("        type            nutkWallFunction;\n"
                            "        value           uniform 0;")
    else:   # Spalding's single law for the whole inner layer: insensitive to where y+ falls
        subs["WALL_NUT"] = ("        type            nutUSpaldingWallFunction;\n"
                            "        value           uniform 0;")
    if args.outlet_u == "zeroGradient":
        subs["OUTLET_U"] = "        type            zeroGradient;"
    else:   # zero gradient where air leaves, the flux-normal velocity where it comes back in
        subs["OUTLET_U"] = ("        type            pressureInletOutletVelocity;\n"
                            "        value           uniform (0 0 0);")
    sets = line_points(profile)
    subs["SETS"] = sets_text(profile, sets)

    if os.path.exists(args.case_dir):
        shutil.rmtree(args.case_dir)
    for sub in ("0", "constant", "system"):
        src = os.path.join(TEMPLATE, sub)
        dst = os.path.join(args.case_dir, sub)
        os.makedirs(dst)
        for name in sorted(os.listdir(src)):
            with open(os.path.join(src, name)) as f:
                text = f.read()
            for key, val in subs.items():
                text = text.replace(f"@{key}@", val)
            if "@" in text.replace("@NAME@", ""):
                sys.exit(f"build_case.py: unfilled placeholder in {sub}/{name}")
            with open(os.path.join(dst, name), "w") as f:
                f.write(text)
    mesh, cells, nz, h, h_in, faces = block_mesh(profile, args.nr, args.wall_cell_mm)
    with open(os.path.join(args.case_dir, "system", "blockMeshDict"), "w") as f:
        f.write(HEADER + mesh)
    info = {"speed_m_s": args.speed, "nr": args.nr, "wall": args.wall, "nz": nz, "cells": cells,
            "cell_mm": h, "interior_radial_cell_mm": h_in, "wall_cell_mm": args.wall_cell_mm,
            "radial_faces": faces, "wedge_half_angle_deg": WEDGE_DEG,
            "intensity": args.intensity, "length_m": length, "k_in": k_in, "epsilon_in": eps_in,
            "nu": NU, "rho": RHO, "profile_mm": profile,
            "sets": {k: v for k, v in sets.items()}}
    with open(os.path.join(args.case_dir, "case.json"), "w") as f:
        json.dump(info, f, indent=1)
    print(f"{args.case_dir}: U_in {args.speed} m/s, {cells} cells ({args.nr} x {nz}), "
          f"k_in {k_in:.4g} m2/s2, eps_in {eps_in:.4g} m2/s3")


if __name__ == "__main__":
    main()
