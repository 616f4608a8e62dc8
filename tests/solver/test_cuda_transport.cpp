// CPU vs GPU transport pass: TransportPass (solver/conversion/transport.h) and the CUDA stepper
// (solver/cuda/transport.h) from identical states. Both call the same PBPM_HD laws in the same
// order over the same particle -> bond incidence, the CUDA build has FMA contraction off and the
// laws' exp/expm1/cbrt are solver/models/hd_math.h's (the same bits on either side), so every
// per-particle and per-bond field and the limit of every step must be identical (EXPECT_EQ); the
// balances are sums in another order: within 1e-12 relative (expected ~1e-15).
// Scenes: a jittered bonded block of 2744 particles, ~6 bonds per particle (30 % of the face and
// edge bonds dropped, 5 % of the rest broken), bond radii and particle radii varied, external area
// on the boundary particles, initial temperatures 300-1000 K (so that drying flashes and
// devolatilization run from the first steps), bed 1173 K, dt = 0.5 x transportLimit:
//   - chemistry + shrinkage (Table 1 heat capacities), 300 steps;
//   - constant heat capacity, no chemistry, 300 steps;
//   - chemistry + shrinkage with mechanics on (bond distance from the positions), the host moving
//     positions and breaking bonds every 30 steps without a download (as the coupled driver does)
//     and changing areas every 90 steps (syncToHost, edit, stateChanged).
// Label gpu; every test skips itself without a CUDA device. The comparison figures are printed
// ("transport ..." lines).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "solver/conversion/transport.h"
#include "solver/cuda/cuda_backend.h"
#include "solver/cuda/transport.h"
#include "solver/scene_builder.h"

namespace pbpm {
namespace {

#define SKIP_WITHOUT_GPU() \
  if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device"

constexpr int kSide = 14;  // 2744 particles

struct BlockOptions {
  bool chemistry = true;
  bool constantHeatCapacity = false;
  bool mechanics = false;
  unsigned seed = 1;
};

Scene thermalBlock(const BlockOptions& o) {
  Scene s;
  s.particleMaterials = {ParticleMaterial{"pellet", 1200.0, 160e6, 0.3}};
  BlockSpec b;
  b.nx = b.ny = b.nz = kSide;
  b.radius = 130e-6;
  b.spacing = 2.2 * b.radius;
  b.jitter = 0.05 * b.spacing;
  b.bondReach = 1.5;
  b.bondRadius = 50e-6;
  b.seed = o.seed;
  addBondedBlock(s, b);
  std::mt19937_64 rng(o.seed + 100);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<BondSpec> kept;
  for (BondSpec bond : s.bonds)
    if (u(rng) < 0.7) {
      bond.radius *= 0.6 + 0.6 * u(rng);
      kept.push_back(bond);
    }
  s.bonds.swap(kept);
  // External area on the block's boundary: a share of the lattice face area per exposed face.
  for (int k = 0; k < kSide; ++k)
    for (int j = 0; j < kSide; ++j)
      for (int i = 0; i < kSide; ++i) {
        ParticleSpec& p = s.particles[(std::size_t(k) * kSide + j) * kSide + i];
        p.radius *= 0.95 + 0.1 * u(rng);
        const int exposed = (i == 0) + (i == kSide - 1) + (j == 0) + (j == kSide - 1) + (k == 0) + (k == kSide - 1);
        p.externalArea = exposed * b.spacing * b.spacing * (0.5 + 0.5 * u(rng));
      }
  ThermalSettings& t = s.thermal;
  t.mechanics = o.mechanics;
  t.thermal = true;
  t.chemistry = o.chemistry;
  t.shrinkage = o.chemistry;
  t.shrink.enabled = o.chemistry;
  t.initialTemperature = 300;
  t.moistureFraction = 0.1;
  t.laws.external.bedTemperature = 1173;
  if (o.constantHeatCapacity) t.laws.species.heatCapacity = HeatCapacityLaw::Constant;
  return s;
}

// The initial transport state of the scene, varied: temperatures 300-1000 K, a few dry particles,
// 5 % of the bonds broken.
TransportState initialState(const Scene& scene, unsigned seed) {
  TransportState st = makeTransportState(scene);
  std::mt19937_64 rng(seed + 200);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t k = 0; k < st.size(); ++k) {
    const double x = u(rng);
    st.temperature[k] = 300 + 700 * x * x;
    if (u(rng) < 0.05) {
      st.biomass[k] += st.moisture[k];
      st.moisture[k] = 0;
    }
  }
  for (std::size_t b = 0; b < st.bonds(); ++b)
    if (u(rng) < 0.05) st.bondIntact[b] = 0;
  return st;
}

struct FieldDiff {
  std::size_t mismatches = 0;
  double maxAbs = 0, maxRel = 0;
};

FieldDiff compare(const std::vector<double>& a, const std::vector<double>& b) {
  FieldDiff d;
  if (a.size() != b.size()) {
    d.mismatches = std::max(a.size(), b.size());
    return d;
  }
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k] == b[k] || (std::isnan(a[k]) && std::isnan(b[k]))) continue;
    ++d.mismatches;
    const double e = std::fabs(a[k] - b[k]);
    d.maxAbs = std::max(d.maxAbs, e);
    d.maxRel = std::max(d.maxRel, e / std::max(std::fabs(a[k]), std::fabs(b[k])));
  }
  return d;
}

