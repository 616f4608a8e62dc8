#pragma once
// Verlet neighbour list over a uniform cell grid, built the way the CUDA backend will build it on
// the device: every particle gets the linear index of its cell, particles are sorted by that key
// (a counting sort here, a radix sort on the GPU), and each particle scans the 27 cells around its
// own. Output is CSR: the pair list (i < j, sorted by (i, j)) grouped by i, plus for each particle
// the indices of the pairs where it is j. With both, a per-pair force array is gathered per
// particle in a fixed order: no atomics and results that do not depend on the thread count.
//
// A pair is listed when |x_i - x_j| < R_i + R_j + skin. The list stays valid while
// 2 (max displacement since the build + max radius growth) <= skin (see stale()).
// The cell edge is 2 R_max + skin; when the bounding box would need more than ~2 cells per particle
// (particles that flew off), the cells are hashed into 2 N + 8 buckets (solver/cell_grid_rule.h), so
// a particle far from the rest costs neither memory nor candidates.
// Known limit: a very wide radius distribution puts many small particles in the cells of the
// largest one (the work per particle grows with the number of particles per cell).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "solver/state.h"
#include "solver/vec3.h"

namespace pbpm {

template <class T>
class NeighbourList {
public:
  // Rebuilds from the particles with kParticleActive set.
  void build(std::size_t n, const Vec3<T>* x, const T* radius, const std::uint8_t* flags, T skin);

  // True when a pair that was outside the list may now overlap.
  bool stale(T maxDisplacement, T maxRadiusGrowth) const { return T(2) * (maxDisplacement + maxRadiusGrowth) > skin_; }

  std::size_t pairCount() const { return pairs_.size(); }
  const std::vector<ParticlePair>& pairs() const { return pairs_; }
  // Pairs with i == p: [ownedStart[p], ownedStart[p+1]).
  const std::vector<std::uint32_t>& ownedStart() const { return ownedStart_; }
  // Pair indices with j == p: incoming[incomingStart[p] .. incomingStart[p+1]).
  const std::vector<std::uint32_t>& incomingStart() const { return incomingStart_; }
  const std::vector<std::uint32_t>& incoming() const { return incoming_; }
  // Positions and radii at the last build (for the displacement check).
  const std::vector<Vec3<T>>& buildPositions() const { return xBuild_; }
  const std::vector<T>& buildRadii() const { return rBuild_; }
  T skin() const { return skin_; }
  std::uint64_t builds() const { return builds_; }
  std::size_t cellCount() const { return cellStart_.empty() ? 0 : cellStart_.size() - 1; }  // buckets
  bool hashed() const { return hashed_; }
  std::uint32_t maxCellOccupancy() const;  // most particles in one bucket (diagnostics, tests)

private:
  // f(q) for every active q > p within the cut-off of p (the 27 cells around it).
  template <class F>
  void forEachCandidate(std::size_t p, const Vec3<T>* x, F&& f) const;

  T skin_ = T(0);
  std::uint64_t builds_ = 0;
  Vec3<T> lo_{};
  T cellSize_ = T(1);
  double cell_ = 1;
  std::int64_t dims_[3] = {1, 1, 1};
  std::uint64_t buckets_ = 1;
  bool hashed_ = false;
  std::vector<std::uint32_t> cellOf_, cellStart_, sorted_;
  std::vector<std::uint32_t> ownCount_, inCount_;
  std::vector<ParticlePair> pairs_;
  std::vector<std::vector<ParticlePair>> blockPairs_;  // per block of particles, while building
  std::vector<std::uint32_t> ownedStart_, incomingStart_, incoming_;
  std::vector<Vec3<T>> xBuild_;
  std::vector<T> rBuild_;
  const T* radius_ = nullptr;
  const std::uint8_t* flags_ = nullptr;
};

// Every pair of active particles with |x_i - x_j| < R_i + R_j + skin, by checking all pairs
// (the reference for tests).
template <class T>
std::vector<ParticlePair> bruteForcePairs(std::size_t n, const Vec3<T>* x, const T* radius, const std::uint8_t* flags,
                                          T skin);

}  // namespace pbpm
