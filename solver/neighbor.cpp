#include "solver/neighbor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "solver/cell_grid_rule.h"

namespace pbpm {

namespace {
constexpr std::size_t kGrain = 512;

template <class F>
void parallelOver(std::size_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t p = r.begin(); p != r.end(); ++p) f(p);
  });
}

// Exclusive prefix sum of counts into start (size n + 1).
void exclusiveScan(const std::vector<std::uint32_t>& counts, std::vector<std::uint32_t>& start) {
  start.resize(counts.size() + 1);
  std::uint64_t sum = 0;
  for (std::size_t p = 0; p < counts.size(); ++p) {
    start[p] = static_cast<std::uint32_t>(sum);
    sum += counts[p];
  }
  if (sum > std::numeric_limits<std::uint32_t>::max()) throw std::length_error("neighbour list: more than 2^32 pairs");
  start[counts.size()] = static_cast<std::uint32_t>(sum);
}
}  // namespace

template <class T>
template <class F>
void NeighbourList<T>::forEachCandidate(std::size_t p, const Vec3<T>* x, F&& f) const {
  std::int64_t c[3];
  cellCoords(x[p], lo_, cellSize_, cell_, dims_, hashed_, c);
  const std::int64_t cx = c[0], cy = c[1], cz = c[2];
  const T rp = radius_[p];
  std::uint64_t seen[27];
  int nSeen = 0;
  for (std::int64_t iz = std::max<std::int64_t>(cz - 1, 0); iz <= std::min(cz + 1, dims_[2] - 1); ++iz)
    for (std::int64_t iy = std::max<std::int64_t>(cy - 1, 0); iy <= std::min(cy + 1, dims_[1] - 1); ++iy)
      for (std::int64_t ix = std::max<std::int64_t>(cx - 1, 0); ix <= std::min(cx + 1, dims_[0] - 1); ++ix) {
        const std::uint64_t cell = cellBucket(ix, iy, iz, dims_, buckets_, hashed_);
        if (hashed_) {  // two of the 27 cells in one bucket: scan it once
          if (std::find(seen, seen + nSeen, cell) != seen + nSeen) continue;
          seen[nSeen++] = cell;
        }
        for (std::uint32_t s = cellStart_[cell]; s < cellStart_[cell + 1]; ++s) {
          const std::uint32_t q = sorted_[s];
          if (q <= p) continue;  // each pair from its lower index only
          const T cut = rp + radius_[q] + skin_;
          if (norm2(x[q] - x[p]) < cut * cut) f(q);
        }
      }
}

