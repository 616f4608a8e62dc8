// The CUDA backend: device mirrors of State<T>, the step of CpuBackend<T> as a sequence of kernel
// launches on one stream, and the host logic that stays on the host (rare particle removals, the
// neighbour-list sizing, event ordering). See cuda_backend.h and docs/solver-gpu.md.
//
// Host synchronisations per step: one, at the end (the StepBlock with the step's sums, the break
// count and what the next step's drift measured: particles that leave the domain and the largest
// displacement since the last neighbour build, which decide the next step's removals and rebuild
// exactly as the CPU's drift measurement does; the break events only if there are any). The
// gather performs the next step's drift (cuda::NextDrift) into the second of two position /
// velocity buffers, and its last block writes the StepBlock into mapped pinned host memory, so a
// step is: bond loads, pair loads (with contacts), gather, one cudaStreamSynchronize.
#include "solver/cuda/cuda_backend.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "solver/cuda/check.cuh"
#include "solver/cuda/device_array.cuh"
#include "solver/cuda/kernels.cuh"
#include "solver/cuda/neighbor.cuh"
#include "solver/backend_setup.h"
#include "solver/params.h"

namespace pbpm {

using cuda::DeviceArray;

bool cudaAvailable() {
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess) {
    cudaGetLastError();  // clear the sticky-free error so later calls start clean
    return false;
  }
  return n > 0;
}

std::string cudaDeviceName() {
  if (!cudaAvailable()) return "";
  cudaDeviceProp prop{};
  if (cudaGetDeviceProperties(&prop, 0) != cudaSuccess) return "";
  return prop.name;
}

namespace {

// Host vector -> device array of the bond type B (a copy converted on the host when B is not T:
// mixed precision; float values in double come back exactly). Synchronises: the staging copy is
// pageable and local.
template <class B, class T>
void uploadAs(DeviceArray<B>& d, const std::vector<T>& h, cudaStream_t s) {
  if constexpr (std::is_same_v<B, T>) {
    d.upload(h, s);
  } else {
    std::vector<B> c(h.size());
    for (std::size_t k = 0; k < h.size(); ++k) {
      if constexpr (std::is_arithmetic_v<B>) c[k] = B(h[k]);
      else c[k] = vec3Cast<typename B::value_type>(h[k]);
    }
    d.upload(c, s);
    PBPM_CUDA_CHECK(cudaStreamSynchronize(s));
  }
}

template <class B, class T>
void downloadAs(const DeviceArray<B>& d, std::vector<T>& h, cudaStream_t s) {
  if constexpr (std::is_same_v<B, T>) {
    d.download(h, s);
  } else {
    std::vector<B> c;
    d.download(c, s);
    h.resize(c.size());
    for (std::size_t k = 0; k < c.size(); ++k) {
      if constexpr (std::is_arithmetic_v<B>) h[k] = T(c[k]);
      else h[k] = vec3Cast<typename T::value_type>(c[k]);
    }
  }
}

// T: the state's real type; B: the bonds' (T, or float under mixed precision).
template <class T, class B = T>
class CudaBackend final : public Backend<T> {
public:
  CudaBackend(State<T>& state, const Scene& scene);
  ~CudaBackend() override;
  CudaBackend(const CudaBackend&) = delete;
  CudaBackend& operator=(const CudaBackend&) = delete;

  const char* name() const override { return "cuda"; }
  void prime(StepStats& out) override;
  void step(StepStats& out) override;
  Energies energies() override;
  void stateChanged() override;
  void syncToHost() override;
  void syncGeometryToHost() override;
  void geometryChanged() override;
  bool deviceGeometry(DeviceGeometry& g) override;
  void geometryChangedOnDevice() override { hostGeometryStale_ = true; }
  void syncForRecord() override { download(false); }
  void loadsRestored() override;

  CudaBackendInfo info() const { return {nl_.builds(), nl_.pairCount(), nl_.cellCount(), syncs_}; }

private:
  void upload();
  void download(bool loads);  // the host State (loads: with the bond loads and wall springs)
  void downloadStale();
  void rebuild();
  void removeLeaving(StepStats& out);
  void forces(T dt, bool kick);
  void finish(StepStats& out);
  void readBlock();

