// Device build of the Verlet neighbour list (see neighbor.cuh and solver/neighbor.cpp).
#include "solver/cuda/neighbor.cuh"

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "solver/cell_grid_rule.h"
#include "solver/cuda/check.cuh"

namespace pbpm::cuda {

namespace {

constexpr unsigned kBoxBlocks = 128;
constexpr int kBoxFields = 8;  // lo xyz, -hi xyz, -rMax, active count (all reduced by min)

// Per block: min of x, y, z, -x, -y, -z, -R and of -(count) over the active particles, in double
// (exact conversions of T, so the host finishes with the CPU's T-valued min/max exactly).
template <class T>
__global__ void boxKernel(ParticleView<T> p, double* partial) {
  __shared__ double sh[kBoxFields][kThreads];
  const double big = 1.7976931348623157e308;
  double v[kBoxFields] = {big, big, big, big, big, big, 0.0, 0.0};
  for (std::uint32_t k = blockIdx.x * kThreads + threadIdx.x; k < p.n; k += kThreads * gridDim.x) {
    if (!(p.flags[k] & kParticleActive)) continue;
    const Vec3<T> x = p.x[k];
    v[0] = fmin(v[0], double(x.x));
    v[1] = fmin(v[1], double(x.y));
    v[2] = fmin(v[2], double(x.z));
    v[3] = fmin(v[3], -double(x.x));
    v[4] = fmin(v[4], -double(x.y));
    v[5] = fmin(v[5], -double(x.z));
    v[6] = fmin(v[6], -double(p.radius[k]));
    v[7] -= 1.0;
  }
  for (int f = 0; f < kBoxFields; ++f) sh[f][threadIdx.x] = v[f];
  __syncthreads();
  for (unsigned s = kThreads / 2; s > 0; s >>= 1) {
    if (threadIdx.x < s) {
      for (int f = 0; f < 7; ++f) sh[f][threadIdx.x] = fmin(sh[f][threadIdx.x], sh[f][threadIdx.x + s]);
      sh[7][threadIdx.x] += sh[7][threadIdx.x + s];
    }
    __syncthreads();
  }
  if (threadIdx.x == 0)
    for (int f = 0; f < kBoxFields; ++f) partial[blockIdx.x * kBoxFields + f] = sh[f][0];
}

// The host's CellGridShape for the kernels (cells: the number of buckets).
struct Grid {
  std::int64_t dims[3];
  std::uint32_t cells;
  bool hashed;
  double cell;
};

template <class T>
__global__ void keyKernel(ParticleView<T> p, Vec3<T> lo, T cellSize, Grid g, std::uint32_t* key, std::uint32_t* index,
                          Vec3<T>* xBuild, T* rBuild) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= p.n) return;
  xBuild[k] = p.x[k];
  rBuild[k] = p.radius[k];
  index[k] = k;
  if (!(p.flags[k] & kParticleActive)) {
    key[k] = g.cells;  // sorts behind every cell: never a candidate
    return;
  }
  std::int64_t c[3];
  cellCoords(p.x[k], lo, cellSize, g.cell, g.dims, g.hashed, c);
  key[k] = static_cast<std::uint32_t>(cellBucket(c[0], c[1], c[2], g.dims, g.cells, g.hashed));
}

__global__ void cellStartKernel(const std::uint32_t* keySorted, std::uint32_t n, std::uint32_t cells,
                                std::uint32_t* cellStart) {
  const std::uint32_t c = blockIdx.x * blockDim.x + threadIdx.x;
  if (c > cells) return;
  std::uint32_t lo = 0, hi = n;
  while (lo < hi) {
    const std::uint32_t mid = lo + (hi - lo) / 2;
    if (keySorted[mid] < c) lo = mid + 1;
    else hi = mid;
  }
  cellStart[c] = lo;
}

template <class T>
struct Cells {
  const std::uint32_t *key, *start, *sorted;
  Grid g;
  Vec3<T> lo;
  T cellSize;
};

// NeighbourList::forEachCandidate, line by line.
template <class T, class F>
__device__ inline void forEachCandidate(std::uint32_t p, const ParticleView<T>& pv, const Cells<T>& c, T skin, F&& f) {
  const std::int64_t* dims = c.g.dims;
  const Vec3<T> xp = pv.x[p];
  std::int64_t cc[3];
  cellCoords(xp, c.lo, c.cellSize, c.g.cell, dims, c.g.hashed, cc);
  const std::int64_t cx = cc[0], cy = cc[1], cz = cc[2];
  const T rp = pv.radius[p];
  std::uint64_t seen[27];
  int nSeen = 0;
  for (std::int64_t iz = cz > 0 ? cz - 1 : 0; iz <= (cz + 1 < dims[2] - 1 ? cz + 1 : dims[2] - 1); ++iz)
    for (std::int64_t iy = cy > 0 ? cy - 1 : 0; iy <= (cy + 1 < dims[1] - 1 ? cy + 1 : dims[1] - 1); ++iy)
      for (std::int64_t ix = cx > 0 ? cx - 1 : 0; ix <= (cx + 1 < dims[0] - 1 ? cx + 1 : dims[0] - 1); ++ix) {
        const std::uint64_t cell = cellBucket(ix, iy, iz, dims, c.g.cells, c.g.hashed);
        if (c.g.hashed) {  // two of the 27 cells in one bucket: scan it once
          bool again = false;
          for (int k = 0; k < nSeen; ++k) again = again || seen[k] == cell;
          if (again) continue;
          seen[nSeen++] = cell;
        }
        for (std::uint32_t s = c.start[cell]; s < c.start[cell + 1]; ++s) {
          const std::uint32_t q = c.sorted[s];
          if (q == p) continue;
          const T cut = rp + pv.radius[q] + skin;
          if (norm2(pv.x[q] - xp) < cut * cut) f(q);
        }
      }
}

