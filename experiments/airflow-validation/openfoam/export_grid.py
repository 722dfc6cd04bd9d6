#!/usr/bin/env python3
"""Write an OpenFOAM solution of the pot onto a 3D Cartesian grid as CSV (one route to use it elsewhere).

Usage: export_grid.py CASE_DIR OUT.csv [--cell-mm 5]

CASE_DIR is a finished case of run.sh (e.g. /tmp/demcal-openfoam/u3.5_nr60). The grid is the cell
centres of a box of cubes of --cell-mm around the pot (x, y in [-R_max, R_max], z in [0, H]); for each
centre inside the pot the axisymmetric solution is read at r = sqrt(x^2 + y^2) and turned into Cartesian
components: u_x = u_r x / r, u_y = u_r y / r. Columns: x_m,y_m,z_m,u_x_m_s,u_y_m_s,u_z_m_s,k_m2_s2,p_pa
(static pressure, rho x kinematic p, 0 at the outlet). Centres outside the pot are left out.
"""
import argparse
import csv
import json
import math
import os

from extract import CaseField


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case_dir")
    ap.add_argument("out_csv")
    ap.add_argument("--cell-mm", type=float, default=5.0)
    args = ap.parse_args()
    with open(os.path.join(args.case_dir, "case.json")) as f:
        info = json.load(f)
    field = CaseField(args.case_dir, info)
    rho = info["rho"]
    h = args.cell_mm * 1e-3
    r_max = max(r for _, r in info["profile_mm"]) * 1e-3
    height = field.height
    n_xy, n_z = int(round(2 * r_max / h)), int(round(height / h))
    written = 0
    with open(args.out_csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x_m", "y_m", "z_m", "u_x_m_s", "u_y_m_s", "u_z_m_s", "k_m2_s2", "p_pa"])
        for kz in range(n_z):
            z = (kz + 0.5) * height / n_z
            rw = field.radius(z)
            for jy in range(n_xy):
                y = -r_max + (jy + 0.5) * 2 * r_max / n_xy
                for ix in range(n_xy):
                    x = -r_max + (ix + 0.5) * 2 * r_max / n_xy
                    r = math.hypot(x, y)
                    if r > rw:
                        continue
                    uz, ur, k, p = field.sample(r, z)
                    ux, uy = (ur * x / r, ur * y / r) if r > 0 else (0.0, 0.0)
                    w.writerow([f"{x:.6g}", f"{y:.6g}", f"{z:.6g}", f"{ux:.6g}", f"{uy:.6g}", f"{uz:.6g}",
                                f"{k:.6g}", f"{rho * p:.6g}"])
                    written += 1
    print(f"export_grid.py: {written} points inside the pot ({n_xy} x {n_xy} x {n_z} grid) -> {args.out_csv}")


if __name__ == "__main__":
    main()