  cuda::ParticleView<T> particles() {
    return {x_[cur_].data(), v_[cur_].data(), w_[cur_].data(), f_.data(),       t_.data(),
            radius_.data(), mass_.data(), inertia_.data(), material_.data(), flags_.data(),
            static_cast<std::uint32_t>(s_.particles.size())};
  }
  cuda::BondView<B> bonds() {
    return {bPair_.data(),  bRadius_.data(),  bRest_.data(),    bMaterial_.data(),
            bShear_.data(), bBending_.data(), bTorsion_.data(), bStatus_.data(),
            static_cast<std::uint32_t>(s_.bonds.size())};
  }
  cuda::PairView<T> pairs() {
    return {nl_.pairs.data(),      contactShear_.data(),    {pForce_.data(), pTorqueI_.data(), pTorqueJ_.data()},
            nl_.ownedStart.data(), nl_.incomingStart.data(), nl_.incoming.data(), nl_.pairCount()};
  }
  cuda::TableView<T> tables() {
    return {dParticle_.data(), dWall_.data(), static_cast<std::uint32_t>(tables_.materials), tables_.damping};
  }
  cuda::WallSet<T> walls() const {
    cuda::WallSet<T> ws{};
    ws.count = static_cast<int>(s_.walls.size());
    for (int w = 0; w < ws.count; ++w) {
      ws.plane[w] = s_.walls.plane[w];
      ws.material[w] = s_.walls.material[w];
    }
    return ws;
  }
  cuda::StepBlock* block() { return block_.data() + blk_; }  // this step's
  cuda::NextDrift<T> nextDrift() {
    const int o = cur_ ^ 1;
    return {x_[o].data(),
            v_[o].data(),
            w_[o].data(),
            setup_.contacts,
            nl_.xBuild.data(),
            nl_.rBuild.data(),
            setup_.domain.bounded(),
            vec3Cast<T>(setup_.domain.lo),
            vec3Cast<T>(setup_.domain.hi),
            leaving_.data(),
            T(setup_.dt),
            T(0.5 * setup_.dt),
            block(),
            block_.data() + (blk_ ^ 1),
            deviceHostBlock_};
  }

  State<T>& s_;
  ModelTables<T> tables_;
  HostSetup<T> setup_;  // dt, gravity, domain, skin, walls, the CPU's particle -> bond CSR (host copy)

  cudaStream_t stream_ = nullptr;
  cuda::StepBlock* hostBlock_ = nullptr;        // pinned, mapped: the last gather block writes it
  cuda::StepBlock* deviceHostBlock_ = nullptr;  // its device address
  std::uint64_t syncs_ = 0;
  // What the last gather's drift of the next step measured (cuda::StepBlock): with it the step
  // decides the domain exits and the neighbour rebuild, so one host sync per step suffices.
  unsigned long long nextDisp2Bits_ = 0, nextGrowthBits_ = 0;
  unsigned nextLeaving_ = 0;
  bool nextValid_ = false;  // x_/v_/w_[cur_ ^ 1] hold the next drift (false after an upload)
  int cur_ = 0;             // the buffers of the current (full-step) state
  int blk_ = 0;             // this step's StepBlock (block_ has two, alternated)

  DeviceArray<Vec3<T>> x_[2], v_[2], w_[2];
  DeviceArray<Vec3<T>> f_, t_;
  DeviceArray<T> radius_, mass_, inertia_;
  DeviceArray<std::uint16_t> material_;
  DeviceArray<std::uint8_t> flags_;

  DeviceArray<ParticlePair> bPair_;
  DeviceArray<B> bRadius_, bRest_, bTorsion_;
  DeviceArray<std::uint16_t> bMaterial_;
  DeviceArray<Vec3<B>> bShear_, bBending_;
  DeviceArray<std::uint8_t> bStatus_;
  DeviceArray<Vec3<B>> bLoad_;  // bond loads, one record per bond (cuda::LoadView)
  DeviceArray<std::uint32_t> dBondStart_, dBondEntry_;

  DeviceArray<BondParams<B>> dBond_;
  DeviceArray<ContactParams<T>> dParticle_, dWall_;
  DeviceArray<Vec3<T>> wallShear_;

