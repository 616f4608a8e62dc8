// The CUDA transport pass: device mirrors of TransportState and TransportPass::step as kernel
// launches on one stream (solver/cuda/transport.h; the CPU pass: solver/conversion/transport.cpp).
//
// One step:
//   1. conductanceKernel (one thread per bond): G_b of TransportPass::step's bond loop, the same
//      calls with the same arguments (0 for broken bonds);
//   2. particleKernel (one thread per particle): Q_int and sum G over the particle's bonds through
//      the CPU's particle -> bond incidence (bondIncidence(), in its order), conversionStep() and
//      transportStepLimit() as the CPU calls them; the new temperature goes into the second
//      temperature buffer (the pass reads only old temperatures), masses in place; each block
//      reduces its particles' flows (sums) and limits (min) in a fixed shared-memory tree;
//   3. finishKernel (one block): the blocks' partials in a fixed order, added to the running
//      balances on the device; the step's limit;
//   4. with shrinkage: shrinkParticlesKernel, shrinkBondsKernel (TransportPass::shrink());
//   5. one 8-byte copy of the limit into pinned memory and one stream synchronisation.
// Beside a CUDA mechanics backend (Backend::deviceGeometry) the coupled hand-over stays on the
// device too: pullKernels copy the positions and bond status in (for inputsChanged's upload),
// pushKernels write radii, bond radii and rest lengths out (for shrinkMechanics' loops and the
// backend's geometryChanged upload), rounded as those round; charOnsetKernel is markCharOnset().
// Every per-particle and per-bond operation is the CPU's, in the CPU's order; with FMA contraction
// off (-fmad=false) and the shared exp/expm1/cbrt of solver/models/hd_math.h the fields are the
// CPU's bit for bit. The balances are sums in another (fixed) order than TBB's: equal to rounding.
#include "solver/cuda/transport.h"

#include <cuda_runtime.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/backend_setup.h"
#include "solver/cuda/check.cuh"
#include "solver/cuda/cuda_backend.h"
#include "solver/cuda/device_array.cuh"
#include "solver/models/breakage.h"
#include "solver/models/conduction.h"
#include "solver/models/particle_conversion.h"
#include "solver/models/shrinkage.h"

namespace pbpm {
namespace {

using cuda::DeviceArray;

constexpr unsigned kThreads = 256;
// Reduced fields of a step: the six flows of ConversionFlows that the balances book (sums), then
// the limit (min).
constexpr int kHeatIn = 0, kSensible = 1, kLatent = 2, kReaction = 3, kEvaporated = 4, kVolatiles = 5;
constexpr int kBalances = 6, kLimit = 6, kFields = 7;
constexpr double kNoLimit = 1e300;  // the CPU's initial value of the min

// std::min(a, b) exactly (b < a ? b : a), so that NaN handling is the CPU's too.
__device__ inline double minOf(double a, double b) { return b < a ? b : a; }

// One entry of the incidence: the bond (entry >> 1 of BondIncidence) and the particle at its other
// end, resolved on the host once so that the gather does not read the bond's pair.
struct Incidence {
  std::uint32_t bond, other;
};

struct ParticleView {
  const double* temperature;  // T^n
  double* nextTemperature;    // T^{n+1}
  double *moisture, *biomass, *charMass, *porosity, *radius, *externalArea;
  const double *mass0, *moisture0, *biomass0, *radius0, *area0;
  std::uint32_t n;
};

struct BondView {
  const ParticlePair* pair;
  const std::uint8_t* intact;
  const double *radius0, *length0;
  double *radius, *length;
  double* conductance;
  std::uint32_t m;
};

__global__ void conductanceKernel(BondView b, const double* biomass, const double* charMass, const Vec3d* position,
                                  bool mechanics, SpeciesParams species) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.m) return;
  if (!b.intact[k]) {
    b.conductance[k] = 0.0;
    return;
  }
  const ParticlePair q = b.pair[k];
  const double distance = mechanics ? norm(position[q.j] - position[q.i]) : b.length[k];
  b.conductance[k] = bondConductance(particleConductivity(species, biomass[q.i], charMass[q.i]),
                                     particleConductivity(species, biomass[q.j], charMass[q.j]), b.radius[k],
                                     distance);
}

