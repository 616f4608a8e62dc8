#!/usr/bin/env bash
# What mass scaling of the mechanics costs (the conversion issue: "measure its error against an
# unscaled run on a small pellet"): the coupled structural scene (data/scenes/devol-structure-1173K.toml,
# all physics on, surface updates off) on a small bonded pellet (1 x 1 mm cylinder of 130 um
# particles, built here), for the first END seconds, at several mass scalings; per run the wall
# time, the broken-bond fraction at the end and its L2 difference over time, the final mass ratio
# and the pellet's final extent, each against the least-scaled run. Prints a table, writes CSV.
# Usage: scripts/mass-scaling-study.sh [BUILD_DIR] [OUT_DIR] [END] [SCALINGS...]
set -euo pipefail
build=${1:-build/release}
out=${2:-out/mass-scaling}
end=${3:-1.0}
shift 3 2>/dev/null || true
scalings=("$@")
[ ${#scalings[@]} -eq 0 ] && scalings=(1e2 1e3 1e4 1e5 1e6)
here=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
[ -f "$out/small.h5" ] || "$build/apps/ct2bpm" -q build --cylinder 1mm,1mm --voxel-size 12um --seed 1 --out "$out/small.h5"
for f in "${scalings[@]}"; do
  sed -e "s/^mass_scaling = .*/mass_scaling = $f/" -e "s/^end_time = .*/end_time = $end/" \
      -e "s/^surface_update_broken_fraction = .*/surface_update_broken_fraction = 0.0/" \
      -e "s/^surface_update_interval = .*/surface_update_interval = 0.0/" \
      -e "s/^history_every_time = .*/history_every_time = 0.01/" -e "s/^snapshot_every_time = .*/snapshot_every_time = 0.0/" \
      "$here/data/scenes/devol-structure-1173K.toml" > "$out/scene-$f.toml"
  echo "mass-scaling-study: scaling $f" >&2
  /usr/bin/time -f "%e" -o "$out/run-$f.time" "$build/apps/bpm-run" -q --force --scene "$out/scene-$f.toml" \
    --structure "$out/small.h5" --out "$out/run-$f.h5" > "$out/run-$f.txt"
done
python3 - "$out" "${scalings[@]}" <<'PY'
import csv, sys, bisect
out, scal = sys.argv[1], sys.argv[2:]
def load(f):
    h = list(csv.DictReader(open(f"{out}/run-{f}.history.csv")))
    col = lambda k: [float(r[k]) for r in h]
    return col("time [s]"), col("broken_bonds [1]"), col("mass_ratio [1]"), col("core_temperature [K]")
ref = load(scal[0])
def at(t, y, x):
    i = bisect.bisect_left(t, x)
    return y[min(max(i, 0), len(y) - 1)]
rows = []
print(f"{'scaling':>8} {'wall [s]':>9} {'mech steps':>10} {'broken end':>10} {'L2 broken vs ref':>16} {'m/m0 end':>9} {'dm/m0 vs ref':>12}")
for f in scal:
    t, b, m, c = load(f)
    txt = open(f"{out}/run-{f}.txt").read()
    steps = txt.split(" at step ")[1].split(",")[0]
    xs = [k * 0.01 for k in range(1, int(min(t[-1], ref[0][-1]) / 0.01))]
    l2 = (sum((at(t, b, x) - at(ref[0], ref[1], x)) ** 2 for x in xs) / max(1, sum(at(ref[0], ref[1], x) ** 2 for x in xs))) ** 0.5
    wall = open(f"{out}/run-{f}.time").read().strip()
    rows.append(dict(scaling=f, wall_s=wall, steps=steps, broken_end=b[-1], l2_broken=l2, mass_ratio=m[-1],
                     dmass=m[-1] - ref[2][-1]))
    print(f"{f:>8} {wall:>9} {steps:>10} {b[-1]:10.0f} {l2:16.3e} {m[-1]:9.5f} {m[-1]-ref[2][-1]:12.2e}")
with open(f"{out}/mass-scaling.csv", "w", newline="") as fh:
    w = csv.DictWriter(fh, fieldnames=list(rows[0])); w.writeheader(); w.writerows(rows)
PY