  cuda::DeviceNeighbourList<T> nl_;
  DeviceArray<Vec3<T>> contactShear_, prevShear_;
  DeviceArray<ParticlePair> prevPairs_;
  DeviceArray<Vec3<T>> pForce_, pTorqueI_, pTorqueJ_;

  DeviceArray<std::uint8_t> leaving_;
  DeviceArray<std::uint32_t> removedIdx_;
  DeviceArray<double> scratch_, partial_, gatherPartial_, energyOut_;
  DeviceArray<cuda::StepBlock> block_;
  DeviceArray<cuda::DeviceBreak> events_;
  std::vector<cuda::DeviceBreak> hostEvents_;
  std::vector<std::uint8_t> hLeaving_, hStatus_;
  std::vector<Vec3<T>> hX_;
  bool rebuildRequested_ = true;
  // A transport wrote radii, bond radii and rest lengths on the device (geometryChangedOnDevice):
  // the host's copies are stale until the next download. hostLoadsStale_: the bond loads and wall
  // springs after download(false). stateChanged() downloads what is stale before it uploads.
  bool hostGeometryStale_ = false, hostLoadsStale_ = false;
};

template <class T, class B>
CudaBackend<T, B>::CudaBackend(State<T>& state, const Scene& scene)
    : s_(state),
      tables_(makeModelTables<T>(scene)),
      setup_(hostSetup(state, scene)) {
  if (!cudaAvailable()) throw std::runtime_error("CUDA backend: no CUDA device available");
  if (s_.walls.size() > std::size_t(kMaxWalls)) throw std::runtime_error("CUDA backend: more than kMaxWalls walls");
  const ParticleArrays<T>& p = s_.particles;
  const std::size_t n = p.size();
  if (n >= 0xffffffffu || s_.bonds.size() >= 0x7fffffffu) throw std::runtime_error("CUDA backend: too many elements");
  const BondArrays<T>& b = s_.bonds;

  PBPM_CUDA_CHECK(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking));
  PBPM_CUDA_CHECK(cudaHostAlloc(reinterpret_cast<void**>(&hostBlock_), sizeof(cuda::StepBlock), cudaHostAllocMapped));
  std::memset(hostBlock_, 0, sizeof(cuda::StepBlock));
  PBPM_CUDA_CHECK(cudaHostGetDevicePointer(reinterpret_cast<void**>(&deviceHostBlock_), hostBlock_, 0));
  dBondStart_.upload(setup_.bonds.start, stream_);
  dBondEntry_.upload(setup_.bonds.entry, stream_);
  bLoad_.resize(3 * b.size());  // one record per bond (cuda::bondRecord)
  {
    const std::vector<BondParams<B>> bond = makeBondTable<B>(scene);  // B's rounding, as the CPU's
    dBond_.upload(bond, stream_);
    PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));  // pageable, local
  }
  dParticle_.upload(tables_.particle, stream_);
  dWall_.upload(tables_.wall, stream_);
  events_.resize(b.size());
  block_.resize(2);
  block_.zero(stream_);
  partial_.resize(std::size_t(cuda::kReduceChunks) * cuda::kSumFields);
  energyOut_.resize(5);
  upload();
}

template <class T, class B>
CudaBackend<T, B>::~CudaBackend() {
  if (stream_) cudaStreamSynchronize(stream_);
  if (hostBlock_) cudaFreeHost(hostBlock_);
  if (stream_) cudaStreamDestroy(stream_);
}

