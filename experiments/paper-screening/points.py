#!/usr/bin/env python3
"""The paper's Table 6 (Plackett-Burman) and Table 9 (Box-Behnken) points through our repose test,
run by run beside the paper's angles, with our noise and both ANOVAs.

  points.py run OUT PROFILE FORM REPLICATES [--gamma-scale=S] [table6|table9 ...]
                                          # FORM: implicit | explicit (type A); S (e.g. 1/36) multiplies every surface energy
  points.py report OUT                                            # Markdown to stdout

`run` calls `demcal lab repose --paper-data --set ... --seed k --json` for seeds 1..N at every design
point (common seeds; Table 9's four repeats of its centre take seeds N+1..5N), two at once, one file per seed, so a killed run resumes where it stopped. A heap
too steep for the estimator (a tower) is recorded as not measurable and left out of the statistics.
Factors the design does not vary stay at the centre of Table 5's range, as in experiments/paper.
`report` prints, per design: each run's paper angle, our mean +- sd over the seeds, the Pearson r of the
means with the paper's, the mean offset, and the factor effects of `demcal fit` on the paper's runs and
on ours (every replicate a row, so our ANOVA has pure error), with whether sign and significance agree.
"""
import concurrent.futures, csv, fractions, json, math, os, subprocess, sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
DEMCAL = os.environ.get("DEMCAL", os.path.join(ROOT, "build", "demcal"))
PAPER = os.path.join(ROOT, "data", "paper")
# Table 5's factor letters as demcal parameter names.
NAMES = {"A": "powder-powder.restitution", "B": "powder-powder.static_friction",
         "C": "powder-powder.rolling_friction", "D": "powder-steel.restitution",
         "E": "powder-steel.static_friction", "F": "powder-steel.rolling_friction",
         "G": "powder-powder.surface_energy"}


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def table5():
    """factor letter -> (centre, half range) of Table 5."""
    out = {}
    for r in read_rows(os.path.join(PAPER, "table5_ranges.csv")):
        lo, hi = float(r["low"]), float(r["high"])
        out[r["factor"]] = ((lo + hi) / 2, (hi - lo) / 2)
    return out


def table9_levels():
    """Table 9 codes Table 8's levels: -1/0/+1 are levels 1/2/3 (B falls from 0.90 to 0.82)."""
    path = [r for r in read_rows(os.path.join(PAPER, "table8_steepest_ascent.csv"))]
    lvl = {int(r["no"]): r for r in path}
    return {f: (float(lvl[2][f]), float(lvl[3][f]) - float(lvl[2][f])) for f in "BCG"}


def design(name):
    """[(run number, coded factors, natural parameter values, paper angle)]"""
    t5 = table5()
    if name == "table6":
        rows, levels, letters = read_rows(os.path.join(PAPER, "table6_plackett_burman.csv")), t5, "ABCDEFG"
    else:
        rows, letters = read_rows(os.path.join(PAPER, "table9_box_behnken.csv")), "BCG"
        levels = dict(t5)
        levels.update(table9_levels())
    out, seen = [], []
    for r in rows:
        coded = {f: float(r[f]) for f in letters}
        seen.append(coded)
        values = {f: levels[f][0] for f in "ABCDEFG"}
        for f, x in coded.items():
            values[f] = levels[f][0] + levels[f][1] * x
        out.append((int(r["no"]), coded, values, float(r["repose_angle_deg"]), seen.count(coded) - 1))
    return out, letters


def point_seeds(repeat, replicates):
    """A design point's seeds; the k-th repeat of a point (Table 9's centre) takes the next block, so
    repeated centre runs are independent replicates, not copies."""
    return list(range(1 + repeat * replicates, 1 + (repeat + 1) * replicates))


