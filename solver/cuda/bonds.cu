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

// Resident blocks of 256 threads per SM asked of the compiler for the bond kernel, per precision
// (CMake PELLETBPM_CUDA_BOND_MIN_BLOCKS_DOUBLE / _FLOAT; 1 = no register cap). Uncapped it takes
// 122 registers in double and 72 in float (2 and 3 blocks per SM); bench/NOTES.md has the trade.
#ifndef PBPM_BOND_MIN_BLOCKS_DOUBLE
#define PBPM_BOND_MIN_BLOCKS_DOUBLE 1
#endif
#ifndef PBPM_BOND_MIN_BLOCKS_FLOAT
#define PBPM_BOND_MIN_BLOCKS_FLOAT 1
#endif
// A bond that does not act this step leaves zero loads (entry order: at both of its entries; bond
// order: its record).
template <class T>
__device__ inline void zeroLoads(const LoadView<T>& load, std::uint32_t k, uint2 slot) {
  if (load.entryOrder) {
    load.force[slot.x] = load.force[slot.y] = load.torque[slot.x] = load.torque[slot.y] = zero3<T>();
  } else {
    Vec3<T>* rec = bondRecord(load, k);
    rec[0] = rec[1] = rec[2] = zero3<T>();
  }
}

template <class T>
inline constexpr int kBondMinBlocks = sizeof(T) == 8 ? PBPM_BOND_MIN_BLOCKS_DOUBLE : PBPM_BOND_MIN_BLOCKS_FLOAT;

template <class T>
__global__ void __launch_bounds__(kThreads, kBondMinBlocks<T>) bondLoadsKernel(ParticleView<T> p, BondView<T> b, LoadView<T> load, TableView<T> tables, T dt,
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
  // entry order: this bond's i- and j-entries; bond order: its record (force on j, torques on i, j)
  const uint2 slot = load.entryOrder ? reinterpret_cast<const uint2*>(load.slot)[k] : uint2{0, 0};
  if (status != kBondIntact) {
    zeroLoads(load, k, slot);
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
    zeroLoads(load, k, slot);
    const unsigned e = atomicAdd(&block->broken, 1u);
    events[e] = {k, mode, vec3Cast<double>(p.x[i] + p.x[j]) * 0.5};
    return;
  }
  if (load.entryOrder) {
    load.force[slot.x] = -l.forceJ;
    load.force[slot.y] = l.forceJ;
    load.torque[slot.x] = l.torqueI;
    load.torque[slot.y] = l.torqueJ;
  } else {
    Vec3<T>* rec = bondRecord(load, k);
    rec[0] = l.forceJ;
    rec[1] = l.torqueI;
    rec[2] = l.torqueJ;
  }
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