// The whole host state to the device. The contact history goes into the "current" list, which the
// next (requested) rebuild carries over by key, as the CPU's rebuild does with State::contacts.
template <class T, class B>
void CudaBackend<T, B>::upload() {
  const ParticleArrays<T>& p = s_.particles;
  const BondArrays<T>& b = s_.bonds;
  x_[cur_].upload(p.position, stream_);
  v_[cur_].upload(p.velocity, stream_);
  w_[cur_].upload(p.angularVelocity, stream_);
  x_[cur_ ^ 1].resize(p.size());
  v_[cur_ ^ 1].resize(p.size());
  w_[cur_ ^ 1].resize(p.size());
  nextValid_ = false;
  f_.upload(p.force, stream_);
  t_.upload(p.torque, stream_);
  radius_.upload(p.radius, stream_);
  mass_.upload(p.mass, stream_);
  inertia_.upload(p.inertia, stream_);
  material_.upload(p.material, stream_);
  flags_.upload(p.flags, stream_);
  bPair_.upload(b.pair, stream_);
  uploadAs(bRadius_, b.radius, stream_);
  uploadAs(bRest_, b.restLength, stream_);
  bMaterial_.upload(b.material, stream_);
  uploadAs(bShear_, b.shearForce, stream_);
  uploadAs(bBending_, b.bendingMoment, stream_);
  uploadAs(bTorsion_, b.torsionMoment, stream_);
  bStatus_.upload(b.status, stream_);
  wallShear_.upload(s_.wallShear, stream_);
  nl_.pairs.upload(s_.contacts.pair, stream_);
  contactShear_.upload(s_.contacts.shear, stream_);
  if (contactShear_.size() != nl_.pairs.size()) throw std::runtime_error("CUDA backend: contact history size mismatch");
  leaving_.resize(p.size());
  leaving_.zero(stream_);
  // The uploads read pageable host memory; finish them before the host may change it.
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));
}

template <class T, class B>
void CudaBackend<T, B>::stateChanged() {
  downloadStale();  // the host edited what it had; the device's copies of the rest are newer
  upload();
  rebuildRequested_ = true;
}

template <class T, class B>
void CudaBackend<T, B>::syncToHost() {
  download(true);
}

template <class T, class B>
void CudaBackend<T, B>::download(bool loads) {
  ParticleArrays<T>& p = s_.particles;
  BondArrays<T>& b = s_.bonds;
  x_[cur_].download(p.position, stream_);
  v_[cur_].download(p.velocity, stream_);
  w_[cur_].download(p.angularVelocity, stream_);
  f_.download(p.force, stream_);
  t_.download(p.torque, stream_);
  flags_.download(p.flags, stream_);
  bStatus_.download(b.status, stream_);
  nl_.pairs.download(s_.contacts.pair, stream_);
  contactShear_.download(s_.contacts.shear, stream_);
  if (loads) hostLoadsStale_ = true;  // downloadStale() fetches them now
  downloadStale();
  if (!loads) hostLoadsStale_ = true;
}

// What the host holds stale (geometryChangedOnDevice, download(false)), downloaded.
template <class T, class B>
void CudaBackend<T, B>::downloadStale() {
  if (hostLoadsStale_) {
    downloadAs(bShear_, s_.bonds.shearForce, stream_);
    downloadAs(bBending_, s_.bonds.bendingMoment, stream_);
    downloadAs(bTorsion_, s_.bonds.torsionMoment, stream_);
    wallShear_.download(s_.wallShear, stream_);
    hostLoadsStale_ = false;
  }
  if (hostGeometryStale_) {
    radius_.download(s_.particles.radius, stream_);
    downloadAs(bRadius_, s_.bonds.radius, stream_);
    downloadAs(bRest_, s_.bonds.restLength, stream_);
    hostGeometryStale_ = false;
  }
}

template <class T, class B>
void CudaBackend<T, B>::syncGeometryToHost() {
  x_[cur_].download(s_.particles.position, stream_);
  bStatus_.download(s_.bonds.status, stream_);
}

template <class T, class B>
bool CudaBackend<T, B>::deviceGeometry(DeviceGeometry& g) {
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));  // the step's kernels have written x_[cur_] and the status
  g.position = x_[cur_].data();
  g.radius = radius_.data();
  g.bondRadius = bRadius_.data();
  g.bondRest = bRest_.data();
  g.bondStatus = bStatus_.data();
  g.particleDouble = std::is_same_v<T, double>;
  g.bondDouble = std::is_same_v<B, double>;
  g.particles = s_.particles.size();
  g.bonds = s_.bonds.size();
  return true;
}

