#!/usr/bin/env bash
# The devolatilization study of Sect. 3.2 on the 15 mm pellet: the six data/scenes/devol-*.toml
# scenes (thermal + drying + pyrolysis + shrinkage of radii, bonds and areas; no mechanics) on the
# bonded 6 x 15 mm cylinder of 130 um particles with its bonds conductance-normalized (network
# k_eff = k per axis: tests/solver_io/test_conduction_cylinder.cpp shows why), each run to full
# conversion; prints one row per scene (final mass ratio, time to 90 % of the final mass loss, peak
# core-surface temperature difference and when) and writes OUT/devol-study.csv.
# Usage: scripts/devol-study.sh [BUILD_DIR] [OUT_DIR] [SCENES...]   (~5 min on 2 cores for all six)
set -euo pipefail
build=${1:-build/release}
out=${2:-out/devol}
shift 2 2>/dev/null || true
here=$(cd "$(dirname "$0")/.." && pwd)
scenes=("$@")
[ ${#scenes[@]} -eq 0 ] && scenes=(673K-h450 673K 873K 923K 1123K 1173K)
mkdir -p "$out"
# STRUCTURE=path overrides the structure (e.g. the generator's flux-normalized one, to compare).
structure=${STRUCTURE:-$out/cylinder-R3mm-L15mm-k.h5}
if [ -z "${STRUCTURE:-}" ] && [ ! -f "$structure" ]; then
  "$build/apps/ct2bpm" -q --force conductivity --structure "$here/data/structures/cylinder-R3mm-L15mm.h5" --margin 0.3mm \
    --out "$structure" --json "$out/conductivity.json"
fi
for s in "${scenes[@]}"; do
  echo "devol-study: devol-$s" >&2
  /usr/bin/time -f "%e s wall, %M kB" -o "$out/devol-$s.time" "$build/apps/bpm-run" -q --force --scene "$here/data/scenes/devol-$s.toml" \
    --structure "$structure" --out "$out/devol-$s.h5" > "$out/devol-$s.txt"
done
python3 - "$out" "${scenes[@]}" <<'PY'
import csv, sys
out, scenes = sys.argv[1], sys.argv[2:]
rows = []
print(f"{'scene':>10} {'m/m0 end':>9} {'t90 [s]':>8} {'t_end [s]':>9} {'peak dT [K]':>11} {'at [s]':>7} {'T_core there [K]':>16} {'energy res.':>11} {'wall':>14}")
for s in scenes:
    h = list(csv.DictReader(open(f"{out}/devol-{s}.history.csv")))
    t = [float(r["time [s]"]) for r in h]
    m = [float(r["mass_ratio [1]"]) for r in h]
    core = [float(r["core_temperature [K]"]) for r in h]
    surf = [float(r["surface_temperature [K]"]) for r in h]
    heat = float(h[-1]["heat_in [J]"]); res = float(h[-1]["energy_residual [J]"])
    loss = 1 - m[-1]
    t90 = next(tt for tt, mm in zip(t, m) if 1 - mm >= 0.9 * loss)
    d = [sv - cv for sv, cv in zip(surf, core)]
    k = max(range(len(d)), key=lambda i: d[i])
    wall = open(f"{out}/devol-{s}.time").read().split(",")[0]
    rows.append(dict(scene=s, mass_ratio_end=m[-1], t90_s=t90, t_end_s=t[-1], peak_dT_K=d[k], peak_at_s=t[k],
                     core_T_at_peak_K=core[k], energy_residual=res / heat, wall=wall))
    print(f"{s:>10} {m[-1]:9.4f} {t90:8.1f} {t[-1]:9.1f} {d[k]:11.1f} {t[k]:7.1f} {core[k]:16.1f} {res/heat:11.2e} {wall:>14}")
with open(f"{out}/devol-study.csv", "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0]))
    w.writeheader(); w.writerows(rows)
PY
