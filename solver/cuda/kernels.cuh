#pragma once
// The launcher boundary of the CUDA backend (STYLE.md lesson 4): plain views of raw SoA device
// pointers and one launcher per kernel. The kernels (bonds.cu, contacts.cu, integrate.cu,
// neighbor.cu) call the same PBPM_HD law functions as solver/cpu/cpu_backend.cpp, in the same
// order of operations, so that double results match the CPU bit for bit when FMA contraction is
// off (-fmad=false, the default of this build; docs/solver-gpu.md).
#include <cuda_runtime.h>

#include <cstdint>

#include "solver/models/bond.h"
#include "solver/models/breakage.h"
#include "solver/models/hertz_mindlin.h"
#include "solver/models/integrate.h"
#include "solver/models/wall.h"
#include "solver/scene.h"
#include "solver/state.h"

namespace pbpm::cuda {

inline constexpr unsigned kThreads = 256;

template <class T>
struct ParticleView {
  Vec3<T>*x, *v, *w, *f, *t;
  const T *radius, *mass, *inertia;
  const std::uint16_t* material;
  std::uint8_t* flags;
  std::uint32_t n;
};

template <class T>
struct BondView {
  const ParticlePair* pair;
  const T *radius, *restLength;
  const std::uint16_t* material;
  Vec3<T>*shear, *bending;
  T* torsion;
  std::uint8_t* status;
  std::uint32_t n;
};

// Bond fields and loads are of the bond type B: T, or float under mixed precision (T = double,
// Scene::mixedPrecision; the law on mixedBond's rounded difference and double stretch).
// Bond loads of the current step: one 3-vector record per bond in bond order, force[3 b] the force
// on j, force[3 b + 1 + end] the torque on i (end 0) or j (end 1), written coalesced; the gather
// reads them through the CSR entries (scattered bond indices, but one record: 1-2 sectors per
// entry instead of 2-3 from separate arrays).
template <class T>
struct LoadView {
  Vec3<T>* force;
};

// The record of bond b (force on j, torque on i, torque on j).
template <class T>
__device__ inline Vec3<T>* bondRecord(const LoadView<T>& load, std::uint32_t b) {
  return load.force + 3 * std::size_t(b);
}

// Particle -> bond CSR: entries 2 b + (1 if the particle is the bond's j), as the CPU backend's.
struct BondCsr {
  const std::uint32_t *start, *entry;
};

// Per-pair loads of the current step (force on j; torques on i and j), as the CPU's.
template <class T>
struct PairLoadView {
  Vec3<T>*force, *torqueI, *torqueJ;
};

// The contact pair list (i < j, sorted by (i, j)) in CSR form, with its history and loads.
template <class T>
struct PairView {
  const ParticlePair* pair;
  Vec3<T>* shear;
  PairLoadView<T> load;
  const std::uint32_t *ownedStart, *incomingStart, *incoming;
  std::uint32_t n;
};

// The contact and damping constants (the bond kernels take their BondParams<B> on their own: under
// mixed precision they are float while these are double).
template <class T>
struct TableView {
  const ContactParams<T>* particle;  // [a * materials + b]
  const ContactParams<T>* wall;      // [wall material * materials + particle material]
  std::uint32_t materials;
  DampingParams<T> damping;
};

// Walls travel by value in the kernel parameters (<= 1.2 KB): moving them costs no copy.
template <class T>
struct WallSet {
  int count;
  WallPlane<T> plane[kMaxWalls];
  std::uint16_t material[kMaxWalls];
};

// Fields of the per-step reduction (field-major scratch [field][particle]).
inline constexpr int kSumKinetic = 0, kSumRotational = 1, kSumPower = 2, kSumMotion = 3, kSumSpin = 4, kSumWall = 5;
inline constexpr int kSumFields = kSumWall + 3 * kMaxWalls;
// Fields reduced by their maximum (the others are sums).
__host__ __device__ inline constexpr bool isMaxField(int f) { return f == kSumMotion || f == kSumSpin; }

// What comes back to the host after a step (one copy). Max fields are non-negative doubles kept as
// their bit patterns, so an integer atomicMax gives the exact maximum (order-independent).
// maxDisp2Bits/maxGrowthBits/leaving: measured by a stand-alone drift (the first step after an
// upload); next*: measured by the gather, which performs the next step's drift itself (NextDrift),
// so that the host decides the neighbour rebuild and domain exits of the next step from this one
// block. The backend keeps two blocks and alternates them; the last gather block of a step reduces
// the blocks' partial sums, writes the finished block straight into mapped pinned host memory (no
// copy per step) and zeroes the other block for the next step (no memset per step).
struct StepBlock {
  double sums[kSumFields];
  unsigned long long maxDisp2Bits, maxGrowthBits;
  unsigned long long nextDisp2Bits, nextGrowthBits;
  unsigned int leaving, broken, nextLeaving;
  unsigned int blocksDone;  // gather blocks finished (the last one reduces and publishes)
};

// The drift of the next step, performed by the gather kernel right after the second half kick
// (the same operations, in the same order, as driftKernel and CpuBackend::step, so the same
// numbers): first half kick of v and w and x + v dt, written to the other of the two position /
// velocity buffers (the current ones keep the full-step state that the host reads).
template <class T>
struct NextDrift {
  Vec3<T>*x, *v, *w;          // the next step's buffers
  bool track;                 // neighbour-list displacement and radius growth since the build
  const Vec3<T>* xBuild;
  const T* rBuild;
  bool bounded;               // domain exits: flagged in leaving[], counted in the block
  Vec3<T> lo, hi;
  std::uint8_t* leaving;
  T dt, half;                 // the step's dt and dt/2 (also in prime(), whose force pass has dt = 0)
  StepBlock* block;           // this step's (device)
  StepBlock* clear;           // the next step's (device): zeroed by the last gather block
  StepBlock* publish;         // mapped pinned host memory: the finished block
};

struct DeviceBreak {
  std::uint32_t bond;
  std::uint32_t mode;
  Vec3d position;  // bond midpoint, computed as the CPU does
};

// integrate.cu
// Stand-alone drift (first step after an upload): from p's buffers into next's, measuring into
// next.block's maxDisp2Bits / maxGrowthBits / leaving.
template <class T>
void launchDrift(const ParticleView<T>& p, Vec3<T> gravity, DampingParams<T> damping, const NextDrift<T>& next,
                 cudaStream_t s);
// Gather + walls + second half kick + the next step's drift; particles in descending order (the
// bond kernel wrote the loads of the last particles last: they are still in L2).
// Block b writes its partial sums of the step's fields to partial[field * gatherBlocks(n) + b];
// the last block to finish reduces them in a fixed order into next.block->sums and publishes the
// block (NextDrift::publish).
inline unsigned gatherBlocks(std::uint32_t n) { return static_cast<unsigned>((std::size_t(n) + kThreads - 1) / kThreads); }
template <class T, class B>
void launchGather(const ParticleView<T>& p, BondCsr csr, LoadView<B> bondLoad, const PairView<T>& pairs, bool usePairs,
                  const WallSet<T>& walls, Vec3<T>* wallShear, const TableView<T>& tables, Vec3<T> gravity, T dt,
                  T half, bool kick, const NextDrift<T>& next, double* partial, cudaStream_t s);
template <class T>
void launchClearRemoved(const ParticleView<T>& p, const std::uint32_t* idx, std::uint32_t count, cudaStream_t s);
template <class T>
void launchParticleEnergy(const ParticleView<T>& p, const WallSet<T>& walls, const Vec3<T>* wallShear,
                          const TableView<T>& tables, double* scratch, cudaStream_t s);
// Deterministic two-stage reduction of `fields` columns of length n (field-major), sum except
// for field maxField (max; -1: none); partial needs kReduceChunks * fields doubles.
inline constexpr unsigned kReduceChunks = 128;
void launchReduce(const double* scratch, int fields, std::uint32_t n, int maxField, double* partial, double* out,
                  cudaStream_t s);

// bonds.cu (B: the bond type, T or float)
template <class T, class B>
void launchBondLoads(const ParticleView<T>& p, const BondView<B>& b, LoadView<B> load, const BondParams<B>* params,
                     B dt, DeviceBreak* events, StepBlock* block, cudaStream_t s);
template <class T, class B>
void launchBondEnergy(const ParticleView<T>& p, const BondView<B>& b, const BondParams<B>* params, double* scratch,
                      cudaStream_t s);

// contacts.cu
template <class T>
void launchPairLoads(const ParticleView<T>& p, const PairView<T>& c, const TableView<T>& tables, T dt, cudaStream_t s);
template <class T>
void launchCarryHistory(const ParticlePair* pairs, Vec3<T>* shear, std::uint32_t m, const ParticlePair* oldPairs,
                        const Vec3<T>* oldShear, std::uint32_t oldM, cudaStream_t s);
template <class T>
void launchContactEnergy(const ParticleView<T>& p, const PairView<T>& c, const TableView<T>& tables, double* scratch,
                         cudaStream_t s);

}  // namespace pbpm::cuda
