#pragma once
// Test structures for the voxelization, flux and VDB tests: a particle/bond container with the
// views the imaging functions take, and a seeded random generator whose parameters each test picks.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "imaging/structure_view.h"
#include "imaging/volume.h"

namespace pbpm::test {

struct Structure {
  std::vector<double> pos, rad, brad;
  std::vector<std::int64_t> pair;
  ParticlesView P() const { return {pos.data(), rad.data(), rad.size()}; }
  BondsView B() const { return {pair.data(), brad.data(), brad.size()}; }
  int particle(double x, double y, double z, double r) {
    pos.insert(pos.end(), {x, y, z});
    rad.push_back(r);
    return int(rad.size()) - 1;
  }
  void bond(int a, int b, double r) {
    pair.insert(pair.end(), {a, b});
    brad.push_back(r);
  }
};

// All lengths in voxels of the grid.
struct RandomStructureSpec {
  double margin = 3;          // centres lie up to this far outside each face of the grid
  double tieFraction = 0;     // share of coordinates put on exact half-voxel ties (0: no draw)
  bool degeneratePair = false;  // add two bonded particles that snap onto one voxel
  double maxBondLength = 20;  // bonds only between centres closer than this
  double bondRadiusMin = 0.8, bondRadiusSpan = 3.5;  // radii uniform in [min, min + span)
};

// n particles of radius 2-6 voxels at random positions (per coordinate: a uniform draw, then the
// tie draw when tieFraction > 0), then m bonds between random near pairs.
inline Structure randomStructure(const GridGeometry& g, int n, int m, unsigned seed, const RandomStructureSpec& spec) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Structure s;
  const double vs = g.voxel_size;
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const double t = -spec.margin + (g.dims[a] + 2 * spec.margin) * U(rng);
      const double idx = spec.tieFraction > 0 && U(rng) < spec.tieFraction ? std::floor(t) + 0.5 : t;
      s.pos.push_back(g.origin[a] + idx * vs);
    }
    s.rad.push_back((2.0 + 4.0 * U(rng)) * vs);
  }
  if (spec.degeneratePair) {
    const int a = s.particle(g.origin[0] + 10.1 * vs, g.origin[1] + 10.2 * vs, g.origin[2] + 10.3 * vs, 3 * vs);
    const int b = s.particle(g.origin[0] + 9.9 * vs, g.origin[1] + 9.8 * vs, g.origin[2] + 10.4 * vs, 2.5 * vs);
    s.bond(a, b, 2 * vs);
  }
  const int np = int(s.rad.size());
  while (int(s.brad.size()) < m) {
    const int a = int(U(rng) * np) % np, b = int(U(rng) * np) % np;
    if (a == b) continue;
    double d2 = 0;
    for (int ax = 0; ax < 3; ++ax) d2 += std::pow(s.pos[3 * a + ax] - s.pos[3 * b + ax], 2);
    if (std::sqrt(d2) > spec.maxBondLength * vs) continue;
    s.bond(a, b, (spec.bondRadiusMin + spec.bondRadiusSpan * U(rng)) * vs);
  }
  return s;
}

}  // namespace pbpm::test