double relative(double a, double b) {
  const double scale = std::max(std::fabs(a), std::fabs(b));
  return scale > 0 ? std::fabs(a - b) / scale : 0.0;
}

// Every per-particle and per-bond field bit for bit, the balances within 1e-12, time and step.
void expectSame(const TransportState& cpu, const TransportState& gpu, const std::string& tag) {
  const struct {
    const char* name;
    const std::vector<double>& a;
    const std::vector<double>& b;
  } fields[] = {{"temperature", cpu.temperature, gpu.temperature}, {"moisture", cpu.moisture, gpu.moisture},
                {"biomass", cpu.biomass, gpu.biomass},             {"charMass", cpu.charMass, gpu.charMass},
                {"porosity", cpu.porosity, gpu.porosity},          {"radius", cpu.radius, gpu.radius},
                {"externalArea", cpu.externalArea, gpu.externalArea}, {"bondRadius", cpu.bondRadius, gpu.bondRadius},
                {"bondLength", cpu.bondLength, gpu.bondLength}};
  std::size_t total = 0;
  for (const auto& f : fields) {
    const FieldDiff d = compare(f.a, f.b);
    total += d.mismatches;
    if (d.mismatches)
      std::printf("transport %s: %-12s %zu of %zu differ, max |d| %.3g, max rel %.3g\n", tag.c_str(), f.name,
                  d.mismatches, f.a.size(), d.maxAbs, d.maxRel);
    EXPECT_EQ(d.mismatches, 0u) << tag << ": " << f.name << " (max |d| " << d.maxAbs << ", rel " << d.maxRel << ")";
  }
  const struct {
    const char* name;
    double a, b;
  } sums[] = {{"heatIn", cpu.heatIn, gpu.heatIn},         {"sensible", cpu.sensible, gpu.sensible},
              {"latent", cpu.latent, gpu.latent},         {"reaction", cpu.reaction, gpu.reaction},
              {"evaporated", cpu.evaporated, gpu.evaporated}, {"volatiles", cpu.volatiles, gpu.volatiles}};
  double worst = 0;
  for (const auto& s : sums) {
    const double r = relative(s.a, s.b);
    worst = std::max(worst, r);
    EXPECT_LE(r, 1e-12) << tag << ": balance " << s.name << " cpu " << s.a << " gpu " << s.b;
  }
  std::printf("transport %s: per-particle/per-bond fields: %zu values differ (%zu particles, %zu bonds); "
              "balances max rel diff %.3g (heatIn %.6g J, sensible %.6g J, latent %.6g J, reaction %.6g J, "
              "evaporated %.6g kg, volatiles %.6g kg)\n",
              tag.c_str(), total, cpu.size(), cpu.bonds(), worst, cpu.heatIn, cpu.sensible, cpu.latent, cpu.reaction,
              cpu.evaporated, cpu.volatiles);
  EXPECT_EQ(cpu.step, gpu.step) << tag;
  EXPECT_EQ(cpu.time, gpu.time) << tag;
}

