// Bond loads: one thread per bond, the same bondUpdate / bondStress / bondBreakage calls and the
// same writes as CpuBackend::bondLoads. A bond that breaks appends {bond, mode, midpoint} to the
// event buffer through one atomic counter (capacity = number of bonds, so it cannot overflow);
// the host sorts the events by bond index, which is the CPU's order.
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
template <class T>
__global__ void __launch_bounds__(kThreads, 1) bondLoadsKernel(ParticleView<T> p, BondView<T> b, LoadView<T> load, TableView<T> tables, T dt,
                                DeviceBreak* events, StepBlock* block) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.n) return;
  // All of the bond's own fields are loaded before the first branch and the first dependent load
  // (the particles), so that their DRAM latencies overlap instead of adding up.
  const std::uint8_t status = b.status[k];
  const ParticlePair q = b.pair[k];
  const std::uint16_t material = b.material[k];
  const T radius = b.radius[k], restLength = b.restLength[k];
  BondHistory<T> h{b.shear[k], b.bending[k], b.torsion[k]};
  if (status != kBondIntact) {
    zeroLoads(load, k);
    return;
  }
  const std::uint32_t i = q.i, j = q.j;
  const BondParams<T> par = tables.bond[material];
  const BondEnds<T> ends{p.x[i], p.x[j], p.v[i], p.v[j], p.w[i], p.w[j]};
  const BondLoad<T> l = bondUpdate(par, radius, restLength, ends, dt, h);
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
  Vec3<T>* rec = bondRecord(load, k);  // force on j, torques on i and j
  rec[0] = l.forceJ;
  rec[1] = l.torqueI;
  rec[2] = l.torqueJ;
}

template <class T>
__global__ void bondEnergyKernel(ParticleView<T> p, BondView<T> b, TableView<T> tables, double* out) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.n) return;
  if (b.status[k] != kBondIntact) {
    out[k] = 0.0;
    return;
  }
  const ParticlePair q = b.pair[k];
  const T length = norm(p.x[q.j] - p.x[q.i]);
  const BondHistory<T> h{b.shear[k], b.bending[k], b.torsion[k]};
  out[k] = double(bondElasticEnergy(tables.bond[b.material[k]], b.radius[k], b.restLength[k], length, h));
}

}  // namespace

template <class T>
void launchBondLoads(const ParticleView<T>& p, const BondView<T>& b, LoadView<T> load, const TableView<T>& tables,
                     T dt, DeviceBreak* events, StepBlock* block, cudaStream_t s) {
  if (b.n == 0) return;
  bondLoadsKernel<T><<<blocksFor(b.n, kThreads), kThreads, 0, s>>>(p, b, load, tables, dt, events, block);
  PBPM_CUDA_LAUNCHED();
}

template <class T>
void launchBondEnergy(const ParticleView<T>& p, const BondView<T>& b, const TableView<T>& tables, double* scratch,
                      cudaStream_t s) {
  if (b.n == 0) return;
  bondEnergyKernel<T><<<blocksFor(b.n, kThreads), kThreads, 0, s>>>(p, b, tables, scratch);
  PBPM_CUDA_LAUNCHED();
}

#define PBPM_INSTANTIATE(T)                                                                                      \
  template void launchBondLoads<T>(const ParticleView<T>&, const BondView<T>&, LoadView<T>, const TableView<T>&, \
                                   T, DeviceBreak*, StepBlock*, cudaStream_t);                                   \
  template void launchBondEnergy<T>(const ParticleView<T>&, const BondView<T>&, const TableView<T>&, double*,    \
                                    cudaStream_t);
PBPM_INSTANTIATE(double)
PBPM_INSTANTIATE(float)
#undef PBPM_INSTANTIATE

}  // namespace pbpm::cuda