// Fixed-shape tree over the block's threads (sums, min for kLimit); thread 0 ends with the result.
__device__ inline void blockReduce(double (&sh)[kFields][kThreads], double (&v)[kFields]) {
  const unsigned t = threadIdx.x;
  for (int f = 0; f < kFields; ++f) sh[f][t] = v[f];
  for (unsigned s = kThreads / 2; s > 0; s >>= 1) {
    __syncthreads();
    if (t < s) {
      for (int f = 0; f < kBalances; ++f) sh[f][t] += sh[f][t + s];
      sh[kLimit][t] = minOf(sh[kLimit][t], sh[kLimit][t + s]);
    }
  }
  __syncthreads();
  for (int f = 0; f < kFields; ++f) v[f] = sh[f][0];
}

__global__ void __launch_bounds__(kThreads)
    particleKernel(ParticleView p, const std::uint32_t* start, const Incidence* incidence, const double* conductance,
                   ConversionLaws laws, double dt, double* partial) {
  __shared__ double sh[kFields][kThreads];
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  double v[kFields] = {0, 0, 0, 0, 0, 0, kNoLimit};
  if (k < p.n) {
    const double T = p.temperature[k];
    double q = 0, g = 0;
    const std::uint32_t end = start[k + 1];
    for (std::uint32_t e = start[k]; e < end; ++e) {
      const Incidence in = incidence[e];
      const double G = conductance[in.bond];
      q += bondHeatFlow(G, T, p.temperature[in.other]);
      g += G;
    }
    const double moisture = p.moisture[k], biomass = p.biomass[k], charMass = p.charMass[k];
    const double area = p.externalArea[k];
    ConversionFlows f;
    const ParticleThermo out = conversionStep(laws, {T, moisture, biomass, charMass}, area, q, dt, f);
    v[kLimit] = minOf(kNoLimit, transportStepLimit(f.heatCapacity, g, area, f.htc));
    p.nextTemperature[k] = out.temperature;
    p.moisture[k] = out.moisture;
    p.biomass[k] = out.biomass;
    p.charMass[k] = out.charMass;
    v[kHeatIn] = f.heatIn;
    v[kSensible] = f.sensible;
    v[kLatent] = f.latent;
    v[kReaction] = f.reaction;
    v[kEvaporated] = f.evaporated;
    v[kVolatiles] = f.volatiles;
  }
  blockReduce(sh, v);
  if (threadIdx.x == 0)
    for (int f = 0; f < kFields; ++f) partial[std::size_t(f) * gridDim.x + blockIdx.x] = v[f];
}

// One block: thread t takes blocks t, t + kThreads, ... in order, then the tree. Adds the step's
// sums to the running balances and writes the step's limit.
__global__ void __launch_bounds__(kThreads)
    finishKernel(const double* partial, unsigned blocks, double* balances, double* limit) {
  __shared__ double sh[kFields][kThreads];
  double v[kFields] = {0, 0, 0, 0, 0, 0, kNoLimit};
  for (unsigned b = threadIdx.x; b < blocks; b += kThreads) {
    for (int f = 0; f < kBalances; ++f) v[f] += partial[std::size_t(f) * blocks + b];
    v[kLimit] = minOf(v[kLimit], partial[std::size_t(kLimit) * blocks + b]);
  }
  blockReduce(sh, v);
  if (threadIdx.x == 0) {
    for (int f = 0; f < kBalances; ++f) balances[f] += v[f];
    *limit = v[kLimit];
  }
}

