#!/usr/bin/env python3
"""Compare demcal's gas field in the coating pot with the OpenFOAM k-epsilon reference.

Usage: compare.py DEMCAL_DIR OPENFOAM_DIR OUT.md

Both directories hold profiles.csv (speed_m_s,line,z_mm,r_mm,u_z_m_s,u_r_m_s,k_m2_s2; lines centre,
radial_z060, radial_z140, radial_z180) and pressure.csv (speed_m_s,dp_pa). demcal's k column may be
empty. demcal's values are interpolated linearly onto OpenFOAM's points (never extrapolated: points
outside demcal's range are left out and counted). OUT.md gets one table per speed; the figures
(PNG, gnuplot pngcairo) are written beside it as OUT_u<speed>.png. Only the standard library is used.
"""
import csv
import math
import os
import shutil
import subprocess
import sys
import tempfile

RHO = 1.205   # kg/m3, the air of both codes
LINES = ("centre", "radial_z060", "radial_z140", "radial_z180")
CENTRE_Z = (60.0, 140.0, 180.0)
TITLES = {"centre": "centre line (r = 0)", "radial_z060": "z = 60 mm (column)",
          "radial_z140": "z = 140 mm (cone)", "radial_z180": "z = 180 mm (freeboard)"}


def speed_key(v):
    return round(float(v), 6)


def read_profiles(directory):
    path = os.path.join(directory, "profiles.csv")
    data = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            s = speed_key(row["speed_m_s"])
            line = row["line"].strip()
            coord = float(row["z_mm"]) if line == "centre" else float(row["r_mm"])
            uz = row["u_z_m_s"].strip()
            if uz == "":
                continue
            data.setdefault(s, {}).setdefault(line, []).append((coord, float(uz)))
    for lines in data.values():
        for pts in lines.values():
            pts.sort()
    return data


def read_pressure(directory):
    out = {}
    path = os.path.join(directory, "pressure.csv")
    if not os.path.exists(path):
        return out
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row["dp_pa"].strip():
                out[speed_key(row["speed_m_s"])] = float(row["dp_pa"])
    return out


def interp(pts, x):
    """Linear interpolation in sorted (x, y) points; None outside their range."""
    if not pts or x < pts[0][0] - 1e-9 or x > pts[-1][0] + 1e-9:
        return None
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if x0 - 1e-9 <= x <= x1 + 1e-9:
            return y0 if x1 == x0 else y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return pts[0][1]          # a single point equal to x


def value_at(pts, x):
    """A line's own value at x (its point, or its interpolation between two)."""
    return interp(pts, x)


def pct(v):
    return "–" if v is None else f"{v:+.1f} %"


def num(v, digits=3):
    return "–" if v is None else f"{v:.{digits}f}"


