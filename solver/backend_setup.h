#pragma once
// Host-side set-up shared by the CPU and CUDA backends (C++17: the CUDA backend's host code
// includes it): the Verlet skin, the walls' initial points and velocities, and the particle -> bond
// incidence (CSR) whose order is the gather order of both backends, so they sum the same loads in
// the same order.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "solver/scene.h"
#include "solver/state.h"
#include "solver/vec3.h"

namespace pbpm {

// Particle k's bond entries are entry[start[k]] .. entry[start[k + 1] - 1], in bond order; an entry
// is 2 b + (1 if k is bond b's j).
struct BondIncidence {
  std::vector<std::uint32_t> start, entry;
};

inline BondIncidence bondIncidence(const std::vector<ParticlePair>& pairs, std::size_t particles) {
  BondIncidence c;
  c.start.assign(particles + 1, 0);
  for (const ParticlePair& q : pairs) {
    ++c.start[q.i + 1];
    ++c.start[q.j + 1];
  }
  for (std::size_t k = 0; k < particles; ++k) c.start[k + 1] += c.start[k];
  c.entry.resize(c.start[particles]);
  std::vector<std::uint32_t> fill(c.start.begin(), c.start.end() - 1);
  for (std::size_t b = 0; b < pairs.size(); ++b) {
    c.entry[fill[pairs[b].i]++] = static_cast<std::uint32_t>(2 * b);
    c.entry[fill[pairs[b].j]++] = static_cast<std::uint32_t>(2 * b + 1);
  }
  return c;
}

// The host-side settings both backends take from the scene and the initial state.
template <class T>
struct HostSetup {
  double dt;                                 // s
  Vec3<T> gravity;                           // m/s^2
  Box domain;
  bool contacts;                             // particle-particle contact detection
  T skin;                                    // Verlet skin, m (verletSkin)
  std::vector<Vec3d> wallPoint0, wallVelocity;
  BondIncidence bonds;                       // the gather order
};

// The Verlet skin: the scene's, or 0.1 of the mean particle radius when it gives none.
template <class T>
T verletSkin(const State<T>& s, const Scene& scene) {
  if (scene.contacts.skin > 0) return T(scene.contacts.skin);
  const std::size_t n = s.particles.size();
  double meanRadius = 0;
  for (std::size_t k = 0; k < n; ++k) meanRadius += s.particles.radius[k];
  meanRadius = n ? meanRadius / double(n) : 0.0;
  return T(0.1 * meanRadius);
}

template <class T>
HostSetup<T> hostSetup(const State<T>& s, const Scene& scene) {
  HostSetup<T> h{scene.timestep.dt, vec3Cast<T>(scene.gravity), scene.domain, scene.contacts.enabled,
                 verletSkin(s, scene), {}, {}, bondIncidence(s.bonds.pair, s.particles.size())};
  for (const WallSpec& w : scene.walls) {
    h.wallPoint0.push_back(w.point);
    h.wallVelocity.push_back(w.velocity);
  }
  return h;
}

// Walls move with constant velocity: each plane's point at the state's time.
template <class T>
void moveWalls(State<T>& s, const HostSetup<T>& h) {
  for (std::size_t w = 0; w < h.wallPoint0.size(); ++w)
    s.walls.plane[w].point = vec3Cast<T>(h.wallPoint0[w] + h.wallVelocity[w] * s.time);
}

}  // namespace pbpm
