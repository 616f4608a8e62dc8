#!/usr/bin/env python3
"""LIGGGHTS input for the PelletBPM granular benchmark block (bench/compare/run.sh):

    python3 bench/compare/liggghts_input.py scene.txt STEPS OUTDIR

scene.txt from `bench_cpu_step --export --bond-fraction 0 --spacing-ratio 1.98` (overlapping
neighbours, no bonds): the same spheres, velocities, material and dt. Writes OUTDIR/data.lig and
OUTDIR/in.lig: Hertz normal + Mindlin tangential with history (`pair_style gran model hertz
tangential history`, the model PelletBPM's contacts follow), restitution 0.5, friction 0.5, no
gravity, fixed box walls far from the block, the same Verlet skin as PelletBPM's default
(0.1 of the mean radius)."""
import os, sys

path, steps, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
lines = open(path).read().split("\n")
dt = float(lines[0].split()[1])
E, nu, rho = map(float, lines[1].split()[1:4])
n = int(lines[3].split()[1])
parts = [list(map(float, lines[4 + i].split())) for i in range(n)]
lo = [min(p[a] - p[3] for p in parts) for a in range(3)]
hi = [max(p[a] + p[3] for p in parts) for a in range(3)]
pad = [0.5 * (h - l) for l, h in zip(lo, hi)]
rmean = sum(p[3] for p in parts) / n
os.makedirs(out, exist_ok=True)
with open(os.path.join(out, "data.lig"), "w") as f:
    f.write(f"PelletBPM benchmark block\n\n{n} atoms\n1 atom types\n\n")
    for a, name in enumerate("xyz"):
        f.write(f"{lo[a] - pad[a]:.17g} {hi[a] + pad[a]:.17g} {name}lo {name}hi\n")
    f.write("\nAtoms\n\n")
    for i, p in enumerate(parts):
        f.write(f"{i + 1} 1 {2 * p[3]:.17g} {rho:.17g} {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}\n")
    f.write("\nVelocities\n\n")
    for i, p in enumerate(parts):
        f.write(f"{i + 1} {p[4]:.17g} {p[5]:.17g} {p[6]:.17g} 0 0 0\n")
with open(os.path.join(out, "in.lig"), "w") as f:
    f.write(f"""atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
read_data {os.path.join(out, 'data.lig')}
neighbor {0.1 * rmean:.17g} bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype {E:.17g}
fix m2 all property/global poissonsRatio peratomtype {nu:.17g}
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hertz tangential history
pair_coeff * *
timestep {dt:.17g}
fix integr all nve/sphere
thermo 1000
run 5
run {steps}
""")
