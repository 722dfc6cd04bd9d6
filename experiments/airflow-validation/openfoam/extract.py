#!/usr/bin/env python3
"""Post-process finished OpenFOAM runs of the coating pot into the comparison CSV files.

  extract.py OUTDIR CASE...             profiles.csv, pressure.csv, runs.csv, convergence.csv
  extract.py --grid OUT.csv CASE...     grid_study.csv (one speed, two or more meshes) and, from the
                                        three finest, OUT_gci.csv (Richardson, Roache's GCI)
  extract.py --grid-nogci OUT.csv CASE...   the same without the GCI file
  extract.py --drift CASE               the probes' drift (% of U_in); exit 0 once below DRIFT_TOL_PCT

Each CASE is a case directory built by build_case.py and run by run.sh (it holds case.json, log.simpleFoam,
wall_s.txt and postProcessing/lines/<last iteration>/). Only the standard library is used.
"""
import csv
import glob
import json
import math
import os
import re
import sys

LINES = ("centre", "radial_z060", "radial_z140", "radial_z180")
PROBE_WINDOW = 500     # iterations over which the probes' drift is measured
DRIFT_TOL_PCT = 0.02   # converged: no interior probe's velocity moved more than this (% of U_in) in them


def read_xy(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                rows.append([float(v) for v in line.split()])
    return rows


def last_time_dir(base):
    dirs = [d for d in glob.glob(os.path.join(base, "*")) if os.path.isdir(d)]
    if not dirs:
        raise SystemExit(f"extract.py: nothing in {base}")
    return max(dirs, key=lambda d: float(os.path.basename(d)))


def openfoam_set(case, info, name):
    """OpenFOAM's own cellPoint sample of set `name`: [(r_mm, z_mm, u_z, u_r, k, p)].

    Only a cross-check: on a wedge the points of the wall also belong to the wedge patches, whose
    constraint wins in OpenFOAM's point interpolation, so a point on (or within a cell of) the wall gets
    an interpolated velocity instead of the wall's 0. The CSV files use CaseField.sample instead."""
    tdir = last_time_dir(os.path.join(case, "postProcessing", "lines"))
    uvals = read_xy(os.path.join(tdir, f"{name}_U.xy"))      # x y z Ux Uy Uz
    svals = read_xy(os.path.join(tdir, f"{name}_k_p.xy"))    # x y z k p
    nominal = info["sets"][name]
    if len(uvals) != len(nominal) or len(svals) != len(nominal):
        raise SystemExit(f"extract.py: {case}: set {name} has {len(uvals)} of {len(nominal)} points")
    return [(r, z, u[5], u[3], s_[3], s_[4]) for (r, z), u, s_ in zip(nominal, uvals, svals)]


def read_internal(path, n):
    """The internalField of an ascii OpenFOAM field file: n floats or n [x, y, z]."""
    with open(path) as f:
        text = f.read()
    m = re.search(r"internalField\s+(uniform|nonuniform)\s+", text)
    rest = text[m.end():]
    if m.group(1) == "uniform":
        vals = [float(v) for v in rest.split(";", 1)[0].strip("() \n").split()]
        return [vals if len(vals) > 1 else vals[0] for _ in range(n)]
    m2 = re.match(r"List<(scalar|vector)>\s*(\d+)\s*\(\s*", rest)
    if int(m2.group(2)) != n:
        raise SystemExit(f"extract.py: {path}: {m2.group(2)} values, {n} cells")
    lines = rest[m2.end():].split("\n", n)[:n]
    if m2.group(1) == "vector":
        vals = [[float(v) for v in line.strip("() \t").split()] for line in lines]
    else:
        vals = [float(line) for line in lines]
    return vals


class CaseField:
    """The solution of one case on its structured wedge mesh, interpolated without OpenFOAM.

    blockMesh numbers the cells block by block (column, cone, freeboard), radial index i fastest, so
    cell (i, J) of the stacked grid is cell J*nr + i. The values are the cell-centre values (the
    finite-volume solution), interpolated linearly in z along each radial column i, then linearly in r
    between the cell centres, with the boundary values at the ends: the wall's noSlip 0 for the
    velocity (k and p have zero gradient there), U_in and k_in at the inlet, the adjacent cell at the
    zero-gradient outlet (p = 0 there). Between the axis and the first centre u_z, k and p are even in
    r (a + b r^2 through the two first centres) and u_r is odd (proportional to r)."""

    def __init__(self, case, info):
        self.info = info
        self.nr = nr = info["nr"]
        self.nz = nz = sum(info["nz"])
        self.n = n = nr * nz
        tdir = latest_solution(case)
        C = read_internal(os.path.join(case, "0", "C"), n)
        U = read_internal(os.path.join(tdir, "U"), n)
        k = read_internal(os.path.join(tdir, "k"), n)
        p = read_internal(os.path.join(tdir, "p"), n)
        self.profile = [tuple(v) for v in info["profile_mm"]]
        self.height = self.profile[-1][0] * 1e-3
        # per radial column i: lists over J of (z, r, u_z, u_r, k, p)
        self.cols = []
        for i in range(nr):
            col = []
            for J in range(nz):
                c = J * nr + i
                col.append((C[c][2], C[c][0], U[c][2], U[c][0], k[c], p[c]))
            for a, b in zip(col, col[1:]):
                if not b[0] > a[0]:
                    raise SystemExit(f"extract.py: {case}: cells not in blockMesh order (column {i})")
            self.cols.append(col)
        for J in range(nz):
            rs = [self.cols[i][J][1] for i in range(nr)]
            if any(not b > a for a, b in zip(rs, rs[1:])):
                raise SystemExit(f"extract.py: {case}: cells not in blockMesh order (row {J})")
        self.u_in, self.k_in = info["speed_m_s"], info["k_in"]

    def radius(self, z):
        z_mm = z * 1e3
        for (z0, r0), (z1, r1) in zip(self.profile, self.profile[1:]):
            if z0 - 1e-9 <= z_mm <= z1 + 1e-9:
                return 1e-3 * (r0 + (r1 - r0) * (z_mm - z0) / (z1 - z0))
        raise ValueError(z)

    def column_at(self, i, z):
        """(r, u_z, u_r, k, p) of radial column i at height z (m)."""
        col = self.cols[i]
        if z <= col[0][0]:        # below the first centre: towards the inlet face (z = 0)
            a = col[0]
            w = z / a[0]
            inlet = (a[1], self.u_in, 0.0, self.k_in, a[5])
            return tuple(inlet[m] + w * (a[m + 1] - inlet[m]) for m in range(5))
        if z >= col[-1][0]:       # above the last centre: the outlet face (zero gradient, p = 0)
            a = col[-1]
            w = (z - a[0]) / (self.height - a[0])
            outlet = (a[1], a[2], a[3], a[4], 0.0)
            return tuple(a[m + 1] + w * (outlet[m] - a[m + 1]) for m in range(5))
        lo, hi = 0, len(col) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if col[mid][0] <= z:
                lo = mid
            else:
                hi = mid
        a, b = col[lo], col[hi]
        w = (z - a[0]) / (b[0] - a[0])
        return tuple(a[m] + w * (b[m] - a[m]) for m in range(1, 6))

    def sample(self, r, z):
        """(u_z, u_r, k, p) at radius r, height z (m)."""
        rw = self.radius(z)
        row = [self.column_at(i, z) for i in range(self.nr)]
        r0, r1 = row[0][0], row[1][0]
        if r <= r0:
            out = []
            for m, odd in ((1, False), (2, True), (3, False), (4, False)):
                if odd:
                    out.append(row[0][m] * r / r0)
                else:
                    b = (row[1][m] - row[0][m]) / (r1 * r1 - r0 * r0)
                    out.append(row[0][m] + b * (r * r - r0 * r0))
            return tuple(out)
        last = row[-1]
        nodes = row + [(rw, 0.0, 0.0, last[3], last[4])]       # the wall
        r = min(r, rw)
        for a, b in zip(nodes, nodes[1:]):
            if a[0] <= r <= b[0]:
                w = (r - a[0]) / (b[0] - a[0])
                return tuple(a[m] + w * (b[m] - a[m]) for m in range(1, 5))
        raise ValueError((r, z))

    def plane_mean_p(self, z):
        """Area-weighted mean kinematic p over the plane at height z: the cells' rings r_i..r_i+1."""
        rw = self.radius(z)
        num = den = 0.0
        faces = self.info.get("radial_faces") or [i / self.nr for i in range(self.nr + 1)]
        for i in range(self.nr):
            ra, rb = rw * faces[i], rw * faces[i + 1]
            area = rb * rb - ra * ra
            num += area * self.column_at(i, z)[4]
            den += area
        return num / den


def latest_solution(case):
    times = []
    for d in os.listdir(case):
        try:
            t = float(d)
        except ValueError:
            continue
        if t > 0 and os.path.isfile(os.path.join(case, d, "U")):
            times.append((t, d))
    if not times:
        raise SystemExit(f"extract.py: {case}: no solution written")
    return os.path.join(case, max(times)[1])


def sampled_set(field, info, name):
    """[(r_mm, z_mm, u_z, u_r, k, p)] at the nominal points of line `name`."""
    out = []
    for r_mm, z_mm in info["sets"][name]:
        uz, ur, k, p = field.sample(r_mm * 1e-3, z_mm * 1e-3)
        out.append((r_mm, z_mm, uz, ur, k, p))
    return out


def cross_check(case, info, field, lines):
    """Largest |u_z| difference from OpenFOAM's own sample (cellPoint) at points two cells or more
    from every boundary, in % of U_in."""
    h = info["cell_mm"]
    worst = 0.0
    for name in LINES:
        try:
            ofs = openfoam_set(case, info, name)
        except (SystemExit, OSError):
            return float("nan")
        for mine, theirs in zip(lines[name], ofs):
            r_mm, z_mm = mine[0], mine[1]
            rw = field.radius(z_mm * 1e-3) * 1e3
            faces = info.get("radial_faces") or [i / field.nr for i in range(field.nr + 1)]
            dr = rw * (faces[-1] - faces[-2])
            if rw - r_mm < 2 * dr or z_mm < 2 * h or z_mm > field.height * 1e3 - 2 * h:
                continue
            worst = max(worst, abs(mine[2] - theirs[2]))
    return 100.0 * worst / info["speed_m_s"]


def solver_log(case):
    """iterations, converged by residualControl, last initial residuals."""
    with open(os.path.join(case, "log.simpleFoam")) as f:
        text = f.read()
    times = re.findall(r"^Time = (\S+)$", text, re.M)
    iterations = int(float(times[-1])) if times else 0
    converged = re.search(r"SIMPLE solution converged in (\S+) iterations", text) is not None
    last = {}
    for field, res in re.findall(r"Solving for (\w+), Initial residual = ([0-9.eE+-]+)", text):
        last[field] = float(res)
    return iterations, converged, last


def probe_drift(case, u_in, outlet=False):
    """Largest change of a velocity component at the probes over the last PROBE_WINDOW iterations, in %
    of U_in: of the interior probes, or (outlet=True) of those within 5 mm of the outlet, where the air
    that flows back in through the zero-gradient outlet keeps a small oscillation going (about 0.05 %
    of U_in) that does not reach the interior."""
    files = sorted(glob.glob(os.path.join(case, "postProcessing", "probes", "*", "U")),
                   key=lambda p: float(os.path.basename(os.path.dirname(p))))
    if not files:
        return float("nan")
    hist, z_probe = [], {}
    for path in files:
        with open(path) as f:
            for line in f:
                m = re.match(r"# Probe (\d+) \((\S+) (\S+) (\S+)\)", line)
                if m:
                    z_probe[int(m.group(1))] = float(m.group(4))
                    continue
                if line.startswith("#") or not line.strip():
                    continue
                nums = [float(v) for v in re.findall(r"[-+0-9.eE]+", line)]
                if hist and nums[0] <= hist[-1][0]:
                    continue            # a restart repeats no iteration, but be safe
                hist.append(nums)
    if len(hist) < PROBE_WINDOW:
        return float("inf")
    tail = [row[1:] for row in hist[-PROBE_WINDOW:]]
    with open(os.path.join(case, "case.json")) as f:
        z_top = json.load(f)["profile_mm"][-1][0] * 1e-3
    drift = 0.0
    for j in range(len(tail[0]) // 3):
        near_outlet = z_probe.get(j, 0.0) > z_top - 0.005
        if near_outlet != outlet:
            continue
        for c in range(3):
            vals = [row[3 * j + c] for row in tail]
            drift = max(drift, max(vals) - min(vals))
    return 100.0 * drift / u_in


def case_summary(case):
    with open(os.path.join(case, "case.json")) as f:
        info = json.load(f)
    u_in = info["speed_m_s"]
    rho = info["rho"]
    field = CaseField(case, info)
    dp = rho * (field.plane_mean_p(0.0025) - field.plane_mean_p(0.1975))
    iterations, converged, last = solver_log(case)
    try:
        with open(os.path.join(case, "wall_s.txt")) as f:
            wall = float(f.read().split()[0])
    except OSError:
        wall = float("nan")
    drift = probe_drift(case, u_in)
    drift_out = probe_drift(case, u_in, outlet=True)
    yplus = None
    ylog = os.path.join(case, "log.simpleFoam")
    with open(ylog) as f:
        m = re.findall(r"patch wall y\+ : min = (\S+), max = (\S+), average = (\S+)", f.read())
    if m:
        yplus = [float(v) for v in m[-1]]
    lines = {name: sampled_set(field, info, name) for name in LINES}
    check = cross_check(case, info, field, lines)
    return {"info": info, "dp": dp, "check_pct": check, "iterations": iterations, "converged": converged,
            "residuals": last, "wall_s": wall, "drift_pct": drift, "drift_out_pct": drift_out, "yplus": yplus, "lines": lines}


def fmt(v, digits=6):
    return f"{v:.{digits}g}"


def write_outputs(outdir, cases):
    os.makedirs(outdir, exist_ok=True)
    sums = sorted((case_summary(c) for c in cases), key=lambda s: s["info"]["speed_m_s"])
    with open(os.path.join(outdir, "profiles.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["speed_m_s", "line", "z_mm", "r_mm", "u_z_m_s", "u_r_m_s", "k_m2_s2"])
        for s in sums:
            for name in LINES:
                for r, z, uz, ur, k, _p in s["lines"][name]:
                    w.writerow([fmt(s["info"]["speed_m_s"]), name, fmt(z), fmt(r), fmt(uz), fmt(ur), fmt(k)])
    with open(os.path.join(outdir, "pressure.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["speed_m_s", "dp_pa"])
        for s in sums:
            w.writerow([fmt(s["info"]["speed_m_s"]), fmt(s["dp"])])
    with open(os.path.join(outdir, "runs.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["speed_m_s", "solver", "cells", "iterations", "wall_s", "converged"])
        for s in sums:
            w.writerow([fmt(s["info"]["speed_m_s"]), "simpleFoam", s["info"]["cells"], s["iterations"],
                        f"{s['wall_s']:.1f}", "yes" if converged_ok(s) else "no"])
    with open(os.path.join(outdir, "convergence.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["speed_m_s", "cells", "iterations", "residual_control_met", "res_p", "res_Ux", "res_Uz",
                    "res_k", "res_epsilon", "probe_drift_pct_U_in_last_500", "outlet_probe_drift_pct", "yplus_min", "yplus_max",
                    "yplus_mean", "max_uz_diff_vs_openfoam_sample_interior_pct"])
        for s in sums:
            r = s["residuals"]
            y = s["yplus"] or [float("nan")] * 3
            w.writerow([fmt(s["info"]["speed_m_s"]), s["info"]["cells"], s["iterations"],
                        "yes" if s["converged"] else "no",
                        *(fmt(r.get(k, float("nan")), 3) for k in ("p", "Ux", "Uz", "k", "epsilon")),
                        fmt(s["drift_pct"], 3), fmt(s["drift_out_pct"], 3), *(fmt(v, 3) for v in y), fmt(s["check_pct"], 3)])
    for s in sums:
        print(f"U_in {s['info']['speed_m_s']:g} m/s: {s['info']['cells']} cells, {s['iterations']} iterations, "
              f"{s['wall_s']:.0f} s, dp {s['dp']:.4g} Pa, probe drift {s['drift_pct']:.2g} % U_in, "
              f"converged {'yes' if converged_ok(s) else 'no'}")


def converged_ok(s):
    """residualControl met, or (residuals stalled but) the sampled field no longer moves."""
    return s["converged"] or s["drift_pct"] < DRIFT_TOL_PCT


def interp(xs, ys, x):
    for (x0, y0), (x1, y1) in zip(zip(xs, ys), zip(xs[1:], ys[1:])):
        if x0 <= x <= x1:
            return y0 if x1 == x0 else y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    raise ValueError(x)


def centre_at(s, z):
    pts = s["lines"]["centre"]
    return interp([p[1] for p in pts], [p[2] for p in pts], z)


def wall_cell(info):
    """Radial size of the column's wall cell, mm."""
    faces = info.get("radial_faces") or [i / info["nr"] for i in range(info["nr"] + 1)]
    return info["profile_mm"][0][1] * (faces[-1] - faces[-2])


def write_grid(out, cases, with_gci=True):
    sums = sorted((case_summary(c) for c in cases), key=lambda s: s["info"]["cells"])
    speeds = {s["info"]["speed_m_s"] for s in sums}
    if len(speeds) != 1:
        raise SystemExit("extract.py --grid: the cases must have one speed")
    u_in = speeds.pop()
    fine = sums[-1]
    qty = {f"uz_centre_z{z:03d}": (lambda s, z=z: centre_at(s, z)) for z in (60, 140, 180)}
    qty["dp_pa"] = lambda s: s["dp"]
    rows = []
    for s in sums:
        yp = s["yplus"] or [float("nan")] * 3
        row = {"speed_m_s": u_in, "nr": s["info"]["nr"], "cells": s["info"]["cells"],
               "cell_mm": round(s["info"]["cell_mm"], 4),
               "wall_cell_mm": round(wall_cell(s["info"]), 4), "yplus_mean": yp[2], "yplus_max": yp[1], "iterations": s["iterations"],
               "wall_s": round(s["wall_s"], 1), "converged": "yes" if converged_ok(s) else "no"}
        for key, fn in qty.items():
            row[key] = fn(s)
        # RMS difference of each radial u_z profile from the finest mesh's, in % of U_in
        for name in LINES[1:]:
            a, b = s["lines"][name], fine["lines"][name]
            d = [x[2] - y[2] for x, y in zip(a, b)]
            row[f"rms_vs_finest_{name}_pct"] = 100.0 * math.sqrt(sum(v * v for v in d) / len(d)) / u_in
        rows.append(row)
    # Richardson extrapolation and Roache's grid convergence index (safety factor 1.25) from the three
    # finest meshes, when the refinement ratio is constant; else the fine-medium difference only.
    gci = {}
    if with_gci and len(sums) >= 3:
        s1, s2, s3 = sums[-1], sums[-2], sums[-3]
        r21 = s2["info"]["cell_mm"] / s1["info"]["cell_mm"]
        r32 = s3["info"]["cell_mm"] / s2["info"]["cell_mm"]
        for key, fn in qty.items():
            f1, f2, f3 = fn(s1), fn(s2), fn(s3)
            e21, e32 = f2 - f1, f3 - f2
            entry = {"fine": f1, "medium": f2, "coarse": f3}
            p = float("nan")
            if abs(e21) > 0 and e21 * e32 > 0:      # monotone: observed order (fixed point)
                sgn, p = 1.0, 2.0
                for _ in range(100):
                    q = math.log((r21 ** p - sgn) / (r32 ** p - sgn))
                    p = max(abs(math.log(abs(e32 / e21)) + q) / math.log(r21), 1e-3)
            if p == p and 0.5 <= p <= 4.0:
                ext = f1 + (f1 - f2) / (r21 ** p - 1)
                entry.update(order=p, extrapolated=ext,
                             gci_fine_pct=100 * 1.25 * abs(e21 / f1) / (r21 ** p - 1))
            else:   # not in the asymptotic range: no extrapolation; the fine-medium change, safety 3
                entry.update(order=p, extrapolated=float("nan"),
                             gci_fine_pct=100 * 3.0 * abs(e21 / f1))
            gci[key] = entry
    keys = list(rows[0].keys())
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for row in rows:
            w.writerow([fmt(v) if isinstance(v, float) else v for v in row.values()])
    if gci:
        with open(os.path.splitext(out)[0] + "_gci.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["quantity", "coarse", "medium", "fine", "observed_order", "richardson", "gci_fine_pct"])
            for key, e in gci.items():
                w.writerow([key, fmt(e["coarse"]), fmt(e["medium"]), fmt(e["fine"]), fmt(e["order"], 3),
                            fmt(e["extrapolated"]), fmt(e["gci_fine_pct"], 3)])
    for row in rows:
        print("grid:", ", ".join(f"{k} {fmt(v, 4) if isinstance(v, float) else v}" for k, v in row.items()))
    for key, e in gci.items():
        print(f"GCI {key}: order {e['order']:.2f}, Richardson {e['extrapolated']:.4g}, "
              f"GCI(fine) {e['gci_fine_pct']:.2g} %")


def main(argv):
    if len(argv) == 2 and argv[0] == "--drift":
        # exit 0 when the probes have settled, 1 when not; prints the drift in % of U_in
        with open(os.path.join(argv[1], "case.json")) as f:
            u_in = json.load(f)["speed_m_s"]
        d = probe_drift(argv[1], u_in)
        print(f"{d:.3g}")
        sys.exit(0 if d < DRIFT_TOL_PCT else 1)
    if len(argv) >= 3 and argv[0] in ("--grid", "--grid-nogci"):
        write_grid(argv[1], argv[2:], with_gci=argv[0] == "--grid")
    elif len(argv) >= 2:
        write_outputs(argv[0], argv[1:])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
