#pragma once
// Per particle, the sum of the magnitudes of its particle-particle contact forces in the current
// state (N): the run's own Hertz-Mindlin law (models/hertz_mindlin.h) evaluated at dt = 0 on every
// listed pair in contact that no intact bond joins, with the pair's tangential history and the
// current velocities (so the damping part is included). Walls are not counted, nor the overlap of
// bonded neighbours (the structure's own, held by the bond): what is counted is the contact of
// particles that the loading or a broken bond brought together. Host-side: the compression test's "particles
// with significant particle-particle interaction forces" (Sect. 3.4) in the history and the
// snapshots' contact_force field. Call after Simulation::syncToHost().
#include <algorithm>
#include <cstdint>
#include <vector>

#include "solver/models/hertz_mindlin.h"
#include "solver/params.h"
#include "solver/state.h"

namespace pbpm {

template <class T>
std::vector<double> particleContactForces(const State<T>& s, const ModelTables<T>& tables) {
  const ParticleArrays<T>& p = s.particles;
  const std::size_t n = p.size();
  std::vector<double> f(n, 0.0);
  // The intact bonds' partners of each particle, by the lower index (CSR, in bond order): the
  // contact pairs (i < j) look theirs up in a segment of a few entries (a hash set of the 1.3 M
  // bonds cost ~0.2 s per history row of the paper-sized pellet; bench/NOTES.md, session 13).
  std::vector<std::uint32_t> start(n + 1, 0), partner;
  for (std::size_t b = 0; b < s.bonds.size(); ++b)
    if (s.bonds.status[b] == kBondIntact) ++start[std::min(s.bonds.pair[b].i, s.bonds.pair[b].j) + 1];
  for (std::size_t k = 0; k < n; ++k) start[k + 1] += start[k];
  partner.resize(start[n]);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t b = 0; b < s.bonds.size(); ++b) {
      if (s.bonds.status[b] != kBondIntact) continue;
      const auto [i, j] = s.bonds.pair[b];
      partner[fill[std::min(i, j)]++] = std::max(i, j);
    }
  }
  const auto bonded = [&](std::uint32_t i, std::uint32_t j) {
    const std::uint32_t lo = std::min(i, j), hi = std::max(i, j);
    return std::find(partner.begin() + start[lo], partner.begin() + start[lo + 1], hi) != partner.begin() + start[lo + 1];
  };
  for (std::size_t k = 0; k < s.contacts.size(); ++k) {
    const auto [i, j] = s.contacts.pair[k];
    if (!p.active(i) || !p.active(j) || bonded(i, j)) continue;
    Vec3<T> shear = s.contacts.shear[k];  // a copy: nothing in the state changes
    const Sphere<T> a{p.position[i], p.velocity[i], p.angularVelocity[i], p.radius[i], p.mass[i], p.inertia[i]};
    const Sphere<T> b{p.position[j], p.velocity[j], p.angularVelocity[j], p.radius[j], p.mass[j], p.inertia[j]};
    const PairLoad<T> l = sphereContact(tables.pair(p.material[i], p.material[j]), a, b, T(0), shear);
    const double m = double(norm(l.forceJ));
    f[i] += m;
    f[j] += m;
  }
  return f;
}

}  // namespace pbpm
