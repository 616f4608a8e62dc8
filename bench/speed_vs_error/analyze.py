#!/usr/bin/env python3
"""Speed against error of the structural devolatilization (bench/speed_vs_error/run.sh's runs).

    python3 bench/speed_vs_error/analyze.py OUT MASK.vdb PORECOMPARE [--machine TEXT] [--ref NAME]

For each run: wall time per simulated second, and against the reference run (--ref, default `ref`): the final mass
ratio (relative), the conversion time (relative), the core-temperature history (largest
difference over the reference's times, as a fraction of T_bed - T_0), the broken-bond fraction at
the end (absolute and relative) and the model porosity of the final snapshot (porecompare in the
model's own hull; absolute). Writes OUT/speed_vs_error.json, OUT/speed_vs_error.svg and prints a
Markdown table; the chosen defaults are the fastest setting of each varied parameter whose every
error is within 1 % (porosity and broken fraction: 0.01 absolute; temperature: 0.01 of the span).
"""
import csv, json, math, os, subprocess, sys

out, mask, porecompare = sys.argv[1:4]
machine = sys.argv[sys.argv.index("--machine") + 1] if "--machine" in sys.argv else ""
REF = sys.argv[sys.argv.index("--ref") + 1] if "--ref" in sys.argv else "ref"
runs = [l.split() for l in open(os.path.join(out, "runs.txt")) if l.strip()]
T0, TBED = 300.0, 1173.0


def history(name):
    rows = list(csv.reader(open(os.path.join(out, f"{name}.history.csv"))))
    head = [h.split(" [")[0] for h in rows[0]]
    cols = {h: [float(r[i]) for r in rows[1:]] for i, h in enumerate(head)}
    return cols


def bonds(name):
    for line in open(os.path.join(out, f"{name}.txt")):
        if "bond-step (" in line:
            return int(line.split("particles, ")[1].split(" bonds")[0])
    raise SystemExit(f"{name}: no bond count in its summary")


def porosity(name):
    d = os.path.join(out, f"cmp-{name}")
    if not os.path.exists(os.path.join(d, "metrics.json")):
        subprocess.run([porecompare, "-q", "--force", "--mask", mask, "--results", os.path.join(out, f"{name}.h5"),
                        "--out", d], check=True, stdout=subprocess.DEVNULL)
    return json.load(open(os.path.join(d, "metrics.json")))["porosity_model"]


def interp(t, ts, ys):
    if t <= ts[0]:
        return ys[0]
    if t >= ts[-1]:
        return ys[-1]
    lo, hi = 0, len(ts) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        (lo, hi) = (mid, hi) if ts[mid] <= t else (lo, mid)
    w = (t - ts[lo]) / (ts[hi] - ts[lo])
    return ys[lo] * (1 - w) + ys[hi] * w


table = {}
for name, dt, ms, th, surf, prec in runs:
    h = history(name)
    wall = float(open(os.path.join(out, f"{name}.wall")).read().split()[-1])
    t_end = h["time"][-1]
    table[name] = dict(name=name, dt_fraction_of_critical=float(dt), mass_scaling=float(ms),
                       thermal_dt_fraction_of_limit=float(th), surface_update_interval_s=float(surf), precision=prec,
                       wall_s=wall, simulated_s=t_end, steps=int(h["step"][-1]),
                       wall_per_simulated_s=wall / t_end if t_end > 0 else math.nan,
                       mass_ratio=h["mass_ratio"][-1], broken_fraction=h["broken_bonds"][-1] / bonds(name),
                       porosity_model=porosity(name), _h=h)
ref = table[REF]
href = ref["_h"]
for r in table.values():
    h = r.pop("_h")
    r["err_mass_ratio_rel"] = r["mass_ratio"] / ref["mass_ratio"] - 1
    r["err_conversion_time_rel"] = r["simulated_s"] / ref["simulated_s"] - 1
    r["err_core_temperature_max"] = max([0.0] + [abs(interp(t, h["time"], h["core_temperature"]) - y)
                                        for t, y in zip(href["time"], href["core_temperature"])]) / (TBED - T0)
    r["err_broken_fraction_abs"] = r["broken_fraction"] - ref["broken_fraction"]
    r["err_porosity_abs"] = r["porosity_model"] - ref["porosity_model"]
    r["speedup"] = ref["wall_per_simulated_s"] / r["wall_per_simulated_s"]
    r["worst_error"] = max(abs(r["err_mass_ratio_rel"]), abs(r["err_conversion_time_rel"]), r["err_core_temperature_max"],
                           abs(r["err_broken_fraction_abs"]), abs(r["err_porosity_abs"]))
    r["within_1_percent"] = r["worst_error"] <= 0.01