template <class T, class B>
void CudaBackend<T, B>::geometryChanged() {
  hostGeometryStale_ = false;  // the host wrote all three arrays
  radius_.upload(s_.particles.radius, stream_);
  uploadAs(bRadius_, s_.bonds.radius, stream_);
  uploadAs(bRest_, s_.bonds.restLength, stream_);
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));  // pageable host memory
  if constexpr (!std::is_same_v<T, B>) {
    // Mixed precision: the host keeps the bond geometry the device runs with (rounded to B), as a
    // device-side hand-over (TransportStepper::pushGeometry) leaves it, so that a checkpoint holds
    // the same bits whichever way the geometry came.
    for (T& r : s_.bonds.radius) r = T(B(r));
    for (T& l : s_.bonds.restLength) l = T(B(l));
  }
}

// The checkpoint's loads and histories replace what prime() computed at dt = 0. The gather of
// prime() also drifted the next step from its own forces: drop that drift, so the next step runs
// the stand-alone one (the same nextDrift) from the restored forces.
template <class T, class B>
void CudaBackend<T, B>::loadsRestored() {
  const ParticleArrays<T>& p = s_.particles;
  const BondArrays<T>& b = s_.bonds;
  if (s_.contacts.pair.size() != nl_.pairs.size() || s_.contacts.shear.size() != nl_.pairs.size())
    throw std::runtime_error("CUDA backend: restored contact history does not match the device list");
  f_.upload(p.force, stream_);
  t_.upload(p.torque, stream_);
  uploadAs(bShear_, b.shearForce, stream_);
  uploadAs(bBending_, b.bendingMoment, stream_);
  uploadAs(bTorsion_, b.torsionMoment, stream_);
  bStatus_.upload(b.status, stream_);
  wallShear_.upload(s_.wallShear, stream_);
  contactShear_.upload(s_.contacts.shear, stream_);
  nextValid_ = false;
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));  // pageable host memory
}

template <class T, class B>
void CudaBackend<T, B>::readBlock() {
  PBPM_CUDA_CHECK(cudaMemcpyAsync(hostBlock_, block(), sizeof(cuda::StepBlock), cudaMemcpyDeviceToHost, stream_));
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));
  ++syncs_;
}

template <class T, class B>
void CudaBackend<T, B>::prime(StepStats& out) {
  out.broken.clear();
  out.removed.clear();
  moveWalls(s_, setup_);
  out.neighboursRebuilt = setup_.contacts && rebuildRequested_;
  if (out.neighboursRebuilt) rebuild();
  block_.zero(stream_);  // both blocks
  blk_ = 0;
  forces(T(0), false);
  finish(out);
}

template <class T, class B>
void CudaBackend<T, B>::step(StepStats& out) {
  out.broken.clear();
  out.removed.clear();
  out.neighboursRebuilt = false;
  blk_ ^= 1;  // zeroed by the last step's final reduction
  if (!nextValid_) {
    // First step after an upload without prime(): the drift runs on its own and is measured here.
    cuda::NextDrift<T> drift = nextDrift();
    drift.track = drift.track && !rebuildRequested_;  // as the CPU: no list built yet to measure against
    cuda::launchDrift<T>(particles(), setup_.gravity, tables_.damping, drift, stream_);
    readBlock();
    nextDisp2Bits_ = hostBlock_->maxDisp2Bits;
    nextGrowthBits_ = hostBlock_->maxGrowthBits;
    nextLeaving_ = hostBlock_->leaving;
  }
  cur_ ^= 1;  // the drifted state (x at the new time, half-step velocities)
  s_.time += setup_.dt;
  ++s_.step;
  moveWalls(s_, setup_);
  if (setup_.domain.bounded() && nextLeaving_) removeLeaving(out);  // rare: particles left the domain
  double maxDisp2 = 0, maxGrowth = 0;
  std::memcpy(&maxDisp2, &nextDisp2Bits_, sizeof(double));
  std::memcpy(&maxGrowth, &nextGrowthBits_, sizeof(double));
  if (setup_.contacts && (rebuildRequested_ || nl_.stale(T(std::sqrt(maxDisp2)), T(maxGrowth)))) {
    rebuild();
    out.neighboursRebuilt = true;
  }
  forces(T(setup_.dt), true);
  finish(out);
}