// The CPU pass and the CUDA stepper on their own copies of one initial state.
struct Twin {
  Scene scene;
  TransportState cpuState, gpuState;
  std::unique_ptr<TransportStepper> cpu, gpu;
  double dt = 0;
  std::size_t limitMismatches = 0;
  double maxLimitRel = 0;

  Twin(const BlockOptions& o) : scene(thermalBlock(o)), cpuState(initialState(scene, o.seed)), gpuState(cpuState) {
    cpu = makeCpuTransport(cpuState, scene);
    gpu = makeCudaTransport(gpuState, scene);
    dt = 0.5 * transportLimit(cpuState, scene).dt;
  }
  void steps(int count) {
    for (int s = 0; s < count; ++s) {
      const double a = cpu->step(dt), b = gpu->step(dt);
      if (a != b) {
        ++limitMismatches;
        maxLimitRel = std::max(maxLimitRel, relative(a, b));
      }
    }
  }
  // What the mechanics hands over: every position moved by up to 1 % of the spacing per axis and
  // the bonds broken where a draw exceeds breakAbove, in both copies alike.
  void moveAndBreak(std::mt19937_64& rng, double breakAbove) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double jiggle = 0.01 * 2.2 * 130e-6;
    for (std::size_t k = 0; k < cpuState.size(); ++k) {
      const Vec3d d{jiggle * u(rng), jiggle * u(rng), jiggle * u(rng)};
      cpuState.position[k] += d;
      gpuState.position[k] += d;
    }
    for (std::size_t b = 0; b < cpuState.bonds(); ++b)
      if (u(rng) > breakAbove) cpuState.bondIntact[b] = gpuState.bondIntact[b] = 0;
  }
  // A surface update's edit (after a download): some external areas and their references rescaled.
  void rescaleAreas(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (std::size_t k = 0; k < cpuState.size(); ++k)
      if (cpuState.externalArea[k] > 0 && u(rng) > 0.6) {
        const double f = 1.0 + 0.2 * u(rng);
        cpuState.area0[k] *= f, gpuState.area0[k] *= f;
        cpuState.externalArea[k] *= f, gpuState.externalArea[k] *= f;
      }
  }
  void check(const std::string& tag) {
    gpu->syncToHost();
    std::printf("transport %s: step %llu, t = %.4g s (dt %.4g s): limits differing so far %zu (max rel %.3g)\n",
                tag.c_str(), static_cast<unsigned long long>(cpuState.step), cpuState.time, dt, limitMismatches,
                maxLimitRel);
    EXPECT_EQ(limitMismatches, 0u) << tag << ": step limits (max rel " << maxLimitRel << ")";
    expectSame(cpuState, gpuState, tag);
  }
};

void runAndCompare(const BlockOptions& o, const std::string& name) {
  Twin t(o);
  ASSERT_GT(t.cpuState.bonds(), 4 * t.cpuState.size());  // ~6 bonds per particle
  std::printf("transport %s: %zu particles, %zu bonds, dt = %.4g s\n", name.c_str(), t.cpuState.size(),
              t.cpuState.bonds(), t.dt);
  int done = 0;
  for (const int at : {1, 10, 100, 300}) {
    t.steps(at - done);
    done = at;
    t.check(name + " @" + std::to_string(at));
  }
  EXPECT_EQ(cudaTransportSyncs(*t.gpu), 300u);  // one host synchronisation per step
  // Something happened: particles heated, and with chemistry dried and converted.
  EXPECT_GT(t.cpuState.heatIn, 0.0);
  if (o.chemistry) {
    EXPECT_GT(t.cpuState.evaporated, 0.0);
    EXPECT_GT(t.cpuState.volatiles, 0.0);
    const FieldDiff shrunk = compare(t.cpuState.radius, t.cpuState.radius0);
    EXPECT_GT(shrunk.mismatches, t.cpuState.size() / 10);
  }
}

