#pragma once
// The simulation state as structure-of-arrays: one contiguous array per field (xyz interleaved
// within a vector field, as HOOMD's per-field arrays), indexed by particle or bond. This is what a
// backend reads and writes and what checkpoints and snapshots store; a CUDA backend keeps device
// mirrors of the same fields. Particle and bond indices are stable for the whole run (removed
// particles and broken bonds stay in place with their flags), so outputs stay comparable.
// Contact history is keyed by pair: ContactHistory holds every pair of the current neighbour list,
// sorted by (i, j), with its tangential displacement (zero for pairs not in contact); when the list
// is rebuilt the history of each surviving pair is carried over by key.
#include <cstdint>
#include <string>
#include <vector>

#include "solver/models/bond.h"
#include "solver/models/breakage.h"
#include "solver/models/wall.h"
#include "solver/scene.h"

namespace pbpm {

enum ParticleFlag : std::uint8_t {
  kParticleActive = 1,      // integrated and interacting (cleared when it leaves the domain)
  kParticlePrescribed = 2,  // kinematic: velocity and angular velocity are not integrated
};

template <class T>
struct ParticleArrays {
  std::vector<Vec3<T>> position, velocity, angularVelocity;  // m, m/s, rad/s
  std::vector<Vec3<T>> force, torque;                        // N, N m: of the last force evaluation
  std::vector<T> radius, mass, inertia;                      // m, kg, kg m^2 (2/5 m R^2)
  std::vector<std::uint16_t> material;
  std::vector<std::uint8_t> flags;                           // ParticleFlag bits

  std::size_t size() const { return position.size(); }
  bool active(std::size_t p) const { return flags[p] & kParticleActive; }
  bool free(std::size_t p) const { return (flags[p] & (kParticleActive | kParticlePrescribed)) == kParticleActive; }
};

struct ParticlePair {
  std::uint32_t i, j;
  friend bool operator<(const ParticlePair& a, const ParticlePair& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; }
  friend bool operator==(const ParticlePair& a, const ParticlePair& b) { return a.i == b.i && a.j == b.j; }
};

template <class T>
struct BondArrays {
  std::vector<ParticlePair> pair;
  std::vector<T> radius, restLength;                          // R_b and l_b, m (mutable during a run)
  std::vector<std::uint16_t> material;
  std::vector<Vec3<T>> shearForce, bendingMoment;             // BondHistory fields
  std::vector<T> torsionMoment;
  std::vector<std::uint8_t> status;                           // BondBreak bits, kBondIntact = acting

  std::size_t size() const { return pair.size(); }
  BondHistory<T> history(std::size_t b) const { return {shearForce[b], bendingMoment[b], torsionMoment[b]}; }
  void setHistory(std::size_t b, const BondHistory<T>& h) {
    shearForce[b] = h.shearForce;
    bendingMoment[b] = h.bendingMoment;
    torsionMoment[b] = h.torsionMoment;
  }
};

template <class T>
struct WallArrays {
  std::vector<WallPlane<T>> plane;
  std::vector<std::uint16_t> material;
  std::vector<std::string> name;
  std::size_t size() const { return plane.size(); }
};

template <class T>
struct ContactHistory {
  std::vector<ParticlePair> pair;   // i < j, sorted
  std::vector<Vec3<T>> shear;       // Mindlin tangential displacement xi, m
  std::size_t size() const { return pair.size(); }
};

template <class T>
struct State {
  ParticleArrays<T> particles;
  BondArrays<T> bonds;
  WallArrays<T> walls;
  ContactHistory<T> contacts;
  std::vector<Vec3<T>> wallShear;  // tangential history of particle p on wall w at [p * walls + w]
  double time = 0.0;               // s (double whatever T is: it accumulates over 1e6+ steps)
  std::uint64_t step = 0;
};

// l_b0 of a bond: the scene's rest length, or the centre distance at creation in the solver's
// precision and with the bond law's own expression, so that a bond created force-free is exactly
// force-free in float too. (Mixed precision rounds it to float: the stretch of a bond created
// force-free is then at most half a float ulp of its length.)
template <class T>
T initialRestLength(const Scene& scene, const BondSpec& q) {
  if (q.restLength > 0) return T(q.restLength);
  const Vec3<T> xi = vec3Cast<T>(scene.particles[q.i].position), xj = vec3Cast<T>(scene.particles[q.j].position);
  return norm(xj - xi);
}

// The initial state of a validated scene: masses and inertias from the materials, bonds force-free
// (rest length = centre distance unless given), all histories zero.
template <class T>
State<T> makeState(const Scene& scene);

}  // namespace pbpm
