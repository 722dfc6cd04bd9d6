#!/usr/bin/env python3
"""The fixed chain (Plackett-Burman -> steepest ascent -> Box-Behnken -> inversion) against the adaptive
stage on the identity repose test (a known polynomial plus noise), over many campaign seeds.

Usage: experiments/adaptive-vs-chain/compare.py OUT SEEDS NOISES METHOD [METHOD ...]
  NOISES  comma-separated noise sd of the identity test (deg)
  METHOD  chain | adaptive[:key=value,...]  (keys of the adaptive stage, e.g. adaptive:width=0.05,budget=30)
e.g.   experiments/adaptive-vs-chain/compare.py out/avc 20 1.0,3.5 chain adaptive adaptive:width=0.05

Per campaign: DEM-equivalent runs (the store's rows: stage runs plus the 5 verification runs), wall time,
the verification's relative error (what a user sees: the mean of 5 new noisy runs) and the true relative
error of the calibrated point (the noise-free polynomial there against 41.69 deg). Prints a Markdown table.
"""
import json, math, os, sqlite3, statistics, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
DEMCAL = os.path.join(ROOT, "build", "demcal")
TARGET = 41.69


def true_angle(params):
    """The identity test's polynomial (adaptive-identity.json) in degrees at the calibrated set."""
    v = {p["name"]: p["value"] for p in params["parameters"]}
    b, c, g = v["powder-powder.static_friction"], v["powder-powder.rolling_friction"], v["powder-powder.surface_energy"]
    return 24 - 10 * b + 40 * c + 10 * g + 100 * g * g


def run(method, seed, noise, out):
    kind, _, settings = method.partition(":")
    cfg = json.load(open(os.path.join(HERE, kind + "-identity.json")))
    for kv in filter(None, settings.split(",")):
        key, _, value = kv.partition("=")
        cfg["adaptive"][key] = json.loads(value)
    cfg["seed"] = seed
    cfg["name"] = f"{method.replace(':', '-').replace(',', '-').replace('=', '')}-s{seed}-n{noise}"
    cfg["identity_tests"]["repose"]["noise_sd"] = noise * math.pi / 180
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, cfg["name"] + ".json")
    json.dump(cfg, open(path, "w"), indent=1)
    dest = os.path.join(out, cfg["name"])
    t0 = time.monotonic()
    subprocess.run([DEMCAL, "calibrate", path, "--out", dest, "--store", os.path.join(dest, "runs.db"), "-q", "--no-plots"],
                   check=True, stdout=subprocess.DEVNULL)
    wall = time.monotonic() - t0
    summary = json.load(open(os.path.join(dest, "summary.json")))
    runs = sqlite3.connect(os.path.join(dest, "runs.db")).execute("select count(*) from runs").fetchone()[0]
    verr = summary["verification"]["relative_error"]
    terr = abs(true_angle(summary["parameters"]) - TARGET) / TARGET
    return {"runs": runs, "wall": wall, "verr": verr, "terr": terr}


def row(label, noise, rs):
    n = len(rs)
    def mean_sd(key, scale=1):
        xs = [r[key] * scale for r in rs]
        return f"{statistics.mean(xs):.3g} ± {statistics.stdev(xs):.2g}" if n > 1 else f"{xs[0]:.3g}"
    ok_v = sum(r["verr"] <= 0.02 for r in rs)
    ok_t = sum(r["terr"] <= 0.02 for r in rs)
    return (f"| {label} | {noise} | {n} | {mean_sd('runs')} | {mean_sd('wall')} | {mean_sd('verr', 100)} | {ok_v}/{n} | "
            f"{mean_sd('terr', 100)} | {ok_t}/{n} |")


def main():
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    out, seeds, noises, methods = sys.argv[1], int(sys.argv[2]), [float(a) for a in sys.argv[3].split(",")], sys.argv[4:]
    for m in methods:
        if m.partition(":")[0] not in ("chain", "adaptive") or (m.startswith("chain") and ":" in m):
            sys.exit(f"unknown method '{m}': chain | adaptive[:key=value,...]")
    if not 1 <= seeds <= 1000:
        sys.exit("SEEDS must be 1..1000")
    lines = ["| method | noise sd (deg) | campaigns | runs (incl. 5 verification) | wall (s) | verification error (%) | "
             "verified within 2 % | true error (%) | truly within 2 % |", "|---|---|---|---|---|---|---|---|---|"]
    for noise in noises:
        for name in methods:
            rs = []
            for s in range(1, seeds + 1):
                rs.append(run(name, s, noise, out))
                print(f"{name} noise {noise} seed {s}: {rs[-1]}", file=sys.stderr, flush=True)
            lines.append(row(name, noise, rs))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