// CpuBackend::removeLeaving on downloaded copies (rare: a particle left the domain).
template <class T, class B>
void CudaBackend<T, B>::removeLeaving(StepStats& out) {
  leaving_.download(hLeaving_, stream_);
  x_[cur_].download(hX_, stream_);
  bStatus_.download(hStatus_, stream_);
  const BondArrays<T>& b = s_.bonds;
  std::vector<std::uint32_t> idx;
  for (std::size_t k = 0; k < hLeaving_.size(); ++k) {
    if (!hLeaving_[k]) continue;
    idx.push_back(static_cast<std::uint32_t>(k));
    out.removed.push_back({s_.step, s_.time, static_cast<std::uint32_t>(k), vec3Cast<double>(hX_[k])});
    for (std::uint32_t e = setup_.bonds.start[k]; e < setup_.bonds.start[k + 1]; ++e) {
      const std::uint32_t bond = setup_.bonds.entry[e] >> 1;
      if (hStatus_[bond] != kBondIntact) continue;
      hStatus_[bond] = kBondParticleRemoved;
      const Vec3d mid = vec3Cast<double>(hX_[b.pair[bond].i] + hX_[b.pair[bond].j]) * 0.5;
      out.broken.push_back({s_.step, s_.time, bond, kBondParticleRemoved, mid});
    }
  }
  bStatus_.upload(hStatus_, stream_);
  removedIdx_.upload(idx, stream_);
  cuda::launchClearRemoved<T>(particles(), removedIdx_.data(), static_cast<std::uint32_t>(idx.size()), stream_);
  leaving_.zero(stream_);
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));  // idx and hStatus_ are pageable
  rebuildRequested_ = true;
}

template <class T, class B>
void CudaBackend<T, B>::rebuild() {
  prevPairs_.swap(nl_.pairs);
  prevShear_.swap(contactShear_);
  nl_.build(particles(), setup_.skin, stream_);
  const std::uint32_t m = nl_.pairCount();
  contactShear_.resize(m, 1.25);
  cuda::launchCarryHistory<T>(nl_.pairs.data(), contactShear_.data(), m, prevPairs_.data(), prevShear_.data(),
                              static_cast<std::uint32_t>(prevPairs_.size()), stream_);
  pForce_.resize(m, 1.25);
  pTorqueI_.resize(m, 1.25);
  pTorqueJ_.resize(m, 1.25);
  rebuildRequested_ = false;
}

// Bond loads, pair loads, gather + walls + second half kick (CpuBackend's bondLoads, pairLoads,
// gather).
template <class T, class B>
void CudaBackend<T, B>::forces(T dt, bool kick) {
  const cuda::ParticleView<T> p = particles();
  const cuda::TableView<T> tab = tables();
  const cuda::LoadView<B> bl{bLoad_.data()};
  cuda::launchBondLoads<T, B>(p, bonds(), bl, dBond_.data(), B(dt), events_.data(), block(), stream_);
  const cuda::PairView<T> c = pairs();
  if (setup_.contacts) cuda::launchPairLoads<T>(p, c, tab, dt, stream_);
  const cuda::WallSet<T> ws = walls();
  gatherPartial_.resize(std::size_t(cuda::kSumWall + 3 * ws.count) * cuda::gatherBlocks(p.n));
  cuda::launchGather<T, B>(p, {dBondStart_.data(), dBondEntry_.data()}, bl, c, setup_.contacts, ws, wallShear_.data(),
                        tab, setup_.gravity, dt, T(0.5 * setup_.dt), kick, nextDrift(),
                        gatherPartial_.data(), stream_);
  nextValid_ = true;
}