def run_seed(cmd, target):
    """One seed's run, written atomically; a heap too steep to measure is recorded with its error."""
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode == 0:
        record = {"angle_deg": math.degrees(json.loads(result.stdout)["result"]["values"][0]["value"])}
    else:
        record = {"angle_deg": None, "error": result.stderr.strip().splitlines()[-1]}
    with open(target + ".tmp", "w") as f:
        json.dump(record, f)
    os.replace(target + ".tmp", target)
    return record["angle_deg"]


def run(out, profile, form, reps, designs, gamma_scale=1.0):
    """Every seed of every point, two at once (one thread each); finished seeds are kept and skipped."""
    os.makedirs(out, exist_ok=True)
    config = os.path.join(out, "config.json")
    with open(config, "w") as f:
        json.dump({"type_a": "explicit"} if form == "explicit" else {}, f)
    with open(os.path.join(out, "setup.json"), "w") as f:
        json.dump({"profile": profile, "type_a": form, "replicates": reps, "gamma_scale": gamma_scale, "demcal": DEMCAL},
                  f, indent=1)
    jobs = []
    for name in designs:
        points, _ = design(name)
        for no, coded, values, paper, repeat in points:
            for seed in point_seeds(repeat, reps):
                target = os.path.join(out, f"{name}-{no:02d}-seed{seed}.json")
                if os.path.exists(target):
                    continue
                cmd = [DEMCAL, "lab", "repose", "--paper-data", "--profile", profile, "--config", config,
                       "--seed", str(seed), "--json"]
                for f, v in values.items():
                    cmd += ["--set", f"{NAMES[f]}={v * (gamma_scale if f == 'G' else 1):.6g}"]
                jobs.append((f"{name} run {no} seed {seed} (paper {paper})", cmd, target))
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        futures = {pool.submit(run_seed, cmd, target): label for label, cmd, target in jobs}
        for i, fut in enumerate(concurrent.futures.as_completed(futures), 1):
            a = fut.result()
            print(f"[{i}/{len(jobs)}] {futures[fut]}: " + ("not measurable" if a is None else f"{a:.2f} deg"), flush=True)


def seed_angles(out, name, no, repeat):
    """[(seed, angle or None)] of one point's finished seeds."""
    reps = json.load(open(os.path.join(out, "setup.json")))["replicates"]
    got = []
    for seed in point_seeds(repeat, reps):
        path = os.path.join(out, f"{name}-{no:02d}-seed{seed}.json")
        if os.path.exists(path):
            got.append((seed, json.load(open(path))["angle_deg"]))
    return got


def pearson(x, y):
    mx, my = sum(x) / len(x), sum(y) / len(y)
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    return sxy / math.sqrt(sum((a - mx) ** 2 for a in x) * sum((b - my) ** 2 for b in y))


def fit(rows, letters, model, curvature):
    """`demcal fit` on coded rows [(coded, angle)]: {term: (estimate, p)}."""
    path = f"/tmp/points-fit-{os.getpid()}.csv"
    with open(path, "w") as f:
        f.write(",".join(letters) + ",angle\n")
        for coded, y in rows:
            f.write(",".join(f"{coded[c]:g}" for c in letters) + f",{y!r}\n")
    cmd = [DEMCAL, "fit", path, "--model", model, "--json"] + (["--curvature"] if curvature else [])
    d = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
    os.remove(path)
    p = {a["source"]: a.get("p") for a in d["anova"]}
    pure = next((a for a in d["anova"] if a["source"] == "Pure Error"), None)
    return {c["term"]: (c["estimate"], p.get(c["term"])) for c in d["coefficients_coded"]}, pure