# The fastest setting within 1 % per varied parameter (the runs that differ from ref in it alone).
params = ["dt_fraction_of_critical", "mass_scaling", "thermal_dt_fraction_of_limit", "surface_update_interval_s", "precision"]
chosen = {}
for p in params:
    cands = [r for r in table.values() if all(r[q] == ref[q] for q in params if q != p)]
    ok = [r for r in cands if r["within_1_percent"]]
    best = max(ok, key=lambda r: r["speedup"]) if ok else ref
    chosen[p] = dict(value=best[p], run=best["name"], speedup=best["speedup"], worst_error=best["worst_error"])

doc = dict(benchmark="speed_vs_error", machine=machine, reference=REF,
           criterion="every error within 1 % (porosity, broken fraction: 0.01 absolute; core temperature: 0.01 of T_bed - T_0)",
           runs=list(table.values()), chosen=chosen)
json.dump(doc, open(os.path.join(out, "speed_vs_error.json"), "w"), indent=1)

# SVG: worst error against wall time per simulated second (log-log), one labelled point per run.
W, H, L, B = 640, 420, 70, 50
pts = [(r["wall_per_simulated_s"], max(r["worst_error"], 1e-6), r["name"], r["within_1_percent"]) for r in table.values()]
xs = [math.log10(p[0]) for p in pts]; ys = [math.log10(p[1]) for p in pts]
x0, x1 = min(xs) - 0.1, max(xs) + 0.1; y0, y1 = min(ys + [-2.0]) - 0.2, max(ys) + 0.2
X = lambda v: L + (v - x0) / (x1 - x0) * (W - L - 20)
Y = lambda v: H - B - (v - y0) / (y1 - y0) * (H - B - 30)
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="11">',
       f'<text x="{W/2}" y="16" text-anchor="middle" font-size="13">speed against error: reduced 1173 K structural pellet {machine}</text>',
       f'<line x1="{L}" y1="{H-B}" x2="{W-20}" y2="{H-B}" stroke="black"/><line x1="{L}" y1="{H-B}" x2="{L}" y2="30" stroke="black"/>',
       f'<line x1="{L}" y1="{Y(-2):.1f}" x2="{W-20}" y2="{Y(-2):.1f}" stroke="#d62728" stroke-dasharray="4 3"/>',
       f'<text x="{W-22}" y="{Y(-2)-4:.1f}" text-anchor="end" fill="#d62728">1 %</text>',
       f'<text x="{W/2}" y="{H-12}" text-anchor="middle">wall time per simulated second (s, log)</text>',
       f'<text x="16" y="{H/2}" transform="rotate(-90 16 {H/2})" text-anchor="middle">worst error against the reference (log)</text>']
for e in range(math.ceil(x0), math.floor(x1) + 1):
    svg.append(f'<text x="{X(e):.1f}" y="{H-B+14}" text-anchor="middle">1e{e}</text>')
for e in range(math.ceil(y0), math.floor(y1) + 1):
    svg.append(f'<text x="{L-6}" y="{Y(e)+4:.1f}" text-anchor="end">1e{e}</text>')
for (x, y, n, ok), lx, ly in zip(pts, xs, ys):
    c = "#2ca02c" if ok else "#1f77b4"
    svg.append(f'<circle cx="{X(lx):.1f}" cy="{Y(ly):.1f}" r="4" fill="{c}"/><text x="{X(lx)+6:.1f}" y="{Y(ly)-4:.1f}">{n}</text>')
svg.append("</svg>")
open(os.path.join(out, "speed_vs_error.svg"), "w").write("\n".join(svg) + "\n")

print("| run | wall/sim s | speed-up | mass ratio | conv. time | core T (max) | broken frac. | porosity | within 1 % |")
print("|---|---|---|---|---|---|---|---|---|")
for r in table.values():
    print(f"| {r['name']} | {r['wall_per_simulated_s']:.3g} s | {r['speedup']:.2f}x | {r['err_mass_ratio_rel']:+.2%} | "
          f"{r['err_conversion_time_rel']:+.2%} | {r['err_core_temperature_max']:.2%} | {r['err_broken_fraction_abs']:+.4f} "
          f"({r['broken_fraction']:.4f}) | {r['err_porosity_abs']:+.4f} ({r['porosity_model']:.4f}) | {'yes' if r['within_1_percent'] else 'no'} |")
print()
for p, c in chosen.items():
    print(f"chosen {p} = {c['value']} ({c['run']}, {c['speedup']:.2f}x, worst error {c['worst_error']:.2%})")