def compare_speed(speed, dem, of, dp_dem, dp_of):
    """Markdown lines for one speed, and a dict of the numbers."""
    u_in = speed
    md = [f"### U_in = {speed:g} m/s", ""]
    res = {"centre": {}, "rms": {}, "dp": (dp_dem, dp_of)}
    md += ["| centre line | demcal u_z (m/s) | OpenFOAM u_z (m/s) | difference (% of U_in) |",
           "|---|---|---|---|"]
    for z in CENTRE_Z:
        o = value_at(of.get("centre", []), z)
        d = interp(dem.get("centre", []), z)
        diff = None if (o is None or d is None) else 100.0 * (d - o) / u_in
        res["centre"][z] = (d, o, diff)
        md.append(f"| z = {z:g} mm | {num(d)} | {num(o)} | {pct(diff)} |")
    md += ["", "| radial u_z profile | RMS difference (% of U_in) | points compared | left out (outside demcal's range) |",
           "|---|---|---|---|"]
    for line in LINES:
        o_pts = of.get(line, [])
        d_pts = dem.get(line, [])
        diffs, skipped = [], 0
        for x, uo in o_pts:
            ud = interp(d_pts, x)
            if ud is None:
                skipped += 1
            else:
                diffs.append(ud - uo)
        rms = 100.0 * math.sqrt(sum(v * v for v in diffs) / len(diffs)) / u_in if diffs else None
        res["rms"][line] = rms
        label = TITLES[line] + (" (u_z along z)" if line == "centre" else "")
        md.append(f"| {label} | {'–' if rms is None else f'{rms:.1f} %'} | {len(diffs)} | {skipped} |")
    ratio = dp_dem / dp_of if (dp_dem is not None and dp_of not in (None, 0.0)) else None
    res["dp_ratio"] = ratio
    diff = None if (dp_dem is None or dp_of is None) else dp_dem - dp_of
    q = 0.5 * RHO * u_in * u_in
    md += ["", "| pressure drop z = 2.5 → 197.5 mm | demcal (Pa) | OpenFOAM (Pa) | ratio demcal / OpenFOAM "
           "| difference (Pa) | difference / (ρ U_in² / 2) |",
           "|---|---|---|---|---|---|",
           f"| area-weighted mean static pressure | {num(dp_dem, 3)} | {num(dp_of, 3)} | {num(ratio, 2)} "
           f"| {'–' if diff is None else f'{diff:+.3f}'} | {'–' if diff is None else f'{diff / q:+.3f}'} |", ""]
    res["dp_dq"] = None if diff is None else diff / q
    return md, res


def study_change(path):
    """(speed, cells fine, cells medium, [centre changes in % of U_in], dp values) from a study CSV."""
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if len(rows) < 2:
        return None
    fine, med = rows[-1], rows[-2]
    u_in = float(fine["speed_m_s"])
    changes = [100.0 * (float(fine[f"uz_centre_z{z:03d}"]) - float(med[f"uz_centre_z{z:03d}"])) / u_in
               for z in (60, 140, 180)]
    return u_in, fine["cells"], med["cells"], changes, [float(r["dp_pa"]) for r in rows], rows


def grid_note(of_dir):
    """OpenFOAM's own uncertainty, from run.sh's grid_study.csv and nearwall_study.csv, if there."""
    out = []
    g = study_change(os.path.join(of_dir, "grid_study.csv"))
    if g:
        u_in, nf, nm, ch, dps, _ = g
        out.append(f"OpenFOAM's discretization uncertainty (grid study at {u_in:g} m/s, interior refined, wall "
                   f"cell kept; {nf} against {nm} cells): centre-line u_z changes by "
                   + ", ".join(f"{c:+.2f} %" for c in ch) + " of U_in at z = 60, 140, 180 mm; the pressure "
                   f"drop from {dps[-2]:.3f} to {dps[-1]:.3f} Pa (grid_study.csv, grid_study_gci.csv).")
    n = study_change(os.path.join(of_dir, "nearwall_study.csv"))
    if n:
        u_in, nf, nm, ch, dps, rows = n
        walls = ", ".join(f"{float(r['wall_cell_mm']):.2f}" for r in rows)
        out.append(f"Its near-wall modelling uncertainty, larger (the same speed with the wall cell refined too, "
                   f"{walls} mm): centre-line u_z changes by " + ", ".join(f"{c:+.1f} %" for c in ch)
                   + " of U_in between the two finest, and the pressure drop spans "
                   + ", ".join(f"{v:.2f}" for v in dps) + " Pa (nearwall_study.csv). Differences from demcal "
                   "smaller than these are not resolved by this reference; its pressure drop is small (the "
                   "cone's recovery nearly cancels the column's friction) and the least certain number.")
    return out + [""] if out else []


def write_dat(path, pts):
    with open(path, "w") as f:
        for x, y in pts:
            f.write(f"{x:.6g} {y:.6g}\n")