template <class T>
__global__ void countKernel(ParticleView<T> pv, Cells<T> c, T skin, std::uint32_t* ownCount, std::uint32_t* inCount) {
  const std::uint32_t p = blockIdx.x * blockDim.x + threadIdx.x;
  if (p > pv.n) return;
  std::uint32_t own = 0, in = 0;
  if (p < pv.n && (pv.flags[p] & kParticleActive))
    forEachCandidate(p, pv, c, skin, [&](std::uint32_t q) { (q > p ? own : in) += 1; });
  ownCount[p] = own;  // entry n stays 0: the exclusive scan of n + 1 entries ends with the total
  inCount[p] = in;
}

template <class T>
__global__ void fillKernel(ParticleView<T> pv, Cells<T> c, T skin, const std::uint32_t* ownedStart,
                           const std::uint32_t* incomingStart, ParticlePair* pairs, std::uint32_t* incoming) {
  const std::uint32_t p = blockIdx.x * blockDim.x + threadIdx.x;
  if (p >= pv.n || !(pv.flags[p] & kParticleActive)) return;
  const std::uint32_t o0 = ownedStart[p], in0 = incomingStart[p];
  std::uint32_t o = o0, in = in0;
  forEachCandidate(p, pv, c, skin, [&](std::uint32_t q) {
    if (q > p) pairs[o++] = {p, q};
    else incoming[in++] = q;
  });
  // Insertion sort of the (short) segments: pairs by j (i == p throughout), incoming by index.
  for (std::uint32_t a = o0 + 1; a < o; ++a) {
    const ParticlePair v = pairs[a];
    std::uint32_t b = a;
    for (; b > o0 && pairs[b - 1].j > v.j; --b) pairs[b] = pairs[b - 1];
    pairs[b] = v;
  }
  for (std::uint32_t a = in0 + 1; a < in; ++a) {
    const std::uint32_t v = incoming[a];
    std::uint32_t b = a;
    for (; b > in0 && incoming[b - 1] > v; --b) incoming[b] = incoming[b - 1];
    incoming[b] = v;
  }
}

// incoming[e] holds q (the pair's i); replace it by the index of pair (q, p) in q's own segment.
__global__ void incomingIndexKernel(std::uint32_t n, const ParticlePair* pairs, const std::uint32_t* ownedStart,
                                    const std::uint32_t* incomingStart, std::uint32_t* incoming) {
  const std::uint32_t p = blockIdx.x * blockDim.x + threadIdx.x;
  if (p >= n) return;
  for (std::uint32_t e = incomingStart[p]; e < incomingStart[p + 1]; ++e) {
    const std::uint32_t q = incoming[e];
    std::uint32_t lo = ownedStart[q], hi = ownedStart[q + 1];
    while (lo < hi) {
      const std::uint32_t mid = lo + (hi - lo) / 2;
      if (pairs[mid].j < p) lo = mid + 1;
      else hi = mid;
    }
    incoming[e] = lo;
  }
}

}  // namespace

