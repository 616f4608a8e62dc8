// Integration and per-particle passes, mirroring CpuBackend::step (first half kick + drift) and
// CpuBackend::gather (sum of bond and pair loads in CSR order, walls, second half kick), plus the
// deterministic reductions. halfKick and wallContact are the PBPM_HD functions the CPU calls.
#include "solver/cuda/check.cuh"
#include "solver/cuda/kernels.cuh"

namespace pbpm::cuda {

namespace {

template <class T>
__device__ inline Vec3<T> zero3() {
  return {T(0), T(0), T(0)};
}

__device__ inline double warpMax(double v) {
  for (int o = 16; o > 0; o >>= 1) v = fmax(v, __shfl_down_sync(0xffffffffu, v, o));
  return v;
}

// Non-negative doubles order like their bit patterns: an integer atomicMax is an exact maximum.
__device__ inline void atomicMaxNonNegative(unsigned long long* where, double v) {
  if (v > 0.0) atomicMax(where, static_cast<unsigned long long>(__double_as_longlong(v)));
}

// What the next drift of a particle measured (see StepBlock).
struct Predicted {
  double disp2 = 0.0, growth = 0.0;
  unsigned leaving = 0;
};

// The drift of particle k from its full-step v, w and the force and torque on it (CpuBackend::step's
// first half kick and x + v dt, the same operations), written to next's buffers, with what it
// measures: the one drift of the stand-alone kernel and of the gather.
template <class T>
__device__ inline Predicted nextDrift(const ParticleView<T>& p, std::uint32_t k, Vec3<T> v, Vec3<T> w, Vec3<T> force,
                                      Vec3<T> torque, Vec3<T> weight, const DampingParams<T>& damping, bool prescribed,
                                      const NextDrift<T>& next) {
  Predicted r;
  if (!prescribed) {
    v = halfKick(v, force + weight, T(1) / p.mass[k], next.half, damping, false);
    w = halfKick(w, torque, T(1) / p.inertia[k], next.half, damping, false);
  }
  const Vec3<T> x = p.x[k] + v * next.dt;
  next.x[k] = x;
  next.v[k] = v;
  next.w[k] = w;
  if (next.bounded && !(x.x >= next.lo.x && x.x <= next.hi.x && x.y >= next.lo.y && x.y <= next.hi.y &&
                        x.z >= next.lo.z && x.z <= next.hi.z)) {
    r.leaving = 1;
    next.leaving[k] = 1;
  }
  if (next.track) {
    r.disp2 = double(norm2(x - next.xBuild[k]));
    r.growth = fmax(0.0, double(p.radius[k] - next.rBuild[k]));
  }
  return r;
}

// A removed particle stays where it left, at rest: its next state is its current one.
template <class T>
__device__ inline void stayInPlace(const ParticleView<T>& p, std::uint32_t k, const NextDrift<T>& next) {
  next.x[k] = p.x[k];
  next.v[k] = p.v[k];
  next.w[k] = p.w[k];
}

// Stand-alone drift from p's buffers into next's (the first step after an upload), measured into
// next.block's leaving / maxDisp2Bits / maxGrowthBits.
template <class T>
__global__ void driftKernel(ParticleView<T> p, Vec3<T> gravity, DampingParams<T> damping, NextDrift<T> next) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  Predicted r;
  if (k < p.n) {
    if (p.flags[k] & kParticleActive)
      r = nextDrift(p, k, p.v[k], p.w[k], p.f[k], p.t[k], gravity * p.mass[k], damping,
                    (p.flags[k] & kParticlePrescribed) != 0, next);
    else
      stayInPlace(p, k, next);
  }
  if (r.leaving) atomicAdd(&next.block->leaving, 1u);
  if (!next.track) return;  // uniform over the grid: the whole warp leaves together
  const double disp2 = warpMax(r.disp2), growth = warpMax(r.growth);
  if ((threadIdx.x & 31u) == 0) {
    atomicMaxNonNegative(&next.block->maxDisp2Bits, disp2);
    atomicMaxNonNegative(&next.block->maxGrowthBits, growth);
  }
}

// The per-particle terms of the step's sums (kSumKinetic .. kSumSpin; the wall forces go to the
// caller's array) and the next drift's measurements.
struct Gathered {
  double kinetic = 0.0, rotational = 0.0, power = 0.0, motion = 0.0, spin = 0.0;
  Predicted next;
};

template <class T, class B>
__device__ inline Gathered gatherOne(ParticleView<T>& p, std::uint32_t k, const BondCsr& csr, const LoadView<B>& bondLoad,
                                     const PairView<T>& pairs, bool usePairs, const WallSet<T>& walls,
                                     Vec3<T>* wallShear, const TableView<T>& tables, Vec3<T> gravity, T dt, T half,
                                     bool kick, const NextDrift<T>& next, double* wallForce) {
  const int nw = walls.count;
  Gathered g;
  if (!(p.flags[k] & kParticleActive)) {
    stayInPlace(p, k, next);
    for (int f = 0; f < 3 * nw; ++f) wallForce[f] = 0.0;
    return g;
  }
  Vec3<T> f = zero3<T>(), t = zero3<T>();
  // The bond loads (of the bond type B, added in T), in CSR order as the CPU does (cuda::LoadView). The records sit at
  // scattered bond indices: issue kBatch of them before the first use (memory-level parallelism),
  // then add them in CSR order.
  {
    const std::uint32_t eEnd = csr.start[k + 1];
    constexpr int kBatch = 4;
    std::uint32_t e = csr.start[k];
    for (; e + kBatch <= eEnd; e += kBatch) {
      std::uint32_t entry[kBatch];
      Vec3<B> bf[kBatch], bt[kBatch];
#pragma unroll
      for (int u = 0; u < kBatch; ++u) entry[u] = csr.entry[e + u];
#pragma unroll
      for (int u = 0; u < kBatch; ++u) {
        const Vec3<B>* rec = bondRecord(bondLoad, entry[u] >> 1);
        bf[u] = rec[0];
        bt[u] = rec[1 + (entry[u] & 1u)];
      }
#pragma unroll
      for (int u = 0; u < kBatch; ++u) {
        if (entry[u] & 1u) f += vec3Cast<T>(bf[u]);
        else f -= vec3Cast<T>(bf[u]);
        t += vec3Cast<T>(bt[u]);
      }
    }
    for (; e < eEnd; ++e) {
      const std::uint32_t entry = csr.entry[e];
      const Vec3<B>* rec = bondRecord(bondLoad, entry >> 1);
      if (entry & 1u) f += vec3Cast<T>(rec[0]);
      else f -= vec3Cast<T>(rec[0]);
      t += vec3Cast<T>(rec[1 + (entry & 1u)]);
    }
  }
  if (usePairs) {
    for (std::uint32_t q = pairs.ownedStart[k]; q < pairs.ownedStart[k + 1]; ++q) {
      f -= pairs.load.force[q];
      t += pairs.load.torqueI[q];
    }
    for (std::uint32_t e = pairs.incomingStart[k]; e < pairs.incomingStart[k + 1]; ++e) {
      const std::uint32_t q = pairs.incoming[e];
      f += pairs.load.force[q];
      t += pairs.load.torqueJ[q];
    }
  }
  if (nw) {
    const Sphere<T> sphere{p.x[k], p.v[k], p.w[k], p.radius[k], p.mass[k], p.inertia[k]};
    for (int w = 0; w < nw; ++w) {
      Vec3<T> shear = wallShear[std::size_t(k) * nw + w];
      const WallLoad<T> load = wallContact(tables.wall[std::size_t(walls.material[w]) * tables.materials + p.material[k]],
                                           walls.plane[w], sphere, dt, shear);
      wallShear[std::size_t(k) * nw + w] = shear;
      f += load.force;
      t += load.torque;
      wallForce[3 * w + 0] = -double(load.force.x);
      wallForce[3 * w + 1] = -double(load.force.y);
      wallForce[3 * w + 2] = -double(load.force.z);
    }
  }
  p.f[k] = f;
  p.t[k] = t;
  const Vec3<T> weight = gravity * p.mass[k];
  if (p.flags[k] & kParticlePrescribed) {
    g.power = fabs(double(dot(f, p.v[k]) + dot(t, p.w[k])));
    g.next = nextDrift(p, k, p.v[k], p.w[k], f, t, weight, tables.damping, true, next);
    return g;
  }
  Vec3<T> v = p.v[k], om = p.w[k];
  if (kick) {
    v = halfKick(v, f + weight, T(1) / p.mass[k], half, tables.damping, true);
    om = halfKick(om, t, T(1) / p.inertia[k], half, tables.damping, true);
    p.v[k] = v;
    p.w[k] = om;
  }
  const double rot = 0.5 * double(p.inertia[k]) * double(norm2(om));
  g.kinetic = 0.5 * double(p.mass[k]) * double(norm2(v)) + rot;
  g.rotational = rot;
  g.power = fabs(double(dot(weight, v)));
  g.motion = double(norm2(v)) / (double(p.radius[k]) * double(p.radius[k]));
  g.spin = double(norm2(om));
  g.next = nextDrift(p, k, v, om, f, t, weight, tables.damping, false, next);
  return g;
}

__device__ inline double combine(double a, double b, bool isMax) { return isMax ? fmax(a, b) : a + b; }

// One value per thread of the block combined by a fixed tree (sum, or max): the same result on
// every run. sh holds blockDim.x doubles; every thread of the block must call it.
__device__ inline double blockTree(double v, bool isMax, double* sh) {
  sh[threadIdx.x] = v;
  __syncthreads();
  for (unsigned s = blockDim.x / 2; s > 0; s >>= 1) {
    if (threadIdx.x < s) sh[threadIdx.x] = combine(sh[threadIdx.x], sh[threadIdx.x + s], isMax);
    __syncthreads();
  }
  const double r = sh[0];
  __syncthreads();  // sh free for the next call
  return r;
}

__device__ inline double warpSum(double v) {
  for (int o = 16; o > 0; o >>= 1) v += __shfl_down_sync(0xffffffffu, v, o);
  return v;
}

constexpr int kWarps = kThreads / 32;

// One field of the block's partial sums: a fixed shuffle tree per warp, then the warps in order.
__device__ inline void blockField(double v, int field, bool isMax, double (*sh)[kWarps]) {
  v = isMax ? warpMax(v) : warpSum(v);
  if ((threadIdx.x & 31u) == 0) sh[field][threadIdx.x >> 5] = v;
}

template <class T, class B>
__global__ void gatherKernel(ParticleView<T> p, BondCsr csr, LoadView<B> bondLoad, PairView<T> pairs, bool usePairs,
                             WallSet<T> walls, Vec3<T>* wallShear, TableView<T> tables, Vec3<T> gravity, T dt, T half,
                             bool kick, NextDrift<T> next, double* partial) {
  const std::uint32_t idx = blockIdx.x * blockDim.x + threadIdx.x;
  const bool inRange = idx < p.n;
  const std::uint32_t k = p.n - 1 - idx;  // descending (cuda::launchGather)
  Gathered g;
  double wallForce[3 * kMaxWalls];
  if (inRange)
    g = gatherOne(p, k, csr, bondLoad, pairs, usePairs, walls, wallShear, tables, gravity, dt, half, kick, next,
                  wallForce);
  // every lane of the block gets here: the block's partial sums, field by field
  __shared__ double sh[kSumFields][kWarps];
  blockField(g.kinetic, kSumKinetic, false, sh);
  blockField(g.rotational, kSumRotational, false, sh);
  blockField(g.power, kSumPower, false, sh);
  blockField(g.motion, kSumMotion, true, sh);
  blockField(g.spin, kSumSpin, true, sh);
  for (int f = 0; f < 3 * walls.count; ++f) blockField(inRange ? wallForce[f] : 0.0, kSumWall + f, false, sh);
  __syncthreads();
  const int fields = kSumWall + 3 * walls.count;
  if (int(threadIdx.x) < fields) {
    const int f = threadIdx.x;
    double acc = sh[f][0];
    for (int w = 1; w < kWarps; ++w) acc = isMaxField(f) ? fmax(acc, sh[f][w]) : acc + sh[f][w];
    partial[std::size_t(f) * gridDim.x + blockIdx.x] = acc;
  }
  if (next.track || next.bounded) {  // uniform over the grid
    const double disp2 = warpMax(g.next.disp2), growth = warpMax(g.next.growth);
    const unsigned leaving = __reduce_add_sync(0xffffffffu, g.next.leaving);
    if ((threadIdx.x & 31u) == 0) {
      atomicMaxNonNegative(&next.block->nextDisp2Bits, disp2);
      atomicMaxNonNegative(&next.block->nextGrowthBits, growth);
      if (leaving) atomicAdd(&next.block->nextLeaving, leaving);
    }
  }
  // The last block to finish reduces every block's partial sums and publishes the step's block.
  __shared__ bool last;
  __threadfence();
  __syncthreads();
  if (threadIdx.x == 0) last = atomicAdd(&next.block->blocksDone, 1u) == gridDim.x - 1;
  __syncthreads();
  if (!last) return;
  __threadfence();
  __shared__ double red[kThreads];
  for (int f = 0; f < fields; ++f) {
    const bool isMax = isMaxField(f);
    const double* col = partial + std::size_t(f) * gridDim.x;
    double acc = 0.0;
    for (unsigned b = threadIdx.x; b < gridDim.x; b += kThreads) acc = combine(acc, __ldcg(col + b), isMax);
    acc = blockTree(acc, isMax, red);
    if (threadIdx.x == 0) next.block->sums[f] = acc;
  }
  if (threadIdx.x == 0) {
    __threadfence();
    StepBlock out;
    const volatile StepBlock* src = next.block;
    for (int f = 0; f < kSumFields; ++f) out.sums[f] = src->sums[f];
    out.maxDisp2Bits = src->maxDisp2Bits;
    out.maxGrowthBits = src->maxGrowthBits;
    out.nextDisp2Bits = src->nextDisp2Bits;
    out.nextGrowthBits = src->nextGrowthBits;
    out.leaving = src->leaving;
    out.broken = src->broken;
    out.nextLeaving = src->nextLeaving;
    out.blocksDone = src->blocksDone;
    *next.publish = out;
    __threadfence_system();
    *next.clear = StepBlock{};
  }
}

template <class T>
__global__ void clearRemovedKernel(ParticleView<T> p, const std::uint32_t* idx, std::uint32_t count) {
  const std::uint32_t e = blockIdx.x * blockDim.x + threadIdx.x;
  if (e >= count) return;
  const std::uint32_t k = idx[e];
  p.flags[k] &= static_cast<std::uint8_t>(~kParticleActive);
  p.v[k] = p.w[k] = p.f[k] = p.t[k] = zero3<T>();
}

// Fields: 0 translational, 1 rotational (free particles), 2 wall contact energy (free particles).
template <class T>
__global__ void particleEnergyKernel(ParticleView<T> p, WallSet<T> walls, const Vec3<T>* wallShear,
                                     TableView<T> tables, double* out) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= p.n) return;
  const std::size_t n = p.n;
  double tr = 0.0, rot = 0.0, contact = 0.0;
  if ((p.flags[k] & (kParticleActive | kParticlePrescribed)) == kParticleActive) {
    tr = 0.5 * double(p.mass[k]) * double(norm2(p.v[k]));
    rot = 0.5 * double(p.inertia[k]) * double(norm2(p.w[k]));
    for (int w = 0; w < walls.count; ++w) {
      const WallPlane<T>& plane = walls.plane[w];
      const T overlap = p.radius[k] - dot(p.x[k] - plane.point, plane.normal);
      if (overlap > T(0))
        contact += double(hertzElasticEnergy(tables.wall[std::size_t(walls.material[w]) * tables.materials + p.material[k]],
                                             p.radius[k], overlap, wallShear[std::size_t(k) * walls.count + w]));
    }
  }
  out[k] = tr;
  out[n + k] = rot;
  out[2 * n + k] = contact;
}