template <class T>
void NeighbourList<T>::build(std::size_t n, const Vec3<T>* x, const T* radius, const std::uint8_t* flags, T skin) {
  skin_ = skin;
  radius_ = radius;
  flags_ = flags;
  ++builds_;
  xBuild_.assign(x, x + n);
  rBuild_.assign(radius, radius + n);

  // Grid over the bounding box of the active particles.
  Vec3<T> lo{std::numeric_limits<T>::max(), std::numeric_limits<T>::max(), std::numeric_limits<T>::max()};
  Vec3<T> hi{-lo.x, -lo.y, -lo.z};
  T rMax = T(0);
  std::size_t active = 0;
  for (std::size_t p = 0; p < n; ++p) {
    if (!(flags[p] & kParticleActive)) continue;
    ++active;
    lo = {std::min(lo.x, x[p].x), std::min(lo.y, x[p].y), std::min(lo.z, x[p].z)};
    hi = {std::max(hi.x, x[p].x), std::max(hi.y, x[p].y), std::max(hi.z, x[p].z)};
    rMax = std::max(rMax, radius[p]);
  }
  if (active == 0) lo = hi = {T(0), T(0), T(0)};
  const double ext[3] = {double(hi.x) - lo.x, double(hi.y) - lo.y, double(hi.z) - lo.z};
  const CellGridShape shape = cellGridShape(ext, double(rMax), double(skin), active);
  lo_ = lo;
  for (int a = 0; a < 3; ++a) dims_[a] = shape.dims[a];
  hashed_ = shape.hashed;
  buckets_ = shape.buckets;
  cell_ = shape.cell;
  cellSize_ = static_cast<T>(shape.cell);
  const std::size_t cells = static_cast<std::size_t>(buckets_);

  // Cell buckets and a stable counting sort by bucket (particles of a bucket in increasing index order).
  cellOf_.resize(n);
  cellStart_.assign(cells + 1, 0);
  parallelOver(n, [&](std::size_t p) {
    if (!(flags[p] & kParticleActive)) return;
    std::int64_t c[3];
    cellCoords(x[p], lo_, cellSize_, cell_, dims_, hashed_, c);
    cellOf_[p] = static_cast<std::uint32_t>(cellBucket(c[0], c[1], c[2], dims_, buckets_, hashed_));
  });
  for (std::size_t p = 0; p < n; ++p)
    if (flags[p] & kParticleActive) ++cellStart_[cellOf_[p] + 1];
  for (std::size_t c = 0; c < cells; ++c) cellStart_[c + 1] += cellStart_[c];
  sorted_.resize(active);
  {
    std::vector<std::uint32_t>& fill = ownCount_;  // reused as the per-cell cursor
    fill.assign(cellStart_.begin(), cellStart_.end() - 1);
    for (std::size_t p = 0; p < n; ++p)
      if (flags[p] & kParticleActive) sorted_[fill[cellOf_[p]]++] = static_cast<std::uint32_t>(p);
  }

  // Each particle's own pairs (q > p), found once into its block's buffer (fixed blocks of kGrain
  // particles) and sorted by q, then copied to their place: the same list as counting first and
  // searching again, with each pair's distance tested once (the search was ~26 % of a granular
  // step; bench/NOTES.md, session 13). Only the own side is searched; the incoming side is the
  // transpose of the owned pairs, filled in pair order, which is the order of the partner index.
  const std::size_t blocks = (n + kGrain - 1) / kGrain;
  blockPairs_.resize(blocks);
  ownCount_.assign(n, 0);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    std::vector<ParticlePair>& out = blockPairs_[b];
    out.clear();
    for (std::size_t p = b * kGrain; p < std::min(n, (b + 1) * kGrain); ++p) {
      if (!(flags[p] & kParticleActive)) continue;
      const std::size_t first = out.size();
      forEachCandidate(p, x, [&](std::uint32_t q) { out.push_back({static_cast<std::uint32_t>(p), q}); });
      std::sort(out.begin() + first, out.end());
      ownCount_[p] = static_cast<std::uint32_t>(out.size() - first);
    }
  });
  exclusiveScan(ownCount_, ownedStart_);
  pairs_.resize(ownedStart_[n]);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    std::copy(blockPairs_[b].begin(), blockPairs_[b].end(), pairs_.begin() + ownedStart_[b * kGrain]);
  });
  inCount_.assign(n, 0);
  for (const ParticlePair& pr : pairs_) ++inCount_[pr.j];
  exclusiveScan(inCount_, incomingStart_);
  incoming_.resize(incomingStart_[n]);
  {
    std::vector<std::uint32_t>& fill = inCount_;  // reused as the per-particle cursor
    fill.assign(incomingStart_.begin(), incomingStart_.end() - 1);
    for (std::size_t e = 0; e < pairs_.size(); ++e) incoming_[fill[pairs_[e].j]++] = static_cast<std::uint32_t>(e);
  }
}

template <class T>
std::uint32_t NeighbourList<T>::maxCellOccupancy() const {
  std::uint32_t m = 0;
  for (std::size_t c = 0; c + 1 < cellStart_.size(); ++c) m = std::max(m, cellStart_[c + 1] - cellStart_[c]);
  return m;
}

template <class T>
std::vector<ParticlePair> bruteForcePairs(std::size_t n, const Vec3<T>* x, const T* radius, const std::uint8_t* flags,
                                          T skin) {
  std::vector<ParticlePair> out;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(flags[i] & kParticleActive)) continue;
    for (std::size_t j = i + 1; j < n; ++j) {
      if (!(flags[j] & kParticleActive)) continue;
      const T cut = radius[i] + radius[j] + skin;
      if (norm2(x[j] - x[i]) < cut * cut) out.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
    }
  }
  return out;
}

template class NeighbourList<double>;
template class NeighbourList<float>;
template std::vector<ParticlePair> bruteForcePairs<double>(std::size_t, const Vec3<double>*, const double*,
                                                           const std::uint8_t*, double);
template std::vector<ParticlePair> bruteForcePairs<float>(std::size_t, const Vec3<float>*, const float*,
                                                          const std::uint8_t*, float);

}  // namespace pbpm