__global__ void shrinkParticlesKernel(ParticleView p, ShrinkageParams shrink) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= p.n) return;
  const double moisture = p.moisture[k], biomass = p.biomass[k], radius0 = p.radius0[k], mass0 = p.mass0[k];
  const double mass = moisture + biomass + p.charMass[k];
  const double phi = particlePorosity(shrink, mass0, p.moisture0[k], p.biomass0[k], moisture, biomass);
  const double r = shrunkRadius(shrink, radius0, mass0, mass, phi);
  p.porosity[k] = phi;
  p.externalArea[k] = p.area0[k] * (r / radius0) * (r / radius0);
  p.radius[k] = r;
}

__global__ void shrinkBondsKernel(BondView b, const double* radius, const double* radius0) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.m) return;
  const ParticlePair q = b.pair[k];
  const double f = bondShrinkFactor(radius[q.i], radius[q.j], radius0[q.i], radius0[q.j]);
  b.radius[k] = b.radius0[k] * f;
  b.length[k] = b.length0[k] * f;
}

__global__ void charOnsetKernel(const double* moisture, const double* biomass, const double* charMass, double* onset,
                                double time, std::uint32_t n) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < n && !(onset[k] >= 0) && charOnsetReached(moisture[k], biomass[k], charMass[k])) onset[k] = time;
}

// The mechanics' positions (Vec3<P>) and bond status into the transport's inputs, as the host path
// converts them (vec3Cast<double>, status == kBondIntact).
template <class P>
__global__ void pullPositionsKernel(const Vec3<P>* x, Vec3d* position, std::uint32_t n) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < n) position[k] = vec3Cast<double>(x[k]);
}

__global__ void pullStatusKernel(const std::uint8_t* status, std::uint8_t* intact, std::uint32_t m) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < m) intact[k] = status[k] == kBondIntact;
}

// CoupledTransport::shrinkMechanics on the device: the host path rounds to the mechanics' particle
// type P and then uploads to the bond type Q (uploadAs).
template <class P>
__global__ void pushRadiiKernel(const double* radius, P* out, std::uint32_t n) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < n) out[k] = P(radius[k]);
}

template <class P, class Q>
__global__ void pushBondsKernel(const double* bondRadius, const double* bondLength, const double* bondLength0,
                                const double* restLength0, Q* radius, Q* rest, std::uint32_t m) {
  const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= m) return;
  const double s = bondLength[k] / bondLength0[k];  // Eq. 36's factor
  radius[k] = Q(P(bondRadius[k]));
  rest[k] = Q(P(restLength0[k] * s));
}

class CudaTransport final : public TransportStepper {
public:
  CudaTransport(TransportState& state, const Scene& scene);
  ~CudaTransport() override;
  CudaTransport(const CudaTransport&) = delete;
  CudaTransport& operator=(const CudaTransport&) = delete;

  const char* name() const override { return "cuda"; }
  double step(double dt) override;
  void syncToHost() override;
  void stateChanged() override;
  void inputsChanged() override;
  bool pullGeometry(const DeviceGeometry& g) override;
  void pushGeometry(const DeviceGeometry& g, const std::vector<double>& restLength0) override;
  void markCharOnset() override;
  void syncParticlesToHost() override;

  std::uint64_t syncs() const { return syncs_; }

private:
  void upload();
  void downloadParticles();
  void uploadInputs();
  void release() noexcept;
  ParticleView particles() {
    return {temperature_[cur_].data(), temperature_[cur_ ^ 1].data(), moisture_.data(), biomass_.data(),
            charMass_.data(),          porosity_.data(),              radius_.data(),   externalArea_.data(),
            mass0_.data(),             moisture0_.data(),             biomass0_.data(), radius0_.data(),
            area0_.data(),             static_cast<std::uint32_t>(s_.size())};
  }
  BondView bonds() {
    return {pair_.data(),       intact_.data(),     bondRadius0_.data(), bondLength0_.data(),
            bondRadius_.data(), bondLength_.data(), conductance_.data(), static_cast<std::uint32_t>(s_.bonds())};
  }

