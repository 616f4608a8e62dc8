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
#include <unordered_set>
#include <vector>

#include "solver/models/hertz_mindlin.h"
#include "solver/params.h"
#include "solver/state.h"

namespace pbpm {

template <class T>
std::vector<double> particleContactForces(const State<T>& s, const ModelTables<T>& tables) {
  const ParticleArrays<T>& p = s.particles;
  std::vector<double> f(p.size(), 0.0);
  const auto key = [](std::uint32_t i, std::uint32_t j) { return (std::uint64_t(std::min(i, j)) << 32) | std::max(i, j); };
  std::unordered_set<std::uint64_t> bonded;
  bonded.reserve(s.bonds.size());
  for (std::size_t b = 0; b < s.bonds.size(); ++b)
    if (s.bonds.status[b] == kBondIntact) bonded.insert(key(s.bonds.pair[b].i, s.bonds.pair[b].j));
  for (std::size_t k = 0; k < s.contacts.size(); ++k) {
    const auto [i, j] = s.contacts.pair[k];
    if (!p.active(i) || !p.active(j) || bonded.count(key(i, j))) continue;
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