template <class T, class B>
void CudaBackend<T, B>::finish(StepStats& out) {
  const std::size_t walls = s_.walls.size();
  if (s_.particles.size() == 0) {  // no gather ran: this block's sums stay zero; zero the next one, copy
    PBPM_CUDA_CHECK(cudaMemsetAsync(block_.data() + (blk_ ^ 1), 0, sizeof(cuda::StepBlock), stream_));
    readBlock();
  } else {  // the gather's last block published the block into hostBlock_
    PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));
    ++syncs_;
  }
  const cuda::StepBlock& r = *hostBlock_;
  nextDisp2Bits_ = r.nextDisp2Bits;
  nextGrowthBits_ = r.nextGrowthBits;
  nextLeaving_ = r.nextLeaving;
  if (r.broken) {
    hostEvents_.resize(r.broken);
    PBPM_CUDA_CHECK(cudaMemcpyAsync(hostEvents_.data(), events_.data(), sizeof(cuda::DeviceBreak) * r.broken,
                                    cudaMemcpyDeviceToHost, stream_));
    PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));
    // The atomic counter hands out slots in any order; the CPU reports in bond order.
    std::sort(hostEvents_.begin(), hostEvents_.end(),
              [](const cuda::DeviceBreak& a, const cuda::DeviceBreak& b) { return a.bond < b.bond; });
    for (const cuda::DeviceBreak& e : hostEvents_)
      out.broken.push_back({s_.step, s_.time, e.bond, static_cast<std::uint8_t>(e.mode), e.position});
  }
  out.kineticEnergy = r.sums[cuda::kSumKinetic];
  out.rotationalEnergy = r.sums[cuda::kSumRotational];
  out.inputPower = r.sums[cuda::kSumPower];
  out.maxStepOverRadius = std::sqrt(r.sums[cuda::kSumMotion]) * setup_.dt;
  out.maxRotationPerStep = std::sqrt(r.sums[cuda::kSumSpin]) * setup_.dt;
  for (std::size_t w = 0; w < walls; ++w) {
    const double* f = r.sums + cuda::kSumWall + 3 * w;
    out.wallForce[w] = {f[0], f[1], f[2]};
    out.inputPower += std::fabs(dot(out.wallForce[w], setup_.wallVelocity[w]));
  }
}

template <class T, class B>
Energies CudaBackend<T, B>::energies() {
  const cuda::ParticleView<T> p = particles();
  const cuda::TableView<T> tab = tables();
  const std::size_t n = p.n, nb = s_.bonds.size();
  const cuda::PairView<T> c = pairs();
  scratch_.resize(std::max({3 * n, nb, std::size_t(c.n), std::size_t(1)}));
  double* out = energyOut_.data();
  cuda::launchParticleEnergy<T>(p, walls(), wallShear_.data(), tab, scratch_.data(), stream_);
  cuda::launchReduce(scratch_.data(), 3, p.n, -1, partial_.data(), out, stream_);
  cuda::launchBondEnergy<T, B>(p, bonds(), dBond_.data(), scratch_.data(), stream_);
  cuda::launchReduce(scratch_.data(), 1, static_cast<std::uint32_t>(nb), -1, partial_.data(), out + 3, stream_);
  if (setup_.contacts) {
    cuda::launchContactEnergy<T>(p, c, tab, scratch_.data(), stream_);
    cuda::launchReduce(scratch_.data(), 1, c.n, -1, partial_.data(), out + 4, stream_);
  } else {
    PBPM_CUDA_CHECK(cudaMemsetAsync(out + 4, 0, sizeof(double), stream_));
  }
  double e[5];
  PBPM_CUDA_CHECK(cudaMemcpyAsync(e, out, sizeof e, cudaMemcpyDeviceToHost, stream_));
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));
  return {e[0], e[1], e[3], e[2] + e[4]};
}

}  // namespace

template <class T>
std::unique_ptr<Backend<T>> makeCudaBackend(State<T>& state, const Scene& scene) {
  if constexpr (std::is_same_v<T, double>)
    if (scene.mixedPrecision) return std::make_unique<CudaBackend<double, float>>(state, scene);
  return std::make_unique<CudaBackend<T>>(state, scene);
}

template <class T>
CudaBackendInfo cudaBackendInfo(const Backend<T>& backend) {
  if (const auto* b = dynamic_cast<const CudaBackend<T>*>(&backend)) return b->info();
  if constexpr (std::is_same_v<T, double>)
    if (const auto* b = dynamic_cast<const CudaBackend<double, float>*>(&backend)) return b->info();
  return CudaBackendInfo{};
}

template std::unique_ptr<Backend<double>> makeCudaBackend<double>(State<double>&, const Scene&);
template std::unique_ptr<Backend<float>> makeCudaBackend<float>(State<float>&, const Scene&);
template CudaBackendInfo cudaBackendInfo<double>(const Backend<double>&);
template CudaBackendInfo cudaBackendInfo<float>(const Backend<float>&);

}  // namespace pbpm