  TransportState& s_;
  ConversionLaws laws_;
  ShrinkageParams shrink_;
  bool shrinkage_, mechanics_;

  cudaStream_t stream_ = nullptr;
  double* hostLimit_ = nullptr;  // pinned: the step's limit
  std::uint64_t syncs_ = 0;
  int cur_ = 0;              // temperature_[cur_] holds T^n
  bool hostCurrent_ = true;  // the host state equals the device's (after an upload or syncToHost)
  bool particlesCurrent_ = true;  // the host's particle fields and balances equal the device's
  bool devicePulled_ = false;     // positions and bondIntact came from the device (pullGeometry): the host's are stale

  DeviceArray<double> temperature_[2];
  DeviceArray<double> moisture_, biomass_, charMass_, porosity_, radius_, externalArea_;
  DeviceArray<double> mass0_, moisture0_, biomass0_, radius0_, area0_;
  DeviceArray<Vec3d> position_;
  DeviceArray<ParticlePair> pair_;
  DeviceArray<double> bondRadius0_, bondLength0_, bondRadius_, bondLength_, conductance_;
  DeviceArray<std::uint8_t> intact_;
  DeviceArray<std::uint32_t> start_;
  DeviceArray<Incidence> incidence_;
  DeviceArray<double> partial_, balances_, limit_;
  DeviceArray<double> charOnset_, restLength0_;
};

CudaTransport::CudaTransport(TransportState& state, const Scene& scene)
    : s_(state),
      laws_(transportLaws(scene)),
      shrink_(scene.thermal.shrink),
      shrinkage_(scene.thermal.shrinkage),
      mechanics_(scene.thermal.mechanics) {
  if (!cudaAvailable()) throw std::runtime_error("CUDA transport: no CUDA device available");
  const std::size_t n = s_.size(), m = s_.bonds();
  if (n >= 0xffffffffu || m >= 0x7fffffffu) throw std::runtime_error("CUDA transport: too many particles or bonds");
  try {
    PBPM_CUDA_CHECK(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking));
    PBPM_CUDA_CHECK(cudaHostAlloc(reinterpret_cast<void**>(&hostLimit_), sizeof(double), cudaHostAllocDefault));
    // The CPU pass's gather order (built once, as TransportPass does), with the other end resolved.
    const BondIncidence inc = bondIncidence(s_.pair, n);
    std::vector<Incidence> entries(inc.entry.size());
    for (std::size_t e = 0; e < entries.size(); ++e) {
      const std::uint32_t b = inc.entry[e] >> 1;
      entries[e] = {b, (inc.entry[e] & 1u) ? s_.pair[b].i : s_.pair[b].j};
    }
    start_.upload(inc.start, stream_);
    incidence_.upload(entries, stream_);
    conductance_.resize(m);
    partial_.resize(std::size_t(kFields) * cuda::blocksFor(n, kThreads));
    limit_.resize(1);
    upload();  // synchronises: `entries` and inc may go
  } catch (...) {
    release();
    throw;
  }
}

void CudaTransport::release() noexcept {
  if (stream_) cudaStreamSynchronize(stream_);
  if (hostLimit_) cudaFreeHost(hostLimit_);
  if (stream_) cudaStreamDestroy(stream_);
  hostLimit_ = nullptr;
  stream_ = nullptr;
}

CudaTransport::~CudaTransport() { release(); }