// Stage 1: block (chunk c, field f) reduces a fixed contiguous chunk; stage 2 reduces the chunks.
// Fixed shapes and a fixed tree: the same result on every run and every card of this kind.

__global__ void reduceStage1(const double* in, std::uint32_t n, int maxField, double* partial) {
  __shared__ double sh[kThreads];
  const int field = blockIdx.y;
  const bool isMax = field == maxField;
  const std::size_t chunk = (std::size_t(n) + kReduceChunks - 1) / kReduceChunks;
  const std::size_t begin = std::size_t(blockIdx.x) * chunk, end = min(std::size_t(n), begin + chunk);
  const double* col = in + std::size_t(field) * n;
  double acc = 0.0;
  for (std::size_t i = begin + threadIdx.x; i < end; i += kThreads) acc = combine(acc, col[i], isMax);
  acc = blockTree(acc, isMax, sh);
  if (threadIdx.x == 0) partial[std::size_t(field) * kReduceChunks + blockIdx.x] = acc;
}

__global__ void reduceStage2(const double* partial, int maxField, double* out) {
  __shared__ double sh[kReduceChunks];
  const int field = blockIdx.x;
  const bool isMax = field == maxField;
  const double r = blockTree(partial[std::size_t(field) * kReduceChunks + threadIdx.x], isMax, sh);
  if (threadIdx.x == 0) out[field] = r;
}

}  // namespace