def report_design(out, name):
    points, letters = design(name)
    ours, our_rows = [], []
    print(f"\n### {name}: {len(points)} runs\n")
    print("| run | " + " | ".join(letters) + " | paper (deg) | ours: mean ± sd (deg) | seeds |")
    print("|---|" + "---|" * len(letters) + "---|---|---|")
    towers, missing = 0, 0
    for no, coded, values, paper, repeat in points:
        got = seed_angles(out, name, no, repeat)
        angles = [a for _, a in got if a is not None]
        towers += len(got) - len(angles)
        missing += len(got) == 0
        if not angles:
            print(f"| {no} | " + " | ".join(f"{values[c]:.4g}" for c in letters) +
                  f" | {paper:.2f} | {'not measurable' if got else 'not run'} | {len(got)} |")
            continue
        m = sum(angles) / len(angles)
        sd = math.sqrt(sum((a - m) ** 2 for a in angles) / (len(angles) - 1)) if len(angles) > 1 else float("nan")
        ours.append((m, paper))
        our_rows += [(coded, a) for a in angles]
        note = f" ({len(got) - len(angles)} not measurable)" if len(got) > len(angles) else ""
        print(f"| {no} | " + " | ".join(f"{values[c]:.4g}" for c in letters) +
              f" | {paper:.2f} | {m:.2f}" + (f" ± {sd:.2f}" if len(angles) > 1 else "") + f" | {len(angles)}{note} |")
    if missing:
        print(f"\n{missing} of {len(points)} runs not done yet; no statistics.")
        return
    if towers:
        print(f"\n{towers} seed runs built heaps too steep to measure (towers); they are left out below.")
    x, y = [a for a, _ in ours], [b for _, b in ours]
    print(f"\nPearson r of our means with the paper's: {pearson(x, y):.3f} over {len(x)} runs; "
          f"mean ours {sum(x) / len(x):.2f}°, paper {sum(y) / len(y):.2f}° (offset {sum(x) / len(x) - sum(y) / len(y):+.2f}°); "
          f"range ours {min(x):.1f}–{max(x):.1f}°, paper {min(y):.1f}–{max(y):.1f}°")
    model, curvature = ("linear", True) if name == "table6" else ("quadratic", False)
    theirs, _ = fit([(coded, paper) for _, coded, _, paper, _ in points], letters, model, curvature)
    mine, pure = fit(our_rows, letters, model, curvature)
    if pure:
        print(f"\nOur pure error: sd {math.sqrt(pure['ms']):.2f}° on {pure['df']} df "
              f"(replicates at common seeds)")
    print(f"\n| term | paper: coefficient (coded) | p | ours | p | sign agrees | significance (p < 0.05) agrees |")
    print("|---|---|---|---|---|---|---|")
    for term, (b, p) in theirs.items():
        if term == "Intercept":
            continue
        ob, op = mine.get(term, (float("nan"), None))
        fmt = lambda v: "—" if v is None else f"{v:.3g}"
        sig = "—" if p is None or op is None else ("yes" if (p < 0.05) == (op < 0.05) else "no")
        print(f"| {term} | {b:+.3f} | {fmt(p)} | {ob:+.3f} | {fmt(op)} | {'yes' if b * ob > 0 else 'no'} | {sig} |")


def report(out):
    setup = json.load(open(os.path.join(out, "setup.json")))
    scale = setup.get("gamma_scale", 1.0)
    print(f"## {setup['profile']} profile, type A {setup['type_a']}, {setup['replicates']} seeds per run "
          f"(1–{setup['replicates']} at every point; a repeated centre run takes the next {setup['replicates']})"
          + (f"; every surface energy × {scale:.6g} (the tables show the paper's G)" if scale != 1 else ""))
    for name in ("table6", "table9"):
        report_design(out, name)


if __name__ == "__main__":
    a = sys.argv[1:]
    if len(a) >= 5 and a[0] == "run":
        scale = [float(fractions.Fraction(x.split("=", 1)[1])) for x in a[5:] if x.startswith("--gamma-scale=")]
        names = [x for x in a[5:] if not x.startswith("--gamma-scale=")]
        run(a[1], a[2], a[3], int(a[4]), names or ["table6", "table9"], scale[0] if scale else 1.0)
    elif len(a) == 2 and a[0] == "report":
        report(a[1])
    else:
        sys.exit(__doc__)
