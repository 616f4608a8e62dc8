#!/usr/bin/env python3
"""Error table of the compression stamp-speed study (bench/compression/speed_study.sh).

    python3 bench/compression/speed_study.py OUT [--raw-diameter 6e-3]

Reads OUT/<set>-v<v>-S<S>.history.csv and .txt; per parameter set the run with the smallest
v_eff = v sqrt(S) is the reference. Force = mean of the two platens' |F_x|, strain = the platens'
summed displacement / raw diameter. Per run: wall time, steps, L2 of the force-strain curve on the
reference's strain grid (relative to the reference's L2 norm), peak force and the strain at the peak
(relative / absolute errors), broken-bond fraction at 10 % strain. Writes OUT/speed_study.json and
OUT/speed_study.svg (force-strain curves of set A, every speed).
"""
import csv, json, math, re, sys, os


PRECISIONS = ["double", "mixed", "float"]  # at equal v_eff and S the double run is the reference


def history(path):
    rows = list(csv.reader(open(path)))
    head = [c.split(" [")[0] for c in rows[0]]
    cols = {h: [float(r[i]) for r in rows[1:]] for i, h in enumerate(head)}
    return cols


def main():
    out = sys.argv[1]
    d_raw = float(sys.argv[sys.argv.index("--raw-diameter") + 1]) if "--raw-diameter" in sys.argv else 6e-3
    runs = []
    for f in sorted(os.listdir(out)):
        m = re.match(r"([A-Z])-v([0-9.]+)-S([0-9.]+)(?:-p(double|mixed|float))?\.history\.csv$", f)
        if not m:
            continue
        s, v, S, prec = m.group(1), float(m.group(2)), float(m.group(3)), m.group(4) or "double"
        h = history(os.path.join(out, f))
        txt = open(os.path.join(out, f.replace(".history.csv", ".txt"))).read()
        wall = re.search(r"wall time ([0-9.]+) s, ([0-9.]+) ns per bond-step \((\d+) particles, (\d+) bonds", txt)
        steps = re.search(r"stopped \([a-z_]+\) at step (\d+)", txt)
        strain = [(a + b) / d_raw for a, b in zip(h["wall0_displacement"], h["wall1_displacement"])]
        force = [0.5 * (abs(a) + abs(b)) for a, b in zip(h["wall0_force_x"], h["wall1_force_x"])]
        nb = int(wall.group(4)) if wall else 0
        runs.append(dict(set=s, precision=prec, v_mm_s=v, mass_scaling=S, v_eff_mm_s=v * math.sqrt(S), strain=strain, force=force,
                         broken=h["broken_bonds"], contact=h["contact_particle_fraction"],
                         wall_s=float(wall.group(1)) if wall else None, steps=int(steps.group(1)) if steps else None,
                         particles=int(wall.group(3)) if wall else None, bonds=nb))
    table = []
    for s in sorted({r["set"] for r in runs}):
        rs = sorted([r for r in runs if r["set"] == s], key=lambda r: (r["v_eff_mm_s"], r["mass_scaling"], PRECISIONS.index(r["precision"])))
        ref = rs[0]

        def at(r, e):  # linear interpolation of the force at strain e
            x, y = r["strain"], r["force"]
            for k in range(1, len(x)):
                if x[k] >= e:
                    t = (e - x[k - 1]) / (x[k] - x[k - 1]) if x[k] > x[k - 1] else 0
                    return y[k - 1] + t * (y[k] - y[k - 1])
            return y[-1]

        norm = math.sqrt(sum(f * f for f in ref["force"]))
        pk_ref = max(ref["force"])
        e_ref = ref["strain"][ref["force"].index(pk_ref)]
        for r in rs:
            l2 = math.sqrt(sum((at(r, e) - f) ** 2 for e, f in zip(ref["strain"], ref["force"]))) / norm
            pk = max(r["force"])
            e_pk = r["strain"][r["force"].index(pk)]
            table.append(dict(set=s, precision=r["precision"], v_mm_s=r["v_mm_s"], mass_scaling=r["mass_scaling"], v_eff_mm_s=r["v_eff_mm_s"],
                              reference=r is ref, steps=r["steps"], wall_s=r["wall_s"], particles=r["particles"],
                              bonds=r["bonds"], l2_force_rel=l2, peak_force_N=pk, peak_force_err_rel=pk / pk_ref - 1,
                              peak_strain=e_pk, peak_strain_err=e_pk - e_ref,
                              broken_fraction_end=r["broken"][-1] / r["bonds"] if r["bonds"] else None,
                              broken_per_percent_strain=(r["broken"][-1] / r["bonds"]) / (100 * r["strain"][-1])
                              if r["bonds"] and r["strain"][-1] > 0 else None,
                              contact_fraction_start=r["contact"][0], contact_fraction_end=r["contact"][-1]))
    json.dump(dict(raw_diameter_m=d_raw, runs=table), open(os.path.join(out, "speed_study.json"), "w"), indent=1)
    print("%-3s %-6s %8s %8s %8s %9s %8s %8s %8s %8s %8s" % ("set", "prec", "v mm/s", "S", "v_eff", "steps", "wall s", "L2", "peak", "e_peak", "broken"))
    for t in table:
        print("%-3s %-6s %8g %8g %8g %9s %8s %8.4f %+8.4f %+8.4f %8.4f%s" % (
            t["set"], t["precision"], t["v_mm_s"], t["mass_scaling"], t["v_eff_mm_s"], t["steps"], t["wall_s"], t["l2_force_rel"],
            t["peak_force_err_rel"], t["peak_strain_err"], t["broken_fraction_end"] or 0, "  (reference)" if t["reference"] else ""))
    # SVG: set A's curves.
    a = sorted([r for r in runs if r["set"] == "A"], key=lambda r: r["v_eff_mm_s"])
    if a:
        W, H, L, B = 640, 400, 60, 40
        xm = max(max(r["strain"]) for r in a) or 1
        ym = max(max(r["force"]) for r in a) or 1
        colours = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666", "#1f78b4", "#b2df8a", "#fb9a99"]
        svg = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="12">' % (W, H),
               '<rect width="100%" height="100%" fill="white"/>',
               '<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="black"/>' % (L, H - B, W - 10, H - B),
               '<line x1="%d" y1="%d" x2="%d" y2="10" stroke="black"/>' % (L, H - B, L),
               '<text x="%d" y="%d" text-anchor="middle">strain (platen displacement / raw diameter)</text>' % ((L + W) // 2, H - 8),
               '<text x="14" y="%d" transform="rotate(-90 14 %d)" text-anchor="middle">platen force (N)</text>' % (H // 2, H // 2)]
        for k in range(6):
            x = L + (W - 10 - L) * k / 5
            svg.append('<text x="%.0f" y="%d" text-anchor="middle">%.3f</text>' % (x, H - B + 15, xm * k / 5))
            y = H - B - (H - B - 10) * k / 5
            svg.append('<text x="%d" y="%.0f" text-anchor="end">%.3g</text>' % (L - 4, y + 4, ym * k / 5))
        for i, r in enumerate(a):
            pts = " ".join("%.1f,%.1f" % (L + (W - 10 - L) * e / xm, H - B - (H - B - 10) * f / ym) for e, f in zip(r["strain"], r["force"]))
            c = colours[i % len(colours)]
            svg.append('<polyline fill="none" stroke="%s" stroke-width="1.2" points="%s"/>' % (c, pts))
            svg.append('<text x="%d" y="%d" fill="%s">v_eff %g mm/s (S %g)</text>' % (L + 10, 24 + 14 * i, c, r["v_eff_mm_s"], r["mass_scaling"]))
        svg.append("</svg>")
        open(os.path.join(out, "speed_study.svg"), "w").write("\n".join(svg))


if __name__ == "__main__":
    main()