template <class T>
void launchDrift(const ParticleView<T>& p, Vec3<T> gravity, DampingParams<T> damping, const NextDrift<T>& next,
                 cudaStream_t s) {
  if (p.n == 0) return;
  driftKernel<T><<<blocksFor(p.n, kThreads), kThreads, 0, s>>>(p, gravity, damping, next);
  PBPM_CUDA_LAUNCHED();
}

template <class T, class B>
void launchGather(const ParticleView<T>& p, BondCsr csr, LoadView<B> bondLoad, const PairView<T>& pairs, bool usePairs,
                  const WallSet<T>& walls, Vec3<T>* wallShear, const TableView<T>& tables, Vec3<T> gravity, T dt,
                  T half, bool kick, const NextDrift<T>& next, double* partial, cudaStream_t s) {
  if (p.n == 0) return;
  gatherKernel<T, B><<<gatherBlocks(p.n), kThreads, 0, s>>>(p, csr, bondLoad, pairs, usePairs, walls, wallShear, tables,
                                                         gravity, dt, half, kick, next, partial);
  PBPM_CUDA_LAUNCHED();
}

template <class T>
void launchClearRemoved(const ParticleView<T>& p, const std::uint32_t* idx, std::uint32_t count, cudaStream_t s) {
  if (count == 0) return;
  clearRemovedKernel<T><<<blocksFor(count, kThreads), kThreads, 0, s>>>(p, idx, count);
  PBPM_CUDA_LAUNCHED();
}

