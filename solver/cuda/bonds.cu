// Bond loads: one thread per bond, the same bondUpdate / bondStress / bondBreakage calls and the
// same writes as CpuBackend::bondLoads. A bond that breaks appends {bond, mode, midpoint} to the
// event buffer through one atomic counter (capacity = number of bonds, so it cannot overflow);
// the host sorts the events by bond index, which is the CPU's order.
#include <type_traits>

#include "solver/cuda/check.cuh"
#include "solver/cuda/kernels.cuh"

namespace pbpm::cuda {

namespace {

template <class T>
__device__ inline Vec3<T> zero3() {
  return {T(0), T(0), T(0)};
}

// A bond that does not act this step leaves zero loads (its record).
template <class T>
__device__ inline void zeroLoads(const LoadView<T>& load, std::uint32_t k) {
  Vec3<T>* rec = bondRecord(load, k);
  rec[0] = rec[1] = rec[2] = zero3<T>();
}

// Min blocks 1 (no register cap): asking for more resident blocks per SM measured slower in double
// (spills) and no faster in float (bench/NOTES.md, session 6). Without the 1, ptxas (CUDA 13,
// sm_90) schedules this kernel differently, so it stays.
// The law's inputs for bond k between i and j: the ends in T, or under mixed precision (B = float,
// T = double) the rounded difference and the stretch formed in double (models/bond.h, mixedBond),
// as CpuBackend::bondLoads.
template <class T, class B>
__device__ inline BondLoad<B> bondLaw(const ParticleView<T>& p, std::uint32_t i, std::uint32_t j,
                                      const BondParams<B>& par, B radius, B restLength, B dt, BondHistory<B>& h) {
  if constexpr (std::is_same_v<T, B>) {
    const BondEnds<T> ends{p.x[i], p.x[j], p.v[i], p.v[j], p.w[i], p.w[j]};
    return bondUpdate(par, radius, restLength, ends, dt, h);
  } else {
    const MixedBond m = mixedBond(p.x[i], p.x[j], p.v[i], p.v[j], p.w[i], p.w[j], restLength);
    return bondUpdate(par, radius, restLength, m.ends, dt, h, &m.stretch);
  }
}

template <class T, class B>
__global__ void __launch_bounds__(kThreads, 1) bondLoadsKernel(ParticleView<T> p, BondView<B> b, LoadView<B> load,
                                                                const BondParams<B>* params, B dt,
                                                                DeviceBreak* events, StepBlock* block) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.n) return;
  // All of the bond's own fields are loaded before the first branch and the first dependent load
  // (the particles), so that their DRAM latencies overlap instead of adding up.
  const std::uint8_t status = b.status[k];
  const ParticlePair q = b.pair[k];
  const std::uint16_t material = b.material[k];
  const B radius = b.radius[k], restLength = b.restLength[k];
  BondHistory<B> h{b.shear[k], b.bending[k], b.torsion[k]};
  if (status != kBondIntact) {
    zeroLoads(load, k);
    return;
  }
  const std::uint32_t i = q.i, j = q.j;
  const BondParams<B> par = params[material];
  const BondLoad<B> l = bondLaw(p, i, j, par, radius, restLength, dt, h);
  b.shear[k] = h.shearForce;
  b.bending[k] = h.bendingMoment;
  b.torsion[k] = h.torsionMoment;
  const std::uint8_t mode = bondBreakage(par, bondStress(radius, l.normalForce, h));
  if (mode != kBondIntact) {
    b.status[k] = mode;
    zeroLoads(load, k);
    const unsigned e = atomicAdd(&block->broken, 1u);
    events[e] = {k, mode, vec3Cast<double>(p.x[i] + p.x[j]) * 0.5};
    return;
  }
  Vec3<B>* rec = bondRecord(load, k);  // force on j, torques on i and j
  rec[0] = l.forceJ;
  rec[1] = l.torqueI;
  rec[2] = l.torqueJ;
}

template <class T, class B>
__global__ void bondEnergyKernel(ParticleView<T> p, BondView<B> b, const BondParams<B>* params, double* out) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.n) return;
  if (b.status[k] != kBondIntact) {
    out[k] = 0.0;
    return;
  }
  const ParticlePair q = b.pair[k];
  const BondHistory<B> h{b.shear[k], b.bending[k], b.torsion[k]};
  const BondParams<B>& par = params[b.material[k]];
  if constexpr (std::is_same_v<T, B>) {
    const T length = norm(p.x[q.j] - p.x[q.i]);
    out[k] = double(bondElasticEnergy(par, b.radius[k], b.restLength[k], length, h));
  } else {  // the law's own stretch (CpuBackend::energies)
    const B rest = b.restLength[k];
    const B stretch = B(mixedStretch(p.x[q.j] - p.x[q.i], double(rest)));
    out[k] = double(bondElasticEnergyOfStretch(par, b.radius[k], rest, stretch, h));
  }
}

}  // namespace

template <class T, class B>
void launchBondLoads(const ParticleView<T>& p, const BondView<B>& b, LoadView<B> load, const BondParams<B>* params,
                     B dt, DeviceBreak* events, StepBlock* block, cudaStream_t s) {
  if (b.n == 0) return;
  bondLoadsKernel<T, B><<<blocksFor(b.n, kThreads), kThreads, 0, s>>>(p, b, load, params, dt, events, block);
  PBPM_CUDA_LAUNCHED();
}

template <class T, class B>
void launchBondEnergy(const ParticleView<T>& p, const BondView<B>& b, const BondParams<B>* params, double* scratch,
                      cudaStream_t s) {
  if (b.n == 0) return;
  bondEnergyKernel<T, B><<<blocksFor(b.n, kThreads), kThreads, 0, s>>>(p, b, params, scratch);
  PBPM_CUDA_LAUNCHED();
}

#define PBPM_INSTANTIATE(T, B)                                                                                   \
  template void launchBondLoads<T, B>(const ParticleView<T>&, const BondView<B>&, LoadView<B>,                  \
                                      const BondParams<B>*, B, DeviceBreak*, StepBlock*, cudaStream_t);          \
  template void launchBondEnergy<T, B>(const ParticleView<T>&, const BondView<B>&, const BondParams<B>*, double*, \
                                       cudaStream_t);
PBPM_INSTANTIATE(double, double)
PBPM_INSTANTIATE(double, float)
PBPM_INSTANTIATE(float, float)
#undef PBPM_INSTANTIATE

}  // namespace pbpm::cuda