void CudaTransport::upload() {
  if (s_.charOnset.size() != s_.size()) s_.charOnset.assign(s_.size(), -1.0);  // as markCharOnset() starts
  const TransportState& s = s_;
  const std::size_t n = s.size(), m = s.bonds();
  const auto checkSize = [](std::size_t got, std::size_t want, const char* what) {
    if (got != want) throw std::runtime_error(std::string("CUDA transport: TransportState::") + what + " has the wrong size");
  };
  for (const auto* v : {&s.moisture, &s.biomass, &s.charMass, &s.porosity, &s.radius, &s.externalArea, &s.mass0,
                        &s.moisture0, &s.biomass0, &s.radius0, &s.area0})
    checkSize(v->size(), n, "particle field");
  for (const auto* v : {&s.bondRadius0, &s.bondLength0, &s.bondRadius, &s.bondLength}) checkSize(v->size(), m, "bond field");
  checkSize(s.bondIntact.size(), m, "bondIntact");
  if (mechanics_) checkSize(s.position.size(), n, "position");
  temperature_[cur_].upload(s.temperature, stream_);
  temperature_[cur_ ^ 1].resize(n);
  moisture_.upload(s.moisture, stream_);
  biomass_.upload(s.biomass, stream_);
  charMass_.upload(s.charMass, stream_);
  porosity_.upload(s.porosity, stream_);
  radius_.upload(s.radius, stream_);
  externalArea_.upload(s.externalArea, stream_);
  mass0_.upload(s.mass0, stream_);
  moisture0_.upload(s.moisture0, stream_);
  biomass0_.upload(s.biomass0, stream_);
  radius0_.upload(s.radius0, stream_);
  area0_.upload(s.area0, stream_);
  charOnset_.upload(s.charOnset, stream_);
  if (mechanics_) position_.upload(s.position, stream_);  // the distance of a bond (the mechanics moves them)
  pair_.upload(s.pair, stream_);
  bondRadius0_.upload(s.bondRadius0, stream_);
  bondLength0_.upload(s.bondLength0, stream_);
  bondRadius_.upload(s.bondRadius, stream_);
  bondLength_.upload(s.bondLength, stream_);
  intact_.upload(s.bondIntact, stream_);
  const std::vector<double> balances{s.heatIn, s.sensible, s.latent, s.reaction, s.evaporated, s.volatiles};
  balances_.upload(balances, stream_);
  // The uploads read pageable host memory; finish them before the host may change it.
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));
  hostCurrent_ = particlesCurrent_ = true;
  devicePulled_ = false;
}

// The fields that only the host writes: positions (the mechanics), bondIntact (breakage) and the
// reference values.
void CudaTransport::uploadInputs() {
  const TransportState& s = s_;
  if (s.bondIntact.size() != s.bonds() || s.area0.size() != s.size() || (mechanics_ && s.position.size() != s.size()))
    throw std::runtime_error("CUDA transport: TransportState field of the wrong size");
  if (!devicePulled_) {  // else the device's positions and bondIntact are the newer ones
    if (mechanics_) position_.upload(s.position, stream_);
    intact_.upload(s.bondIntact, stream_);
  }
  area0_.upload(s.area0, stream_);
  mass0_.upload(s.mass0, stream_);
  moisture0_.upload(s.moisture0, stream_);
  biomass0_.upload(s.biomass0, stream_);
  radius0_.upload(s.radius0, stream_);
  bondRadius0_.upload(s.bondRadius0, stream_);
  bondLength0_.upload(s.bondLength0, stream_);
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));
}

// After syncToHost() (host state current) the host may have edited anything: upload it all.
// Otherwise the host copies of what the steps write (temperatures, masses, porosity, radii, areas,
// bond radii and lengths, balances) are stale and stay unread: only the host-written fields go up.
// This is what a coupled driver needs every transport step (new positions and broken bonds without
// a download); an area update downloads first, edits, and then uploads everything.
void CudaTransport::stateChanged() {
  if (hostCurrent_)
    upload();
  else
    uploadInputs();
}

void CudaTransport::inputsChanged() {
  const TransportState& s = s_;
  if (s.bondIntact.size() != s.bonds() || (mechanics_ && s.position.size() != s.size()))
    throw std::runtime_error("CUDA transport: TransportState field of the wrong size");
  if (mechanics_) position_.upload(s.position, stream_);
  intact_.upload(s.bondIntact, stream_);
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));  // pageable host memory
  devicePulled_ = false;
}