template <class T>
void launchParticleEnergy(const ParticleView<T>& p, const WallSet<T>& walls, const Vec3<T>* wallShear,
                          const TableView<T>& tables, double* scratch, cudaStream_t s) {
  if (p.n == 0) return;
  particleEnergyKernel<T><<<blocksFor(p.n, kThreads), kThreads, 0, s>>>(p, walls, wallShear, tables, scratch);
  PBPM_CUDA_LAUNCHED();
}

void launchReduce(const double* scratch, int fields, std::uint32_t n, int maxField, double* partial, double* out,
                  cudaStream_t s) {
  if (fields == 0) return;
  if (n == 0) {
    PBPM_CUDA_CHECK(cudaMemsetAsync(out, 0, sizeof(double) * fields, s));
    return;
  }
  reduceStage1<<<dim3(kReduceChunks, fields), kThreads, 0, s>>>(scratch, n, maxField, partial);
  PBPM_CUDA_LAUNCHED();
  reduceStage2<<<fields, kReduceChunks, 0, s>>>(partial, maxField, out);
  PBPM_CUDA_LAUNCHED();
}

#define PBPM_INSTANTIATE(T)                                                                                          \
  template void launchDrift<T>(const ParticleView<T>&, Vec3<T>, DampingParams<T>, const NextDrift<T>&,               \
                               cudaStream_t);                                                                        \
  template void launchClearRemoved<T>(const ParticleView<T>&, const std::uint32_t*, std::uint32_t, cudaStream_t);    \
  template void launchParticleEnergy<T>(const ParticleView<T>&, const WallSet<T>&, const Vec3<T>*,                   \
                                        const TableView<T>&, double*, cudaStream_t);
PBPM_INSTANTIATE(double)
PBPM_INSTANTIATE(float)
#undef PBPM_INSTANTIATE

#define PBPM_INSTANTIATE(T, B)                                                                                    \
  template void launchGather<T, B>(const ParticleView<T>&, BondCsr, LoadView<B>, const PairView<T>&, bool,          \
                                   const WallSet<T>&, Vec3<T>*, const TableView<T>&, Vec3<T>, T, T, bool,           \
                                   const NextDrift<T>&, double*, cudaStream_t);
PBPM_INSTANTIATE(double, double)
PBPM_INSTANTIATE(double, float)
PBPM_INSTANTIATE(float, float)
#undef PBPM_INSTANTIATE

}  // namespace pbpm::cuda
