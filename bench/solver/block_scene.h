#pragma once
// The benchmark scenes of the solver, shared by bench_cpu_step, bench_gpu_step and
// bench_precision so that every backend is timed on the same particles and bonds.
//
// A jittered simple cubic block of spheres (R = 130 um, spacing 2.2 R = 286 um, jitter +-2 % of the
// spacing per axis, so no two spheres overlap at the start), bonds of R_b = 50 um between neighbours
// closer than 1.5 spacings (face and edge neighbours, ~8.7 bonds per particle), E = 160 MPa,
// rho = 1200 kg/m^3, random velocities of 1 mm/s (solver/scene_builder.h, seed 42).
//   side 51:                      132,651 particles / 1,155,150 bonds (the paper's devolatilization
//                                 run has 130 k / 1.3 M)
//   side 52, bond fraction 0.9, plates: 140,608 particles / ~1.1 M bonds between two plates, the top
//                                 one moving down at plate_speed (the paper's compression run:
//                                 140 k / 1.1 M)
// Bonds are dropped, when bondFraction < 1, by a fixed-seed Bernoulli draw per bond.
#include <random>

#include "solver/scene.h"
#include "solver/scene_builder.h"

namespace pbpm::bench {

struct BlockBench {
  int side = 51;
  bool contacts = true;
  bool plates = false;        // two z-normal plates touching the block; the top one moves down
  double plateSpeed = 0.05;   // m/s
  double bondFraction = 1.0;  // share of the lattice bonds kept
  double spacingRatio = 2.2;  // lattice spacing / R (below 2: neighbours overlap, contacts act)
};

inline Scene makeBenchBlock(const BlockBench& o) {
  Scene s;
  s.particleMaterials = {ParticleMaterial{"block", 1200.0, 160e6, 0.3}};
  s.bondMaterials = {BondMaterial{"bond", 160e6, 0.3, 30e6, 30e6}};
  s.contacts.enabled = o.contacts;
  BlockSpec b;
  b.nx = b.ny = b.nz = o.side;
  b.radius = 130e-6;
  b.spacing = o.spacingRatio * b.radius;
  b.jitter = 0.02 * b.spacing;
  b.bondReach = 1.5;
  b.bondRadius = 50e-6;
  b.randomVelocity = 1e-3;
  addBondedBlock(s, b);
  if (o.bondFraction < 1.0) {
    std::mt19937_64 rng(7);
    std::bernoulli_distribution keep(o.bondFraction);
    std::vector<BondSpec> kept;
    kept.reserve(s.bonds.size());
    for (const BondSpec& bond : s.bonds)
      if (keep(rng)) kept.push_back(bond);
    s.bonds.swap(kept);
  }
  if (o.plates) {
    double zlo = 1e300, zhi = -1e300;
    for (const ParticleSpec& p : s.particles) {
      zlo = std::min(zlo, p.position.z - p.radius);
      zhi = std::max(zhi, p.position.z + p.radius);
    }
    WallSpec bottom, top;
    bottom.name = "bottom";
    bottom.point = {0, 0, zlo};
    bottom.normal = {0, 0, 1};
    top.name = "top";
    top.point = {0, 0, zhi};
    top.normal = {0, 0, -1};
    top.velocity = {0, 0, -o.plateSpeed};
    s.walls = {bottom, top};
  }
  return s;
}

}  // namespace pbpm::bench
