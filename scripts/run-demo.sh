#!/usr/bin/env bash
# The main job on the built-in default data, through the study driver: pelletbpm runs
# data/studies/demo.toml (phantom -> solid mask -> structure -> 6 s devolatilization of a 2 mm slice
# at 1173 K -> compression of a 1 mm slice of it -> porecompare of both; one folder per stage, each
# skipped when unchanged, an interrupted run resumed), then this prints the main numbers.
# Usage: scripts/run-demo.sh [BUILD_DIR] [OUT_DIR] [--sample]   (--sample: data/studies/demo-sample.toml)
set -euo pipefail
build=${1:-build/release}
out=${2:-out/demo}
study=data/studies/demo.toml
[ "${3:-}" = "--sample" ] && study=data/studies/demo-sample.toml
here=$(cd "$(dirname "$0")/.." && pwd)
[ -x "$build/apps/pelletbpm" ] || { echo "run-demo: $build/apps/pelletbpm not found; build first (see README)" >&2; exit 2; }
echo "run-demo: $study -> $out (about 7 min on 2 cores for the full phantom)" >&2
"$build/apps/pelletbpm" "$here/$study" --out "$out"
echo "run-demo: results in $out:"
ls "$out"
python3 - "$out" <<'PY'

import json, sys
d = sys.argv[1]
m = json.load(open(f"{d}/01-mask/mask.json"))
b = json.load(open(f"{d}/02-structure/structure.json"))
print(f"mask:    {m['threshold_method']} threshold {m['threshold']:.0f}, {m['solid_voxels']} solid voxels")
print(f"structure: {b['particles']} particles, {b['bonds']} bonds ({b['bond_ratio']:.2f} per particle), "
      f"wall time {sum(b['seconds'].values()):.0f} s")
import csv
h = list(csv.DictReader(open(f"{d}/03-run-devol/results.history.csv")))
last = h[-1]
print(f"devol:   {len(h)} history rows to t = {float(last['time [s]']):.1f} s, mass ratio {float(last['mass_ratio [1]']):.3f}, "
      f"{last['broken_bonds [1]']} broken bonds, {last['fragments [1]']} fragments")
c = json.load(open(f"{d}/05-compare-devol/metrics.json"))
print(f"compare: porosity CT {c['porosity_ct']:.4f} / devolatilized model {c['porosity_model']:.4f} (its own hull; "
      f"{c['porosity_model_with_particle_porosity']:.4f} with the particles' porosity), open "
      f"{c['open_porosity_ct']:.4f} / {c['open_porosity_model']:.4f}, median pore diameter "
      f"{c['pore_sizes_ct']['d50_m']*1e6:.0f} / {c['pore_sizes_model']['d50_m']*1e6:.0f} um: {d}/05-compare-devol/report.html")
k = json.load(open(f"{d}/06-compare-compression/metrics.json")).get("compression", {})
if k:
    print(f"compression: peak force {k['peak_force_N']:.3g} N at {100*k['peak_strain']:.1f} % strain, "
          f"{100*k['final_broken_fraction']:.2f} % of the bonds broken at {100*k['final_strain']:.1f} %: "
          f"{d}/06-compare-compression/report.html")
print(open(f"{d}/03-run-devol/log.txt").read().strip())
PY
