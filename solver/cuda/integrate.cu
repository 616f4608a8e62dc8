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

template <class T>
__global__ void driftKernel(ParticleView<T> p, Vec3<T> gravity, T dt, T half, DampingParams<T> damping, bool bounded,
                            Vec3<T> lo, Vec3<T> hi, bool track, const Vec3<T>* xBuild, const T* rBuild,
                            std::uint8_t* leaving, StepBlock* block) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  double disp2 = 0.0, growth = 0.0;
  if (k < p.n && (p.flags[k] & kParticleActive)) {
    if (!(p.flags[k] & kParticlePrescribed)) {
      p.v[k] = halfKick(p.v[k], p.f[k] + gravity * p.mass[k], T(1) / p.mass[k], half, damping, false);
      p.w[k] = halfKick(p.w[k], p.t[k], T(1) / p.inertia[k], half, damping, false);
    }
    const Vec3<T> x = p.x[k] + p.v[k] * dt;
    p.x[k] = x;
    if (bounded && !(x.x >= lo.x && x.x <= hi.x && x.y >= lo.y && x.y <= hi.y && x.z >= lo.z && x.z <= hi.z)) {
      leaving[k] = 1;
      atomicAdd(&block->leaving, 1u);
    }
    if (track) {
      disp2 = double(norm2(x - xBuild[k]));
      growth = fmax(0.0, double(p.radius[k] - rBuild[k]));
    }
  }
  if (!track) return;  // uniform over the grid: the whole warp leaves together
  disp2 = warpMax(disp2);
  growth = warpMax(growth);
  if ((threadIdx.x & 31u) == 0) {
    atomicMaxNonNegative(&block->maxDisp2Bits, disp2);
    atomicMaxNonNegative(&block->maxGrowthBits, growth);
  }
}

// The next drift of particle k (driftKernel's operations on the values this gather leaves):
// squared displacement from the neighbour-list build, radius growth, and whether it leaves the
// domain.
struct Predicted {
  double disp2 = 0.0, growth = 0.0;
  unsigned leaving = 0;
};

template <class T>
__device__ inline Predicted predictDrift(const ParticleView<T>& p, std::uint32_t k, Vec3<T> v, Vec3<T> force,
                                         Vec3<T> weight, const TableView<T>& tables, bool prescribed,
                                         const DriftPrediction<T>& next) {
  Predicted r;
  if (!next.track && !next.bounded) return r;
  if (!prescribed) v = halfKick(v, force + weight, T(1) / p.mass[k], next.half, tables.damping, false);
  const Vec3<T> x = p.x[k] + v * next.dt;
  if (next.bounded && !(x.x >= next.lo.x && x.x <= next.hi.x && x.y >= next.lo.y && x.y <= next.hi.y &&
                        x.z >= next.lo.z && x.z <= next.hi.z))
    r.leaving = 1;
  if (next.track) {
    r.disp2 = double(norm2(x - next.xBuild[k]));
    r.growth = fmax(0.0, double(p.radius[k] - next.rBuild[k]));
  }
  return r;
}

template <class T>
__device__ inline Predicted gatherOne(ParticleView<T>& p, std::uint32_t k, const BondCsr& csr, const LoadView<T>& bondLoad,
                                      const PairView<T>& pairs, bool usePairs, const WallSet<T>& walls,
                                      Vec3<T>* wallShear, const TableView<T>& tables, Vec3<T> gravity, T dt, T half,
                                      bool kick, const DriftPrediction<T>& next, double* scratch) {
  const std::size_t n = p.n;
  const int nw = walls.count;
  double* out = scratch + k;
  if (!(p.flags[k] & kParticleActive)) {
    for (int f = 0; f < kSumWall + 3 * nw; ++f) out[f * n] = 0.0;
    return {};
  }
  Vec3<T> f = zero3<T>(), t = zero3<T>();
  // The bond kernel left this particle's loads contiguous, in CSR order (LoadView): added in that
  // order, as the CPU does.
  const std::uint32_t eEnd = csr.start[k + 1];
#pragma unroll 4
  for (std::uint32_t e = csr.start[k]; e < eEnd; ++e) {
    f += bondLoad.force[e];
    t += bondLoad.torque[e];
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
      out[(kSumWall + 3 * w + 0) * n] = -double(load.force.x);
      out[(kSumWall + 3 * w + 1) * n] = -double(load.force.y);
      out[(kSumWall + 3 * w + 2) * n] = -double(load.force.z);
    }
  }
  p.f[k] = f;
  p.t[k] = t;
  const Vec3<T> weight = gravity * p.mass[k];
  if (p.flags[k] & kParticlePrescribed) {
    out[kSumKinetic * n] = 0.0;
    out[kSumRotational * n] = 0.0;
    out[kSumPower * n] = fabs(double(dot(f, p.v[k]) + dot(t, p.w[k])));
    out[kSumMotion * n] = 0.0;
    return predictDrift(p, k, p.v[k], f, weight, tables, true, next);
  }
  Vec3<T> v = p.v[k], om = p.w[k];
  if (kick) {
    v = halfKick(v, f + weight, T(1) / p.mass[k], half, tables.damping, true);
    om = halfKick(om, t, T(1) / p.inertia[k], half, tables.damping, true);
    p.v[k] = v;
    p.w[k] = om;
  }
  const double rot = 0.5 * double(p.inertia[k]) * double(norm2(om));
  out[kSumKinetic * n] = 0.5 * double(p.mass[k]) * double(norm2(v)) + rot;
  out[kSumRotational * n] = rot;
  out[kSumPower * n] = fabs(double(dot(weight, v)));
  out[kSumMotion * n] = double(norm2(v)) / (double(p.radius[k]) * double(p.radius[k]));
  return predictDrift(p, k, v, f, weight, tables, false, next);
}