def plot_speed(png, speed, dem, of, tmp):
    if shutil.which("gnuplot") is None:
        return False
    tag = f"{speed:g}".replace(".", "p")
    panels = []
    for line in LINES:
        fo = os.path.join(tmp, f"of_{tag}_{line}.dat")
        fd = os.path.join(tmp, f"dem_{tag}_{line}.dat")
        write_dat(fo, of.get(line, []))
        write_dat(fd, dem.get(line, []))
        xlabel = "height z (mm)" if line == "centre" else "radius r (mm)"
        plots = []
        if dem.get(line):
            plots.append(f"'{fd}' using 1:2 with linespoints lw 2 pt 7 ps 0.5 lc rgb '#d62728' title 'demcal'")
        if of.get(line):
            plots.append(f"'{fo}' using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'OpenFOAM kEpsilon'")
        key = "bottom right" if line == "centre" else "bottom left"
        panels.append(f"set key {key} box opaque\nset title \"{TITLES[line]}\"\nset xlabel \"{xlabel}\"\n"
                      f"set ylabel \"axial gas velocity u_z (m/s)\"\nplot {', '.join(plots)}")
    script = f"""set terminal pngcairo size 1000,760 font ",10"
set output '{png}'
set grid
set multiplot layout 2,2 title "coating pot, inlet air {speed:g} m/s: axial gas velocity"
""" + "\n".join(panels) + "\nunset multiplot\n"
    sp = os.path.join(tmp, f"plot_{tag}.gp")
    with open(sp, "w") as f:
        f.write(script)
    subprocess.run(["gnuplot", sp], check=True)
    return True


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    dem_dir, of_dir, out_md = argv
    dem, of = read_profiles(dem_dir), read_profiles(of_dir)
    dp_dem, dp_of = read_pressure(dem_dir), read_pressure(of_dir)
    out_dir = os.path.dirname(os.path.abspath(out_md))
    os.makedirs(out_dir, exist_ok=True)
    stem = os.path.splitext(os.path.basename(out_md))[0]
    md = ["# Comparison with demcal: gas velocity and pressure drop in the coating pot", "",
          f"demcal: `{dem_dir}`; OpenFOAM (simpleFoam, standard k-epsilon): `{of_dir}`. demcal's values are "
          "interpolated linearly onto OpenFOAM's points; differences are demcal minus OpenFOAM, in % of the "
          "inlet speed U_in. The pressure drop is the area-weighted mean static pressure on z = 2.5 mm minus "
          "that on z = 197.5 mm.", ""]
    md += grid_note(of_dir)
    summary = ["| U_in (m/s) | centre u_z z = 60 | z = 140 | z = 180 | RMS z060 | RMS z140 | RMS z180 | dp ratio "
               "| dp difference / (ρ U_in² / 2) |",
               "|---|---|---|---|---|---|---|---|---|"]
    sections = []
    with tempfile.TemporaryDirectory() as tmp:
        for speed in sorted(of):
            if speed not in dem:
                sections += [f"### U_in = {speed:g} m/s", "", "No demcal data at this speed.", ""]
                continue
            lines, res = compare_speed(speed, dem[speed], of[speed], dp_dem.get(speed), dp_of.get(speed))
            sections += lines
            png = os.path.join(out_dir, f"{stem}_u{f'{speed:g}'.replace('.', 'p')}.png")
            if plot_speed(png, speed, dem[speed], of[speed], tmp):
                sections += [f"![U_in = {speed:g} m/s]({os.path.basename(png)})", ""]
            c = [res["centre"][z][2] for z in CENTRE_Z]
            r = [res["rms"][l] for l in LINES[1:]]
            summary.append(f"| {speed:g} | " + " | ".join(pct(v) for v in c) + " | "
                           + " | ".join("–" if v is None else f"{v:.1f} %" for v in r)
                           + f" | {num(res['dp_ratio'], 2)} | {num(res['dp_dq'], 3)} |")
    md += ["Summary (differences in % of U_in; dp ratio demcal / OpenFOAM, and the dp difference in units of "
           "the inlet's dynamic pressure, which stays meaningful where OpenFOAM's dp is near 0):", ""] + summary + [""] + sections
    with open(out_md, "w") as f:
        f.write("\n".join(md))
    print(f"compare.py: wrote {out_md}")


if __name__ == "__main__":
    main(sys.argv[1:])