template <class T>
void DeviceNeighbourList<T>::build(const ParticleView<T>& p, T skin, cudaStream_t s) {
  skin_ = skin;
  ++builds_;
  const std::uint32_t n = p.n;
  xBuild.resize(n);
  rBuild.resize(n);

  // Bounding box of the active particles and the largest radius (NeighbourList::build).
  boxPartial_.resize(kBoxBlocks * kBoxFields);
  std::size_t active = 0;
  Vec3<T> lo{std::numeric_limits<T>::max(), std::numeric_limits<T>::max(), std::numeric_limits<T>::max()};
  Vec3<T> hi{-lo.x, -lo.y, -lo.z};
  T rMax = T(0);
  if (n) {
    boxKernel<T><<<kBoxBlocks, kThreads, 0, s>>>(p, boxPartial_.data());
    PBPM_CUDA_LAUNCHED();
    boxPartial_.download(boxHost_, s);
    double v[kBoxFields];
    for (int f = 0; f < kBoxFields; ++f) v[f] = boxHost_[f];
    for (unsigned b = 1; b < kBoxBlocks; ++b)
      for (int f = 0; f < kBoxFields; ++f)
        v[f] = f < 7 ? std::min(v[f], boxHost_[b * kBoxFields + f]) : v[f] + boxHost_[b * kBoxFields + f];
    active = static_cast<std::size_t>(-v[7]);
    if (active) {
      lo = {T(v[0]), T(v[1]), T(v[2])};
      hi = {T(-v[3]), T(-v[4]), T(-v[5])};
      rMax = std::max(T(0), T(-v[6]));
    }
  }
  if (active == 0) lo = hi = {T(0), T(0), T(0)};
  const double ext[3] = {double(hi.x) - lo.x, double(hi.y) - lo.y, double(hi.z) - lo.z};
  const CellGridShape shape = cellGridShape(ext, double(rMax), double(skin), active);  // the CPU's rule
  const double cell = shape.cell;
  Grid g{};
  for (int a = 0; a < 3; ++a) g.dims[a] = shape.dims[a];
  g.cells = static_cast<std::uint32_t>(shape.buckets);
  g.hashed = shape.hashed;
  g.cell = cell;
  cells_ = g.cells;
  const T cellSize = static_cast<T>(cell);

  key_.resize(n);
  keySorted_.resize(n);
  index_.resize(n);
  sorted_.resize(n);
  cellStart_.resize(std::size_t(g.cells) + 1);
  ownCount_.resize(std::size_t(n) + 1);
  inCount_.resize(std::size_t(n) + 1);
  ownedStart.resize(std::size_t(n) + 1);
  incomingStart.resize(std::size_t(n) + 1);
  if (n == 0) {
    PBPM_CUDA_CHECK(cudaMemsetAsync(ownedStart.data(), 0, sizeof(std::uint32_t), s));
    PBPM_CUDA_CHECK(cudaMemsetAsync(incomingStart.data(), 0, sizeof(std::uint32_t), s));
    pairs.resize(0);
    incoming.resize(0);
    return;
  }
  keyKernel<T><<<blocksFor(n, kThreads), kThreads, 0, s>>>(p, lo, cellSize, g, key_.data(), index_.data(),
                                                           xBuild.data(), rBuild.data());
  PBPM_CUDA_LAUNCHED();
  int endBit = 1;
  while (endBit < 32 && (std::uint64_t(1) << endBit) <= g.cells) ++endBit;

  // CUB temp storage: the largest of the three calls.
  std::size_t sortBytes = 0, scanBytes = 0;
  PBPM_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, sortBytes, key_.data(), keySorted_.data(), index_.data(),
                                                  sorted_.data(), n, 0, endBit, s));
  PBPM_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(nullptr, scanBytes, ownCount_.data(), ownedStart.data(), n + 1, s));
  temp_.resize(std::max(sortBytes, scanBytes));
  std::size_t bytes = temp_.size();
  PBPM_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(temp_.data(), bytes, key_.data(), keySorted_.data(), index_.data(),
                                                  sorted_.data(), n, 0, endBit, s));
  cellStartKernel<<<blocksFor(std::size_t(g.cells) + 1, kThreads), kThreads, 0, s>>>(keySorted_.data(), n, g.cells,
                                                                                     cellStart_.data());
  PBPM_CUDA_LAUNCHED();

  const Cells<T> c{key_.data(), cellStart_.data(), sorted_.data(), g, lo, cellSize};
  countKernel<T><<<blocksFor(std::size_t(n) + 1, kThreads), kThreads, 0, s>>>(p, c, skin, ownCount_.data(),
                                                                               inCount_.data());
  PBPM_CUDA_LAUNCHED();
  bytes = temp_.size();
  PBPM_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(temp_.data(), bytes, ownCount_.data(), ownedStart.data(), n + 1, s));
  bytes = temp_.size();
  PBPM_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(temp_.data(), bytes, inCount_.data(), incomingStart.data(), n + 1, s));
  std::uint32_t totals[2];
  PBPM_CUDA_CHECK(cudaMemcpyAsync(&totals[0], ownedStart.data() + n, sizeof(std::uint32_t), cudaMemcpyDeviceToHost, s));
  PBPM_CUDA_CHECK(cudaMemcpyAsync(&totals[1], incomingStart.data() + n, sizeof(std::uint32_t), cudaMemcpyDeviceToHost, s));
  PBPM_CUDA_CHECK(cudaStreamSynchronize(s));
  if (totals[0] != totals[1]) throw std::logic_error("device neighbour list: owned and incoming pair counts differ");
  pairs.resize(totals[0], 1.25);
  incoming.resize(totals[1], 1.25);
  fillKernel<T><<<blocksFor(n, kThreads), kThreads, 0, s>>>(p, c, skin, ownedStart.data(), incomingStart.data(),
                                                            pairs.data(), incoming.data());
  PBPM_CUDA_LAUNCHED();
  incomingIndexKernel<<<blocksFor(n, kThreads), kThreads, 0, s>>>(n, pairs.data(), ownedStart.data(),
                                                                 incomingStart.data(), incoming.data());
  PBPM_CUDA_LAUNCHED();
}

template class DeviceNeighbourList<double>;
template class DeviceNeighbourList<float>;

}  // namespace pbpm::cuda