bool CudaTransport::pullGeometry(const DeviceGeometry& g) {
  const std::uint32_t n = static_cast<std::uint32_t>(s_.size()), m = static_cast<std::uint32_t>(s_.bonds());
  if (g.particles != n || g.bonds != m || !g.position || !g.bondStatus) return false;
  if (mechanics_ && n) {
    if (g.particleDouble)
      pullPositionsKernel<<<cuda::blocksFor(n, kThreads), kThreads, 0, stream_>>>(
          static_cast<const Vec3<double>*>(g.position), position_.data(), n);
    else
      pullPositionsKernel<<<cuda::blocksFor(n, kThreads), kThreads, 0, stream_>>>(
          static_cast<const Vec3<float>*>(g.position), position_.data(), n);
    PBPM_CUDA_LAUNCHED();
  }
  if (m) {
    pullStatusKernel<<<cuda::blocksFor(m, kThreads), kThreads, 0, stream_>>>(g.bondStatus, intact_.data(), m);
    PBPM_CUDA_LAUNCHED();
  }
  // No synchronisation: step() runs on this stream, and the mechanics waits for pushGeometry's.
  devicePulled_ = true;
  hostCurrent_ = false;
  return true;
}

template <class P, class Q>
void launchPushBonds(const DeviceGeometry& g, const double* bondRadius, const double* bondLength,
                     const double* bondLength0, const double* restLength0, std::uint32_t m, cudaStream_t stream) {
  pushBondsKernel<P, Q><<<cuda::blocksFor(m, kThreads), kThreads, 0, stream>>>(
      bondRadius, bondLength, bondLength0, restLength0, static_cast<Q*>(g.bondRadius), static_cast<Q*>(g.bondRest), m);
  PBPM_CUDA_LAUNCHED();
}

void CudaTransport::pushGeometry(const DeviceGeometry& g, const std::vector<double>& restLength0) {
  const std::uint32_t n = static_cast<std::uint32_t>(s_.size()), m = static_cast<std::uint32_t>(s_.bonds());
  if (g.particles != n || g.bonds != m || restLength0.size() != m)
    throw std::runtime_error("CUDA transport: pushGeometry's arrays do not match the transport state");
  if (restLength0_.size() != m) restLength0_.upload(restLength0, stream_);  // once: l_b0 does not change
  if (n) {
    if (g.particleDouble)
      pushRadiiKernel<<<cuda::blocksFor(n, kThreads), kThreads, 0, stream_>>>(radius_.data(),
                                                                             static_cast<double*>(g.radius), n);
    else
      pushRadiiKernel<<<cuda::blocksFor(n, kThreads), kThreads, 0, stream_>>>(radius_.data(),
                                                                             static_cast<float*>(g.radius), n);
    PBPM_CUDA_LAUNCHED();
  }
  if (m) {
    const double *r = bondRadius_.data(), *l = bondLength_.data(), *l0 = bondLength0_.data(), *r0 = restLength0_.data();
    if (g.particleDouble && g.bondDouble) launchPushBonds<double, double>(g, r, l, l0, r0, m, stream_);
    else if (g.particleDouble) launchPushBonds<double, float>(g, r, l, l0, r0, m, stream_);
    else if (g.bondDouble) launchPushBonds<float, double>(g, r, l, l0, r0, m, stream_);
    else launchPushBonds<float, float>(g, r, l, l0, r0, m, stream_);
  }
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));  // the mechanics' stream reads them next
}

void CudaTransport::markCharOnset() {
  const std::uint32_t n = static_cast<std::uint32_t>(s_.size());
  if (!n) return;
  charOnsetKernel<<<cuda::blocksFor(n, kThreads), kThreads, 0, stream_>>>(moisture_.data(), biomass_.data(),
                                                                         charMass_.data(), charOnset_.data(), s_.time, n);
  PBPM_CUDA_LAUNCHED();
  hostCurrent_ = particlesCurrent_ = false;
}

