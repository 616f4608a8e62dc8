#!/usr/bin/env bash
# The main job on the built-in default data: pellet phantom -> CT volume file -> solid mask (.vdb)
# -> external surface (Sect. 2.5.2) -> bonded-particle structure (Sect. 2.2.2, structure.h5 + .xdmf)
# -> devolatilization of a 2 mm slice of it for 6 s in the 1173 K bed (data/scenes/demo-devol.toml:
# mechanics, heat, drying, pyrolysis, shrinkage and breakage; devol.h5 + .xdmf + history.csv)
# -> porecompare of the devolatilized slice against the CT (metrics.json + report.html)
# -> radial compression of a 1 mm slice of the devolatilized state (data/scenes/compression.toml;
# compression.h5) -> its force-displacement report (compression/report.html).
# Usage: scripts/run-demo.sh [BUILD_DIR] [OUT_DIR] [--sample]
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
echo "run-demo: devolatilizing a 2 mm slice of it for 6 s at 1173 K (about 3 min on 2 cores for the full pellet)" >&2
"${bpmrun[@]}" -q --scene "$here/data/scenes/demo-devol.toml" --structure "$out/structure.h5" --out "$out/devol.h5" \
  > "$out/devol.txt"
echo "run-demo: comparing the devolatilized slice's porosity and pores with the CT (about 40 s on 2 cores)" >&2
"${porecompare[@]}" -q --mask "$out/mask.vdb" --results "$out/devol.h5" --out "$out"
echo "run-demo: compressing a 1 mm slice of the devolatilized state to 10 % strain (about 1.5 min on 2 cores)" >&2
"${bpmrun[@]}" -q --scene "$here/data/scenes/compression.toml" --structure "$out/devol.h5:last" \
  --out "$out/compression.h5" > "$out/compression.txt"
"${porecompare[@]}" -q --mask "$out/mask.vdb" --results "$out/compression.h5" --out "$out/compression"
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
h = list(csv.DictReader(open(f"{d}/devol.history.csv")))
last = h[-1]
print(f"devol:   {len(h)} history rows to t = {float(last['time [s]']):.1f} s, mass ratio {float(last['mass_ratio [1]']):.3f}, "
      f"{last['broken_bonds [1]']} broken bonds, {last['fragments [1]']} fragments")
c = json.load(open(f"{d}/metrics.json"))
print(f"compare: porosity CT {c['porosity_ct']:.4f} / devolatilized model {c['porosity_model']:.4f} (its own hull; "
      f"{c['porosity_model_with_particle_porosity']:.4f} with the particles' porosity), open "
      f"{c['open_porosity_ct']:.4f} / {c['open_porosity_model']:.4f}, median pore diameter "
      f"{c['pore_sizes_ct']['d50_m']*1e6:.0f} / {c['pore_sizes_model']['d50_m']*1e6:.0f} um: {d}/report.html")
k = json.load(open(f"{d}/compression/metrics.json")).get("compression", {})
if k:
    print(f"compression: peak force {k['peak_force_N']:.3g} N at {100*k['peak_strain']:.1f} % strain, "
          f"{100*k['final_broken_fraction']:.2f} % of the bonds broken at {100*k['final_strain']:.1f} %: "
          f"{d}/compression/report.html")
print(open(f"{d}/devol.txt").read().strip())
PY
