# Yade's cost per bond-step on the PelletBPM benchmark block (bench/compare/run.sh):
#   yade -n -x -j1 bench/compare/yade_bonded.py scene.txt STEPS
# scene.txt from `bench_cpu_step --export`: the same spheres, velocities, bonds and dt. The bonds are
# Yade's cohesive frictional contacts with moments (CohFrictMat + CohFrictPhys +
# Law2_ScGeom6D_CohFrictPhys_CohesionMoment: normal, shear, bending and twisting, as PelletBPM's
# bonds), created for exactly the listed pairs; the collider runs every step as PelletBPM's
# neighbour list does (no contact closes: the spheres are 0.2 R apart). Prints one JSON object.
import json, math, os, sys, time

path, steps = sys.argv[1], int(sys.argv[2])
lines = open(path).read().split("\n")
k = 0
dt = float(lines[k].split()[1]); k += 1
E, nu, rho = map(float, lines[k].split()[1:4]); k += 1
bE, bnu, sigma, tau = map(float, lines[k].split()[1:5]); k += 1
n = int(lines[k].split()[1]); k += 1
parts = [list(map(float, lines[k + i].split())) for i in range(n)]; k += n
m = int(lines[k].split()[1]); k += 1
bonds = [lines[k + i].split() for i in range(m)]

# Yade's cohesive normal stiffness is kn = 2 E r1 r2 / (r1 + r2) (= E r for equal spheres); PelletBPM's
# bond is E_b pi R_b^2 / L. Yade's E is chosen so that the two are equal for the mean bond (the same
# dt is then stable in both; the cost of a step does not depend on E).
def dist(i, j):
    a, b = parts[int(i)], parts[int(j)]
    return math.sqrt(sum((a[q] - b[q]) ** 2 for q in range(3)))
meanL = sum(dist(i, j) for i, j, rb in bonds) / m
meanRb = sum(float(rb) for i, j, rb in bonds) / m
meanR = sum(p[3] for p in parts) / n
youngYade = bE * math.pi * meanRb ** 2 / meanL / meanR
O.materials.append(CohFrictMat(young=youngYade, poisson=bnu, density=rho, frictionAngle=math.atan(0.5), normalCohesion=sigma,
                               shearCohesion=tau, momentRotationLaw=True, isCohesive=True, label="wood"))
for x, y, z, r, vx, vy, vz in parts:
    b = utils.sphere((x, y, z), r, material="wood")
    b.state.vel = (vx, vy, vz)
    O.bodies.append(b)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=1.8, label="bo")]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=1.8, label="ig")],
                    [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, label="ip")],
                    [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=True)]),
    NewtonIntegrator(damping=0.0),
]
O.dt = dt
t0 = time.time()
for i, j, rb in bonds:
    I = utils.createInteraction(int(i), int(j))
    # the bond at rest at the distance it is made (the spheres are apart): zero normal force now
    I.phys.unp = I.geom.penetrationDepth
setup = time.time() - t0
ip.setCohesionNow = False
ig.interactionDetectionFactor = 1.0
bo.aabbEnlargeFactor = 1.0
cohesive = sum(1 for I in O.interactions if I.isReal and I.phys.cohesionBroken is False)
O.run(5, True)  # warm-up
t1 = time.time()
O.run(steps, True)
wall = time.time() - t1
real = sum(1 for I in O.interactions if I.isReal)
broken = sum(1 for I in O.interactions if I.isReal and I.phys.cohesionBroken) + (m - real)
print(json.dumps({"code": "yade", "version": version, "threads": O.numThreads, "particles": n, "bonds": m,
                  "cohesive_interactions": cohesive, "real_interactions_end": real, "bonds_lost": broken,
                  "young_modulus_yade": youngYade, "steps": steps, "dt_s": dt,
                  "setup_s": setup, "ms_per_step": 1e3 * wall / steps, "ns_per_bond_step": 1e9 * wall / steps / m}))
