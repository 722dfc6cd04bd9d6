"""The two-pot mixing experiment's table and figures (mixing_pots.sh): one JSON per pot and speed."""
import glob, json, os, subprocess, sys

out = sys.argv[1]
speeds = ["2", "3.5", "5", "8"]
window = (0.18, 0.30)  # both pots have run this long


def mean_in(s, t0, t1):
    v = [m for t, m in zip(s["time_s"], s["lacey"]) if m is not None and t0 - 1e-9 <= t <= t1 + 1e-9]
    return sum(v) / len(v) if v else float("nan")


header = ("| pot | inlet speed (m/s) | Lacey M, last 40 % | M over 0.18-0.30 s | peak M (at s) | powder C_v, last 40 % "
          "| seeds' mean height (mm) | powder's (mm) | wall s |\n|---|---|---|---|---|---|---|---|---|")
for pot in ("wide", "narrow"):
    runs = {}
    for u in speeds:
        path = f"{out}/{pot}-{u}.json"
        if os.path.exists(path):
            runs[u] = json.load(open(path))["result"]["diagnostics"]
    if not runs:
        continue
    best = max(runs, key=lambda u: runs[u]["speeds"][0]["final_lacey"])
    best_window = max(runs, key=lambda u: mean_in(runs[u]["speeds"][0], *window))
    print(header)
    for u, d in runs.items():
        s = d["speeds"][0]
        ms = [(m, t) for t, m in zip(s["time_s"], s["lacey"]) if m is not None]
        peak = max(ms) if ms else (float("nan"), float("nan"))
        print(f"| {pot} | {u}{' (best)' if u == best else ''} | {s['final_lacey']:.3f} | {mean_in(s, *window):.3f}"
              f"{' (best)' if u == best_window else ''} | {peak[0]:.3f} ({peak[1]:.2f}) | {s['final_powder_cv']:.3f} | "
              f"{s['mean_seed_height_mm']:.1f} | {s['mean_powder_height_mm']:.1f} | {s['wall_time_s']:.0f} |")
        with open(f"{out}/{pot}-{u}.dat", "w") as f:
            f.write("# t_s lacey powder_cv\n")
            for t, m, c in zip(s["time_s"], s["lacey"], s["powder_cv"]):
                f.write(f"{t:.4f} {'nan' if m is None else m} {'nan' if c is None else c}\n")
    d = next(iter(runs.values()))
    print(f"\n{pot}: {d['pot']}; {d['seeds']} seeds, {d['powder_parcels']} parcels, {d['gas_cells']} gas cells of "
          f"{d['gas']['cell_size_mm']:.1f} mm, {d['simulated_time_s']} s a speed, gas {d['gas']['model']}; best speed by the last "
          f"40 %: {best} m/s, over {window[0]}-{window[1]} s: {best_window} m/s (paper: {d['paper_best_inlet_velocity_m_per_s']})\n")

for what, col, label in (("lacey", 2, "Lacey mixing index M"), ("cv", 3, "powder coefficient of variation C_v")):
    lines = []
    for pot in ("wide", "narrow"):
        for u in speeds:
            if os.path.exists(f"{out}/{pot}-{u}.dat"):
                dash = 1 if pot == "wide" else 2
                lines.append(f'"{out}/{pot}-{u}.dat" u 1:{col} w l lc {speeds.index(u) + 1} dt {dash} lw 2 t "{pot} pot, {u} m/s"')
    if not lines:
        continue
    script = f"""set terminal pngcairo size 900,560
set output "{out}/mixing_pots_{what}.png"
set xlabel "time t (s)"
set ylabel "{label}"
set key outside right
set grid
plot {", ".join(lines)}
"""
    subprocess.run(["gnuplot"], input=script, text=True, check=True)
    print(f"figure: {out}/mixing_pots_{what}.png")
