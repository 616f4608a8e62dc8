#!/usr/bin/env bash
# PelletBPM's CPU solver side by side with Yade (bonded mechanics) and LIGGGHTS (Hertz granular),
# on the same scene, the same number of threads / MPI ranks (issue 12). Both scenes come from
# bench_cpu_step's block (bench/solver/block_scene.h), exported as text so the peers read the very
# same spheres, velocities, bonds and dt:
#   bonded:   jittered simple cubic block, spacing 2.2 R, face + edge bonds (~8.7 per particle)
#             -> Yade CohFrictMat with moments (yade_bonded.py)
#   granular: the same block at spacing 1.98 R, no bonds (neighbours overlap: Hertz-Mindlin
#             contacts act) -> LIGGGHTS `gran model hertz tangential history` (liggghts_input.py)
#   BENCH=build/release/bench/solver/bench_cpu_step OUT=out/compare SIDE=27 STEPS=200 THREADS="1 2" \
#     bash bench/compare/run.sh
# Prints (and writes OUT/compare.json) ns per bond-step / per particle-step of each code and the
# ratios (PelletBPM bonded in double and in mixed precision; Yade in double). Needs Debian's `yade` and `liggghts` (apt-get install yade liggghts).
set -euo pipefail
: "${BENCH:?path to bench_cpu_step}"
OUT=${OUT:-out/compare}; SIDE=${SIDE:-27}; STEPS=${STEPS:-200}; THREADS=${THREADS:-1 2}
HERE=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$OUT"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
for t in $THREADS; do
  "$BENCH" --side "$SIDE" --steps "$STEPS" --threads "$t" --export "$OUT/bonded.txt" > "$OUT/pbpm-bonded-$t.json" 2> /dev/null
  "$BENCH" --side "$SIDE" --steps "$STEPS" --threads "$t" --mixed > "$OUT/pbpm-bonded-mixed-$t.json" 2> /dev/null
  yade -n -x -j"$t" "$HERE/yade_bonded.py" "$OUT/bonded.txt" "$STEPS" 2> "$OUT/yade-$t.log" | grep '^{"code"' > "$OUT/yade-bonded-$t.json"
  "$BENCH" --side "$SIDE" --steps "$STEPS" --threads "$t" --bond-fraction 0 --spacing-ratio 1.98 \
    --export "$OUT/granular.txt" > "$OUT/pbpm-granular-$t.json" 2> /dev/null
  python3 "$HERE/liggghts_input.py" "$OUT/granular.txt" "$STEPS" "$OUT/lig"
  mpirun -np "$t" liggghts -in "$OUT/lig/in.lig" -log "$OUT/lig/log-$t.txt" > "$OUT/lig/stdout-$t.txt" 2>&1
done
python3 - "$OUT" "$THREADS" "$STEPS" <<'PY'
import json, re, sys, platform
out, threads, steps = sys.argv[1], sys.argv[2].split(), int(sys.argv[3])
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
res = {"benchmark": "compare", "cpu": cpu, "cores": len([l for l in open("/proc/cpuinfo") if l.startswith("processor")]),
       "steps": steps, "runs": []}
for t in threads:
    pb = json.load(open(f"{out}/pbpm-bonded-{t}.json"))
    pm = json.load(open(f"{out}/pbpm-bonded-mixed-{t}.json"))
    ya = json.loads(open(f"{out}/yade-bonded-{t}.json").read())
    pg = json.load(open(f"{out}/pbpm-granular-{t}.json"))
    log = open(f"{out}/lig/log-{t}.txt").read()
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", log)
    lt, procs, lsteps, atoms = loops[-1]
    pairs = re.findall(r"Total # of neighbors = (\d+)", log)
    lig_ns = 1e9 * float(lt) / int(lsteps) / int(atoms)
    pb_gran_ns = 1e6 * pg["ms_per_step"] / pg["particles"]
    res["runs"].append({
        "threads": int(t),
        "bonded": {"particles": pb["particles"], "bonds": pb["bonds"], "pelletbpm_ns_per_bond_step": pb["ns_per_bond_step"],
                   "yade_ns_per_bond_step": ya["ns_per_bond_step"], "yade_cohesive_interactions": ya["cohesive_interactions"],
                   "yade_bonds_lost": ya["bonds_lost"], "pelletbpm_broken_bonds": pb["broken_bonds"],
                   "yade_over_pelletbpm": ya["ns_per_bond_step"] / pb["ns_per_bond_step"],
                   "pelletbpm_mixed_ns_per_bond_step": pm["ns_per_bond_step"],
                   "yade_over_pelletbpm_mixed": ya["ns_per_bond_step"] / pm["ns_per_bond_step"]},
        "granular": {"particles": pg["particles"], "pelletbpm_contact_pairs_listed": pg["contact_pairs_listed"],
                     "liggghts_neighbors": int(pairs[-1]) if pairs else None, "liggghts_procs": int(procs),
                     "pelletbpm_ns_per_particle_step": pb_gran_ns, "liggghts_ns_per_particle_step": lig_ns,
                     "pelletbpm_over_liggghts": pb_gran_ns / lig_ns},
    })
json.dump(res, open(f"{out}/compare.json", "w"), indent=1)
print(json.dumps(res, indent=1))
PY
