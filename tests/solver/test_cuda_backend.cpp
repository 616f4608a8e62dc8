// CPU vs GPU (tier 2 of STYLE.md, lesson 9): the same scene on CpuBackend and on the CUDA backend.
// Both call the same PBPM_HD laws in the same order and gather in the same CSR order, and the CUDA
// build has FMA contraction off, so double forces agree to rounding (the measured difference is
// expected to be exactly 0; the bound is 1e-12 relative). Tolerances (docs/solver-gpu.md):
//   forces after prime(), double:           |dF| <= 1e-12 max|F| (same for torques)
//   positions after 200 steps, double:      |dx| <= 1e-9 R
//   float GPU vs double CPU after 200 steps: |dx| <= 1e-4 R
//   float GPU vs float CPU:                  |dx| <= 1e-6 R (same operations in float)
//   reductions (energies, wall forces):      1e-10 relative (summation order differs)
//   break and removal events:                identical (step, bond, mode)
// Label gpu; every test skips itself without a CUDA device, so CI passes without one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>

#include "scenes.h"
#include "solver/cpu/cpu_backend.h"
#include "solver/cuda/cuda_backend.h"
#include "solver/params.h"
#include "solver/simulation.h"
#include "solver/state.h"
#include "solver/timestep_estimate.h"
#include "same_bytes.h"

namespace pbpm {
namespace {

#define SKIP_WITHOUT_GPU() \
  if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device"

// A jittered, slightly compressed simple cubic block (spacing 1.98 R: neighbours overlap, so
// contacts act from the first step), face + edge bonds, random motion, a wall under it moving up.
// skin = 0.02 R and velocities such that 200 steps move ~4 skins: the neighbour list is rebuilt.
Scene randomScene(int nx, int ny, int nz, unsigned seed, double speedInSkins = 4.0) {
  Scene s = test::baseScene(1e-9);
  const double r = test::kRadius, a = 1.98 * r;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        s.particles.push_back(test::particle({i * a + 0.02 * a * u(rng), j * a + 0.02 * a * u(rng), k * a + 0.02 * a * u(rng)},
                                             {}, r * (1.0 + 0.05 * u(rng))));
  for (std::uint32_t p = 0; p < s.particles.size(); ++p)
    for (std::uint32_t q = p + 1; q < s.particles.size(); ++q) {
      const double d = norm(s.particles[q].position - s.particles[p].position);
      if (d < 1.5 * a && u(rng) > -0.6) s.bonds.push_back(BondSpec{p, q, 0.4 * r, 0.0, 0});
    }
  s.contacts.skin = 0.02 * r;
  WallSpec floor;
  floor.name = "floor";
  floor.point = {0, 0, -0.99 * r};
  floor.normal = {0, 0, 1};
  floor.velocity = {0, 0, 0.05};
  s.walls.push_back(floor);
  s.gravity = {0, 0, -9.81};
  // Time step: 0.5 of the critical estimate; velocities from it.
  State<double> st = makeState<double>(s);
  const double critical = estimateTimestep(st, makeModelTables<double>(s), s).critical;
  s.timestep.dt = 0.5 * critical;
  s.timestep.allowAboveCritical = true;
  const double v = speedInSkins * s.contacts.skin / (200 * s.timestep.dt);
  test::randomize(s, v, v / r, seed + 1);
  return s;
}

// The two backends on their own copies of one scene.
template <class T>
struct Pair {
  Scene scene;
  State<double> cpuState;
  State<T> gpuState;
  std::unique_ptr<CpuBackend<double>> cpu;
  std::unique_ptr<Backend<T>> gpu;
  StepStats cpuStats, gpuStats;