template <class T>
__global__ void gatherKernel(ParticleView<T> p, BondCsr csr, LoadView<T> bondLoad, PairView<T> pairs, bool usePairs,
                             WallSet<T> walls, Vec3<T>* wallShear, TableView<T> tables, Vec3<T> gravity, T dt, T half,
                             bool kick, DriftPrediction<T> next, double* scratch) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  Predicted r;
  if (k < p.n)
    r = gatherOne(p, k, csr, bondLoad, pairs, usePairs, walls, wallShear, tables, gravity, dt, half, kick, next,
                  scratch);
  if (!next.track && !next.bounded) return;  // uniform over the grid: the whole warp leaves together
  // every lane of the warp gets here (the early exits are inside gatherOne)
  const double disp2 = warpMax(r.disp2), growth = warpMax(r.growth);
  const unsigned leaving = __reduce_add_sync(0xffffffffu, r.leaving);
  if ((threadIdx.x & 31u) == 0) {
    atomicMaxNonNegative(&next.block->nextDisp2Bits, disp2);
    atomicMaxNonNegative(&next.block->nextGrowthBits, growth);
    if (leaving) atomicAdd(&next.block->nextLeaving, leaving);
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
__device__ inline double combine(double a, double b, bool isMax) { return isMax ? fmax(a, b) : a + b; }

__global__ void reduceStage1(const double* in, std::uint32_t n, int maxField, double* partial) {
  __shared__ double sh[kThreads];
  const int field = blockIdx.y;
  const bool isMax = field == maxField;
  const std::size_t chunk = (std::size_t(n) + kReduceChunks - 1) / kReduceChunks;
  const std::size_t begin = std::size_t(blockIdx.x) * chunk, end = min(std::size_t(n), begin + chunk);
  const double* col = in + std::size_t(field) * n;
  double acc = 0.0;
  for (std::size_t i = begin + threadIdx.x; i < end; i += kThreads) acc = combine(acc, col[i], isMax);
  sh[threadIdx.x] = acc;
  __syncthreads();
  for (unsigned s = kThreads / 2; s > 0; s >>= 1) {
    if (threadIdx.x < s) sh[threadIdx.x] = combine(sh[threadIdx.x], sh[threadIdx.x + s], isMax);
    __syncthreads();
  }
  if (threadIdx.x == 0) partial[std::size_t(field) * kReduceChunks + blockIdx.x] = sh[0];
}

__global__ void reduceStage2(const double* partial, int maxField, double* out) {
  __shared__ double sh[kReduceChunks];
  const int field = blockIdx.x;
  const bool isMax = field == maxField;
  sh[threadIdx.x] = partial[std::size_t(field) * kReduceChunks + threadIdx.x];
  __syncthreads();
  for (unsigned s = kReduceChunks / 2; s > 0; s >>= 1) {
    if (threadIdx.x < s) sh[threadIdx.x] = combine(sh[threadIdx.x], sh[threadIdx.x + s], isMax);
    __syncthreads();
  }
  if (threadIdx.x == 0) out[field] = sh[0];
}

}  // namespace

template <class T>
void launchDrift(const ParticleView<T>& p, Vec3<T> gravity, T dt, T half, DampingParams<T> damping, bool bounded,
                 Vec3<T> lo, Vec3<T> hi, bool track, const Vec3<T>* xBuild, const T* rBuild, std::uint8_t* leaving,
                 StepBlock* block, cudaStream_t s) {
  if (p.n == 0) return;
  driftKernel<T><<<blocksFor(p.n, kThreads), kThreads, 0, s>>>(p, gravity, dt, half, damping, bounded, lo, hi, track,
                                                               xBuild, rBuild, leaving, block);
  PBPM_CUDA_LAUNCHED();
}

template <class T>
void launchGather(const ParticleView<T>& p, BondCsr csr, LoadView<T> bondLoad, const PairView<T>& pairs, bool usePairs,
                  const WallSet<T>& walls, Vec3<T>* wallShear, const TableView<T>& tables, Vec3<T> gravity, T dt,
                  T half, bool kick, const DriftPrediction<T>& next, double* scratch, cudaStream_t s) {
  if (p.n == 0) return;
  gatherKernel<T><<<blocksFor(p.n, kThreads), kThreads, 0, s>>>(p, csr, bondLoad, pairs, usePairs, walls, wallShear,
                                                                tables, gravity, dt, half, kick, next, scratch);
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
  template void launchDrift<T>(const ParticleView<T>&, Vec3<T>, T, T, DampingParams<T>, bool, Vec3<T>, Vec3<T>,      \
                               bool, const Vec3<T>*, const T*, std::uint8_t*, StepBlock*, cudaStream_t);             \
  template void launchGather<T>(const ParticleView<T>&, BondCsr, LoadView<T>, const PairView<T>&, bool,              \
                                const WallSet<T>&, Vec3<T>*, const TableView<T>&, Vec3<T>, T, T, bool,               \
                                const DriftPrediction<T>&, double*, cudaStream_t);                                   \
  template void launchClearRemoved<T>(const ParticleView<T>&, const std::uint32_t*, std::uint32_t, cudaStream_t);    \
  template void launchParticleEnergy<T>(const ParticleView<T>&, const WallSet<T>&, const Vec3<T>*,                   \
                                        const TableView<T>&, double*, cudaStream_t);
PBPM_INSTANTIATE(double)
PBPM_INSTANTIATE(float)
#undef PBPM_INSTANTIATE

}  // namespace pbpm::cuda