double CudaTransport::step(double dt) {
  hostCurrent_ = particlesCurrent_ = false;  // from the first launch on (a failed launch must not leave the host "current")
  const std::uint32_t n = static_cast<std::uint32_t>(s_.size()), m = static_cast<std::uint32_t>(s_.bonds());
  const unsigned particleBlocks = cuda::blocksFor(n, kThreads), bondBlocks = cuda::blocksFor(m, kThreads);
  const ParticleView p = particles();
  const BondView b = bonds();
  if (m) {
    conductanceKernel<<<bondBlocks, kThreads, 0, stream_>>>(b, biomass_.data(), charMass_.data(), position_.data(),
                                                             mechanics_, laws_.species);
    PBPM_CUDA_LAUNCHED();
  }
  if (n) {
    particleKernel<<<particleBlocks, kThreads, 0, stream_>>>(p, start_.data(), incidence_.data(), conductance_.data(),
                                                             laws_, dt, partial_.data());
    PBPM_CUDA_LAUNCHED();
  }
  finishKernel<<<1, kThreads, 0, stream_>>>(partial_.data(), particleBlocks, balances_.data(), limit_.data());
  PBPM_CUDA_LAUNCHED();
  cur_ ^= 1;  // T^{n+1} is current (TransportPass swaps its buffers here too)
  if (shrinkage_) {
    const ParticleView q = particles();
    if (n) {
      shrinkParticlesKernel<<<particleBlocks, kThreads, 0, stream_>>>(q, shrink_);
      PBPM_CUDA_LAUNCHED();
    }
    if (m) {
      shrinkBondsKernel<<<bondBlocks, kThreads, 0, stream_>>>(b, radius_.data(), radius0_.data());
      PBPM_CUDA_LAUNCHED();
    }
  }
  PBPM_CUDA_CHECK(cudaMemcpyAsync(hostLimit_, limit_.data(), sizeof(double), cudaMemcpyDeviceToHost, stream_));
  PBPM_CUDA_CHECK(cudaStreamSynchronize(stream_));
  ++syncs_;
  s_.time += dt;
  ++s_.step;
  return *hostLimit_;
}

void CudaTransport::syncToHost() {
  if (hostCurrent_) return;  // nothing ran on the device since the last upload or download
  TransportState& s = s_;
  downloadParticles();
  bondRadius_.download(s.bondRadius, stream_);
  bondLength_.download(s.bondLength, stream_);
  if (devicePulled_) {
    if (mechanics_) position_.download(s.position, stream_);
    intact_.download(s.bondIntact, stream_);
    devicePulled_ = false;
  }
  hostCurrent_ = true;
}

void CudaTransport::syncParticlesToHost() {
  if (!hostCurrent_) downloadParticles();
}

void CudaTransport::downloadParticles() {
  if (particlesCurrent_) return;
  TransportState& s = s_;
  temperature_[cur_].download(s.temperature, stream_);
  moisture_.download(s.moisture, stream_);
  biomass_.download(s.biomass, stream_);
  charMass_.download(s.charMass, stream_);
  porosity_.download(s.porosity, stream_);
  radius_.download(s.radius, stream_);
  externalArea_.download(s.externalArea, stream_);
  charOnset_.download(s.charOnset, stream_);
  std::vector<double> balances;
  balances_.download(balances, stream_);
  s.heatIn = balances[kHeatIn];
  s.sensible = balances[kSensible];
  s.latent = balances[kLatent];
  s.reaction = balances[kReaction];
  s.evaporated = balances[kEvaporated];
  s.volatiles = balances[kVolatiles];
  particlesCurrent_ = true;
}

}  // namespace

std::unique_ptr<TransportStepper> makeCudaTransport(TransportState& state, const Scene& scene) {
  return std::make_unique<CudaTransport>(state, scene);
}

std::uint64_t cudaTransportSyncs(const TransportStepper& stepper) {
  const auto* t = dynamic_cast<const CudaTransport*>(&stepper);
  return t ? t->syncs() : 0;
}

}  // namespace pbpm