  explicit Pair(const Scene& s)
      : scene(s), cpuState(makeState<double>(s)), gpuState(makeState<T>(s)) {
    cpu = std::make_unique<CpuBackend<double>>(cpuState, makeModelTables<double>(s), s);
    gpu = makeCudaBackend<T>(gpuState, s);
  }
};

double maxNorm(const std::vector<Vec3d>& v) {
  double m = 0;
  for (const Vec3d& x : v) m = std::max(m, norm(x));
  return m;
}

template <class T>
double maxDiff(const std::vector<Vec3<T>>& a, const std::vector<Vec3d>& b) {
  double m = 0;
  for (std::size_t k = 0; k < b.size(); ++k) m = std::max(m, norm(vec3Cast<double>(a[k]) - b[k]));
  return m;
}

void expectSameEvents(const StepStats& c, const StepStats& g, std::uint64_t step) {
  ASSERT_EQ(c.broken.size(), g.broken.size()) << "step " << step;
  for (std::size_t e = 0; e < c.broken.size(); ++e) {
    EXPECT_EQ(c.broken[e].bond, g.broken[e].bond) << "step " << step;
    EXPECT_EQ(c.broken[e].mode, g.broken[e].mode) << "step " << step;
    EXPECT_EQ(c.broken[e].step, g.broken[e].step);
  }
  ASSERT_EQ(c.removed.size(), g.removed.size()) << "step " << step;
  for (std::size_t e = 0; e < c.removed.size(); ++e) EXPECT_EQ(c.removed[e].particle, g.removed[e].particle);
  EXPECT_EQ(c.neighboursRebuilt, g.neighboursRebuilt) << "step " << step;
}

void expectNearRel(double a, double b, double rel, const char* what) {
  EXPECT_LE(std::fabs(a - b), rel * std::max(std::fabs(a), std::fabs(b)) + 1e-300) << what << ": " << a << " vs " << b;
}

TEST(CudaBackend, PrimeForcesMatchCpuInDouble) {
  SKIP_WITHOUT_GPU();
  Pair<double> p(randomScene(14, 14, 14, 7));
  p.cpu->prime(p.cpuStats);
  p.gpu->prime(p.gpuStats);
  p.gpu->syncToHost();
  const double fScale = maxNorm(p.cpuState.particles.force), tScale = maxNorm(p.cpuState.particles.torque);
  ASSERT_GT(fScale, 0);
  const double df = maxDiff(p.gpuState.particles.force, p.cpuState.particles.force);
  const double dt = maxDiff(p.gpuState.particles.torque, p.cpuState.particles.torque);
  std::printf("prime: %zu particles, %zu bonds, %zu pairs; max |dF|/max|F| = %.3g, |dM|/max|M| = %.3g\n",
              p.cpuState.particles.size(), p.cpuState.bonds.size(), p.cpuState.contacts.size(), df / fScale,
              dt / tScale);
  EXPECT_LE(df, 1e-12 * fScale);
  EXPECT_LE(dt, 1e-12 * tScale);
  // The neighbour lists are the same list.
  ASSERT_EQ(p.gpuState.contacts.pair.size(), p.cpuState.contacts.pair.size());
  EXPECT_TRUE(std::equal(p.gpuState.contacts.pair.begin(), p.gpuState.contacts.pair.end(),
                         p.cpuState.contacts.pair.begin()));
  expectNearRel(p.gpuStats.kineticEnergy, p.cpuStats.kineticEnergy, 1e-10, "kinetic energy");
  expectNearRel(p.gpuStats.wallForce[0].z, p.cpuStats.wallForce[0].z, 1e-10, "wall force");
  const Energies ec = p.cpu->energies(), eg = p.gpu->energies();
  expectNearRel(eg.bond, ec.bond, 1e-10, "bond energy");
  expectNearRel(eg.contact, ec.contact, 1e-10, "contact energy");
  expectNearRel(eg.translational, ec.translational, 1e-10, "translational energy");
}

TEST(CudaBackend, TrajectoryMatchesCpuInDoubleWithRebuilds) {
  SKIP_WITHOUT_GPU();
  Pair<double> p(randomScene(14, 14, 14, 11));
  p.cpu->prime(p.cpuStats);
  p.gpu->prime(p.gpuStats);
  int rebuilds = 0;
  for (int s = 0; s < 200; ++s) {
    p.cpu->step(p.cpuStats);
    p.gpu->step(p.gpuStats);
    rebuilds += p.cpuStats.neighboursRebuilt;
    expectSameEvents(p.cpuStats, p.gpuStats, p.cpuState.step);
    expectNearRel(p.gpuStats.kineticEnergy, p.cpuStats.kineticEnergy, 1e-10, "kinetic energy");
    // the watches' maxima: the same values (a max is exact in any order)
    expectNearRel(p.gpuStats.maxRotationPerStep, p.cpuStats.maxRotationPerStep, 1e-12, "rotation per step");
    expectNearRel(p.gpuStats.maxStepOverRadius, p.cpuStats.maxStepOverRadius, 1e-12, "step over radius");
  }
  EXPECT_GT(p.cpuStats.maxRotationPerStep, 0.0);
  p.gpu->syncToHost();
  const double r = test::kRadius;
  const double dx = maxDiff(p.gpuState.particles.position, p.cpuState.particles.position);
  const double dv = maxDiff(p.gpuState.particles.velocity, p.cpuState.particles.velocity);
  std::printf("200 steps: %d rebuilds (gpu %llu builds), max |dx|/R = %.3g, max |dv| = %.3g m/s\n", rebuilds,
              (unsigned long long)cudaBackendInfo(*p.gpu).neighbourBuilds, dx / r, dv);
  EXPECT_GT(rebuilds, 0) << "the scene should move enough to rebuild the neighbour list";
  EXPECT_EQ(cudaBackendInfo(*p.gpu).neighbourBuilds, p.cpu->neighbours().builds());
  EXPECT_LE(dx, 1e-9 * r);
  EXPECT_EQ(p.gpuState.step, p.cpuState.step);
  ASSERT_EQ(p.gpuState.contacts.size(), p.cpuState.contacts.size());
  EXPECT_LE(maxDiff(p.gpuState.contacts.shear, p.cpuState.contacts.shear), 1e-9 * r);
  EXPECT_LE(maxDiff(p.gpuState.bonds.shearForce, p.cpuState.bonds.shearForce),
            1e-9 * std::max(1e-30, maxNorm(p.cpuState.bonds.shearForce)));
  const Energies ec = p.cpu->energies(), eg = p.gpu->energies();
  expectNearRel(eg.total(), ec.total(), 1e-9, "total energy");
}

// The first step after an upload without prime() runs the drift as its own kernel (the gather has
// not made the next drift yet): the CPU's step on the same zero initial forces.
TEST(CudaBackend, StepWithoutPrimeRunsTheStandAloneDrift) {
  SKIP_WITHOUT_GPU();
  Pair<double> p(randomScene(8, 8, 8, 17));
  for (int s = 0; s < 20; ++s) {
    p.cpu->step(p.cpuStats);
    p.gpu->step(p.gpuStats);
    expectSameEvents(p.cpuStats, p.gpuStats, p.cpuState.step);
  }
  p.gpu->syncToHost();
  EXPECT_LE(maxDiff(p.gpuState.particles.position, p.cpuState.particles.position), 1e-9 * test::kRadius);
  EXPECT_LE(maxDiff(p.gpuState.particles.velocity, p.cpuState.particles.velocity),
            1e-9 * std::max(1e-30, maxNorm(p.cpuState.particles.velocity)));
}

TEST(CudaBackend, FloatBackendAgreesWithinItsTolerance) {
  SKIP_WITHOUT_GPU();
  const Scene scene = randomScene(12, 12, 12, 5);
  Pair<float> p(scene);
  State<float> cpuFloatState = makeState<float>(scene);
  CpuBackend<float> cpuFloat(cpuFloatState, makeModelTables<float>(scene), scene);
  StepStats fs;
  p.cpu->prime(p.cpuStats);
  p.gpu->prime(p.gpuStats);
  cpuFloat.prime(fs);
  for (int s = 0; s < 200; ++s) {
    p.cpu->step(p.cpuStats);
    p.gpu->step(p.gpuStats);
    cpuFloat.step(fs);
  }
  p.gpu->syncToHost();
  const double r = test::kRadius;
  const double dxDouble = maxDiff(p.gpuState.particles.position, p.cpuState.particles.position);
  double dxFloat = 0;
  for (std::size_t k = 0; k < cpuFloatState.particles.size(); ++k)
    dxFloat = std::max(dxFloat, double(norm(p.gpuState.particles.position[k] - cpuFloatState.particles.position[k])));
  std::printf("float, 200 steps: max |dx|/R vs double CPU = %.3g, vs float CPU = %.3g\n", dxDouble / r, dxFloat / r);
  EXPECT_LE(dxDouble, 1e-4 * r);
  EXPECT_LE(dxFloat, 1e-6 * r);
}

// A bar pulled apart by its prescribed end layers: bonds break; the events must be identical.
// Some particles are flung out of a bounded domain: removal events identical as well.
TEST(CudaBackend, BreakageAndRemovalEventsAreIdentical) {
  SKIP_WITHOUT_GPU();
  Scene s = test::baseScene(1e-9);
  s.contacts.enabled = true;
  const int nx = 12;
  const double a = 2.0 * test::kRadius;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < nx; ++i) {
        ParticleSpec q = test::particle({i * a, j * a, k * a});
        if (i == 0 || i == nx - 1) {
          q.prescribed = true;
          q.velocity = {i == 0 ? -2.0 : 2.0, 0, 0};
        }
        s.particles.push_back(q);
      }
  for (std::uint32_t p = 0; p < s.particles.size(); ++p)
    for (std::uint32_t q = p + 1; q < s.particles.size(); ++q)
      if (norm(s.particles[q].position - s.particles[p].position) < 1.5 * a)
        s.bonds.push_back(BondSpec{p, q, 0.3 * test::kRadius, 0.0, 0});
  s.bondMaterials[0].normalStrength = s.bondMaterials[0].shearStrength = 2e6;
  s.domain.lo = {-3 * a, -3 * a, -3 * a};
  s.domain.hi = {(nx + 2) * a, 6 * a, 6 * a};
  {
    State<double> st = makeState<double>(s);
    s.timestep.dt = 0.5 * estimateTimestep(st, makeModelTables<double>(s), s).critical;
  }
  Pair<double> p(s);
  p.cpu->prime(p.cpuStats);
  p.gpu->prime(p.gpuStats);
  expectSameEvents(p.cpuStats, p.gpuStats, 0);
  std::size_t broken = 0, removed = 0;
  const int steps = static_cast<int>(std::ceil(4 * a / 2.0 / s.timestep.dt));  // ends move 4 a each
  for (int k = 0; k < steps && !HasFatalFailure(); ++k) {
    p.cpu->step(p.cpuStats);
    p.gpu->step(p.gpuStats);
    expectSameEvents(p.cpuStats, p.gpuStats, p.cpuState.step);
    broken += p.cpuStats.broken.size();
    removed += p.cpuStats.removed.size();
  }
  std::printf("pulled bar: %d steps, %zu break events, %zu removals\n", steps, broken, removed);
  EXPECT_GT(broken, 0u);
  EXPECT_GT(removed, 0u);
  p.gpu->syncToHost();
  EXPECT_TRUE(p.gpuState.bonds.status == p.cpuState.bonds.status);
  EXPECT_LE(maxDiff(p.gpuState.particles.position, p.cpuState.particles.position), 1e-9 * test::kRadius);
}

// A continued run (Simulation::restore, what bpm-run --restart does with a checkpoint) is the
// uninterrupted one bit for bit on the GPU too: bonds with incremental springs (some break),
// frictional contacts with rolling friction, a moving wall, local damping, neighbour rebuilds
// before and after the restart point. Exact equality, no tolerance: the restore puts the saved
// forces and every history back after the priming pass, the next step drifts from them, and a
// particle's pairs are summed in key order whatever list the restart builds.
template <class T>
std::unique_ptr<Backend<T>> cudaFactory(State<T>& state, const ModelTables<T>&, const Scene& scene) {
  return makeCudaBackend<T>(state, scene);
}

using test::sameBytes;

// Every array of the particles and the bonds' springs and status, and the wall histories, bit for bit.
template <class T>
void expectSameArrays(const State<T>& x, const State<T>& y) {
  EXPECT_TRUE(sameBytes(x.particles.position, y.particles.position));
  EXPECT_TRUE(sameBytes(x.particles.velocity, y.particles.velocity));
  EXPECT_TRUE(sameBytes(x.particles.angularVelocity, y.particles.angularVelocity));
  EXPECT_TRUE(sameBytes(x.particles.force, y.particles.force));
  EXPECT_TRUE(sameBytes(x.particles.torque, y.particles.torque));
  EXPECT_TRUE(sameBytes(x.bonds.shearForce, y.bonds.shearForce));
  EXPECT_TRUE(sameBytes(x.bonds.bendingMoment, y.bonds.bendingMoment));
  EXPECT_TRUE(sameBytes(x.bonds.torsionMoment, y.bonds.torsionMoment));
  EXPECT_TRUE(sameBytes(x.bonds.status, y.bonds.status));
  EXPECT_TRUE(sameBytes(x.wallShear, y.wallShear));
}

template <class T>
void expectRestartIsBitwise(BackendFactory<T> factory, bool mixed = false) {
  Scene s = randomScene(6, 5, 4, 17, 8.0);
  s.mixedPrecision = mixed;
  s.bondMaterials[0].normalStrength = s.bondMaterials[0].shearStrength = 1.5e6;  // bonds break before and after the restart point (printed)
  s.particleContact.rollingFriction = 0.05;
  s.damping.kind = DampingKind::Local;
  s.damping.coefficient = 0.02;
  const std::uint64_t total = 400, cut = 170;
  Simulation<T> a(s, factory);
  a.run(total);
  a.syncToHost();
  Simulation<T> b(s, factory);
  b.run(cut);
  b.syncToHost();
  const State<T> saved = b.state();
  const RunLog log = b.runLog();
  std::size_t touching = 0;
  for (const Vec3<T>& x : saved.contacts.shear) touching += !(x == Vec3<T>{});
  Simulation<T> c(s, factory, false);
  c.restore(saved, log);
  c.run(total - cut);
  c.syncToHost();
  std::printf("restart at step %llu: %zu contacts with history, %zu bonds broken before, %zu at the end\n",
              static_cast<unsigned long long>(cut), touching, log.broken.size(), a.breakEvents().size());
  ASSERT_GT(touching, 0u);
  ASSERT_GT(a.breakEvents().size(), log.broken.size());  // bonds break after the restart point too
  const State<T>& x = a.state();
  const State<T>& y = c.state();
  EXPECT_EQ(x.step, y.step);
  expectSameArrays(x, y);
  ASSERT_EQ(a.breakEvents().size(), c.breakEvents().size());
  for (std::size_t e = 0; e < a.breakEvents().size(); ++e) {
    EXPECT_EQ(a.breakEvents()[e].step, c.breakEvents()[e].step);
    EXPECT_EQ(a.breakEvents()[e].bond, c.breakEvents()[e].bond);
  }
  EXPECT_EQ(a.lastStep().kineticEnergy, c.lastStep().kineticEnergy);
}

TEST(CudaBackend, RestoredRunIsBitwiseTheUninterruptedOneInDouble) {
  SKIP_WITHOUT_GPU();
  expectRestartIsBitwise<double>(cudaFactory<double>);
}

TEST(CudaBackend, RestoredRunIsBitwiseTheUninterruptedOneInFloat) {
  SKIP_WITHOUT_GPU();
  expectRestartIsBitwise<float>(cudaFactory<float>);
}

TEST(CudaBackend, RestoredRunIsBitwiseTheUninterruptedOneInMixed) {
  SKIP_WITHOUT_GPU();
  expectRestartIsBitwise<double>(cudaFactory<double>, true);
}

// The same on the CPU backend (runs without a device: the restore path both backends share).
TEST(CudaBackend, RestoredRunIsBitwiseTheUninterruptedOneOnTheCpu) { expectRestartIsBitwise<double>(nullptr); }
TEST(CudaBackend, RestoredRunIsBitwiseTheUninterruptedOneOnTheCpuInMixed) {
  expectRestartIsBitwise<double>(nullptr, true);
}

// Mixed precision (Scene::mixedPrecision): the CUDA backend is the CPU's mixed backend bit for bit
// (the same float law on the same rounded inputs, float loads summed in double in the same order):
// every step's events and neighbour rebuilds, and at the end every state array, exactly; the
// reduced sums (kinetic energy, energies) to the last bits of their different summation trees.
TEST(CudaBackend, MixedBackendIsTheCpuMixedBitForBit) {
  SKIP_WITHOUT_GPU();
  Scene s = randomScene(14, 14, 14, 11);
  s.mixedPrecision = true;
  Pair<double> p(s);
  p.cpu->prime(p.cpuStats);
  p.gpu->prime(p.gpuStats);
  int rebuilds = 0;
  for (int k = 0; k < 200 && !HasFatalFailure(); ++k) {
    p.cpu->step(p.cpuStats);
    p.gpu->step(p.gpuStats);
    rebuilds += p.cpuStats.neighboursRebuilt;
    expectSameEvents(p.cpuStats, p.gpuStats, p.cpuState.step);
    // the sums' trees differ (TBB's fixed grain against the blocks'): the last bits of the sum
    expectNearRel(p.gpuStats.kineticEnergy, p.cpuStats.kineticEnergy, 1e-12, "kinetic energy");
  }
  p.gpu->syncToHost();
  const State<double>& c = p.cpuState;
  const State<double>& g = p.gpuState;
  std::printf("mixed, 200 steps: %d rebuilds, max |dx|/R = %.3g\n", rebuilds,
              maxDiff(g.particles.position, c.particles.position) / test::kRadius);
  EXPECT_GT(rebuilds, 0);
  expectSameArrays(g, c);
  EXPECT_TRUE(sameBytes(g.contacts.shear, c.contacts.shear));
  const Energies ec = p.cpu->energies(), eg = p.gpu->energies();
  expectNearRel(eg.bond, ec.bond, 1e-12, "bond energy");
  expectNearRel(eg.total(), ec.total(), 1e-12, "total energy");
}

// Mixed precision against double on the CPU (runs without a device): after 200 steps of the
// random scene (bonds, contacts, rebuilds, a wall) the positions agree with double's far closer than
// float's (FloatBackendAgreesWithinItsTolerance: 1e-4 R), and the springs hold float values.
TEST(CudaBackend, MixedAgreesWithDoubleOnTheCpu) {
  Scene s = randomScene(12, 12, 12, 5);
  State<double> d = makeState<double>(s);
  CpuBackend<double> dbl(d, makeModelTables<double>(s), s);
  Scene sm = s;
  sm.mixedPrecision = true;
  State<double> m = makeState<double>(sm);
  CpuBackend<double> mix(m, makeModelTables<double>(sm), sm);
  State<float> f = makeState<float>(s);
  CpuBackend<float> flt(f, makeModelTables<float>(s), s);
  StepStats a, b, c;
  dbl.prime(a);
  mix.prime(b);
  flt.prime(c);
  for (int k = 0; k < 200; ++k) {
    dbl.step(a);
    mix.step(b);
    flt.step(c);
  }
  const double r = test::kRadius;
  const double dxMixed = maxDiff(m.particles.position, d.particles.position);
  const double dxFloat = maxDiff(f.particles.position, d.particles.position);
  std::printf("200 steps against double: mixed max |dx|/R = %.3g, float %.3g\n", dxMixed / r, dxFloat / r);
  EXPECT_LE(dxMixed, 1e-5 * r);
  EXPECT_LT(dxMixed, dxFloat);
  for (const Vec3d& x : m.bonds.shearForce) ASSERT_EQ(double(float(x.x)), x.x);
}

}  // namespace
}  // namespace pbpm