TEST(CudaTransport, ChemistryAndShrinkageMatchCpuBitForBit) {
  SKIP_WITHOUT_GPU();
  runAndCompare({true, false, false, 1}, "chemistry+shrinkage");
}

TEST(CudaTransport, ConstantHeatCapacityNoChemistryMatchesCpuBitForBit) {
  SKIP_WITHOUT_GPU();
  runAndCompare({false, true, false, 2}, "constant-c, no chemistry");
}

// The balances are reduced in a fixed order: the same bits on every run.
TEST(CudaTransport, BalancesAreDeterministic) {
  SKIP_WITHOUT_GPU();
  const BlockOptions o{true, false, false, 3};
  const Scene scene = thermalBlock(o);
  const TransportState st0 = initialState(scene, o.seed);
  const double dt = 0.5 * transportLimit(st0, scene).dt;
  TransportState a = st0, b = st0;
  {
    auto ga = makeCudaTransport(a, scene);
    auto gb = makeCudaTransport(b, scene);
    for (int s = 0; s < 100; ++s) {
      ga->step(dt);
      gb->step(dt);
    }
    ga->syncToHost();
    gb->syncToHost();
  }
  EXPECT_EQ(a.heatIn, b.heatIn);
  EXPECT_EQ(a.sensible, b.sensible);
  EXPECT_EQ(a.latent, b.latent);
  EXPECT_EQ(a.reaction, b.reaction);
  EXPECT_EQ(a.evaporated, b.evaporated);
  EXPECT_EQ(a.volatiles, b.volatiles);
  EXPECT_EQ(a.temperature, b.temperature);
}

// Mechanics on: the bond distance comes from the positions. Every 30 steps the host moves the
// positions and breaks bonds WITHOUT a download (stateChanged() then uploads only the fields no
// step writes; the coupled driver's own hand-over, inputsChanged(), is the next test), and every
// 90 steps it downloads, rescales some external areas and uploads (a surface update).
TEST(CudaTransport, PositionsAndHostEditsMatchCpuBitForBit) {
  SKIP_WITHOUT_GPU();
  Twin t({true, false, true, 4});
  std::mt19937_64 rng(77);
  for (int round = 1; round <= 10; ++round) {
    t.steps(30);
    t.moveAndBreak(rng, 0.98);
    t.cpu->stateChanged();
    t.gpu->stateChanged();  // stale host copies of the stepped fields: not uploaded
    if (round % 3 == 0) {
      t.gpu->syncToHost();  // before editing stepped fields
      t.rescaleAreas(rng);
      t.cpu->stateChanged();
      t.gpu->stateChanged();  // everything
    }
  }
  t.check("mechanics positions");
  EXPECT_EQ(cudaTransportSyncs(*t.gpu), 300u);
}

// The coupled driver's hand-over as solver/io/coupled.cpp does it since session 13, every transport
// step: the host moves the positions and breaks bonds, inputsChanged() uploads those two only, one
// step, then syncToHost() (the shrinkage and the char onset read the host copy) and a second
// syncToHost() that must download nothing new (the stop criterion and the history rows call it
// again); every 4th round a surface update (download, edit areas, stateChanged()).
TEST(CudaTransport, CoupledHandOverWithInputsChangedMatchesCpuBitForBit) {
  SKIP_WITHOUT_GPU();
  Twin t({true, false, true, 4});
  std::mt19937_64 rng(78);
  for (int round = 1; round <= 40; ++round) {
    t.moveAndBreak(rng, 0.99);
    t.cpu->inputsChanged();
    t.gpu->inputsChanged();
    t.steps(1);
    t.gpu->syncToHost();
    t.gpu->syncToHost();
    if (round % 4 == 0) {
      t.rescaleAreas(rng);
      t.cpu->stateChanged();
      t.gpu->stateChanged();
    }
    t.check("coupled hand-over");
  }
}

}  // namespace
}  // namespace pbpm
