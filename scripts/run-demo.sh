#!/usr/bin/env bash
# The main job on the built-in default data: pellet phantom -> CT volume file -> solid mask (.vdb)
# -> external surface (Sect. 2.5.2) -> bonded-particle structure (Sect. 2.2.2, structure.h5 + .xdmf)
# -> the first 0.4 ms of a radial compression with bpm-run (data/scenes/demo-compression.toml;
# results.h5 + .xdmf + history.csv) -> porecompare of the structure against the CT mask
# (compare/metrics.json + compare/report.html). Usage: scripts/run-demo.sh [BUILD_DIR] [OUT_DIR] [--sample]
# (later issues extend it with the devolatilization run and the HTML report).
set -euo pipefail
build=${1:-build/release}
out=${2:-out/demo}
size=${3:-}
bin="$build/apps/ct2bpm"
run="$build/apps/bpm-run"
cmp="$build/apps/porecompare"
here=$(cd "$(dirname "$0")/.." && pwd)
for b in "$bin" "$run" "$cmp"; do
  [ -x "$b" ] || { echo "run-demo: $b not found; build first (see README)" >&2; exit 2; }
done
mkdir -p "$out"
# A rerun replaces the demo's own outputs (--force); the programs refuse that by default.
ct2bpm=("$bin" --force); bpmrun=("$run" --force); porecompare=("$cmp" --force)
"${ct2bpm[@]}" phantom $size --out "$out/phantom.mha" --truth "$out/phantom-truth.vdb" --json "$out/phantom.json" >/dev/null
"${ct2bpm[@]}" mask --ct "$out/phantom.mha" --out "$out/mask.vdb" --json "$out/mask.json" >/dev/null
"${ct2bpm[@]}" surface --mask "$out/mask.vdb" --out "$out/surface.vdb" --json "$out/surface.json" >/dev/null
echo "run-demo: building the bonded-particle structure (about 2 min on 2 cores for the full pellet)" >&2
"${ct2bpm[@]}" build --mask "$out/mask.vdb" --out "$out/structure.h5" --json "$out/structure.json" >/dev/null
echo "run-demo: compressing it for 0.4 ms of simulated time (about 1.5 min on 2 cores for the full pellet)" >&2
"${bpmrun[@]}" --scene "$here/data/scenes/demo-compression.toml" --structure "$out/structure.h5" --out "$out/results.h5" \
  > "$out/results.txt"
echo "run-demo: comparing the structure's porosity and pores with the CT (about 2 min on 2 cores for the full pellet)" >&2
"${porecompare[@]}" -q --mask "$out/mask.vdb" --structure "$out/structure.h5" --out "$out/compare"
echo "run-demo: results in $out:"
ls -l "$out"
python3 - "$out" <<'PY' 2>/dev/null || cat "$out/surface.json"
import json, sys
d = sys.argv[1]
p, m, s, b = (json.load(open(f"{d}/{n}.json")) for n in ("phantom", "mask", "surface", "structure"))
print(f"phantom: {p['dims']} voxels at {p['voxel_size_m']*1e6:.1f} um, truth porosity {p['truth_porosity']:.4f}")
print(f"mask:    {m['threshold_method']} threshold {m['threshold']:.0f}, {m['solid_voxels']} solid voxels")
print(f"surface: {s['boundary_voxels']} boundary voxels, external area {s['external_area_mm2']:.1f} mm^2 "
      f"(cylinder's geometric area {p['geometric_area_m2']*1e6:.1f} mm^2)")
print(f"structure: {b['particles']} particles, {b['bonds']} bonds ({b['bond_ratio']:.2f} per particle), "
      f"wall time {sum(b['seconds'].values()):.0f} s")
import csv
h = list(csv.DictReader(open(f"{d}/results.history.csv")))
f = max(abs(float(r["wall1_force_x [N]"])) for r in h)
print(f"solver:  {len(h)} history rows to t = {float(h[-1]['time [s]'])*1e3:.2f} ms, peak platen force {f:.3g} N, "
      f"{h[-1]['broken_bonds [1]']} broken bonds")
c = json.load(open(f"{d}/compare/metrics.json"))
print(f"compare: porosity in the hull CT {c['porosity_ct']:.4f} / model {c['porosity_model']:.4f}, open "
      f"{c['open_porosity_ct']:.4f} / {c['open_porosity_model']:.4f}, Dice of the pores {c['dice_pores']:.3f}, "
      f"median pore diameter {c['pore_sizes_ct']['d50_m']*1e6:.0f} / {c['pore_sizes_model']['d50_m']*1e6:.0f} um")
print(open(f"{d}/results.txt").read().strip())
PY
