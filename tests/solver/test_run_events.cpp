// Hard cases of what happens during a run: a breakage cascade, a particle that flies free, particles
// leaving the domain, invalid scenes, and a state changed during a run (shrinkage, as the coupled
// driver does). The time step and the watches are in test_hard_cases.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/error.h"
#include "scenes.h"
#include "solver/cpu/cpu_backend.h"
#include "solver/scene_builder.h"
#include "solver/simulation.h"

namespace pbpm {
namespace {

TEST(Breakage, CascadeUnderFastPullStaysFiniteAndCountsBreaks) {
  // A 3 x 3 x 12 bonded bar (face and edge bonds), one end layer held, the other pulled at
  // 20 m/s (strain rate ~7000/s; the bar's wave speed is ~10^2 m/s): bonds break in a cascade
  // from the pulled end until the bar separates.
  Scene s = test::baseScene(2e-8);
  const double a = 2 * test::kRadius;
  BlockSpec block;
  block.nx = block.ny = 3;
  block.nz = 12;
  block.spacing = a;
  addBondedBlock(s, block);
  for (int k = 0; k < 9; ++k) {
    s.particles[k].prescribed = true;
    s.particles[11 * 9 + k].prescribed = true;
    s.particles[11 * 9 + k].velocity = {0, 0, 20.0};
  }
  Simulation<double> sim(s);
  History history;
  sim.runUntil(1e-4, [&](const Simulation<double>& x) {  // the end moves by 2 mm: 70 % of the bar length
    history.record(x, true);
    return true;
  }, 250);
  const auto& b = sim.state().bonds;
  std::size_t broken = 0;
  for (std::uint8_t st : b.status) broken += st != kBondIntact;
  EXPECT_GT(broken, 9u);  // at least one full cross-section
  EXPECT_EQ(sim.breakEvents().size(), broken);
  for (std::size_t k = 1; k < sim.breakEvents().size(); ++k)
    EXPECT_LE(sim.breakEvents()[k - 1].step, sim.breakEvents()[k].step);
  for (const BreakEvent& e : sim.breakEvents()) {
    EXPECT_TRUE(std::isfinite(e.position.z));
    EXPECT_NE(e.mode, kBondIntact);
  }
  for (const auto& x : sim.state().particles.position) EXPECT_TRUE(std::isfinite(x.x + x.y + x.z));
  // The history columns: one row per record, broken bonds cumulative, energies finite.
  ASSERT_EQ(history.size(), 20u);
  EXPECT_EQ(history.brokenBonds.back(), broken);
  for (std::size_t k = 1; k < history.size(); ++k) EXPECT_LE(history.brokenBonds[k - 1], history.brokenBonds[k]);
  for (std::size_t k = 0; k < history.size(); ++k)
    EXPECT_TRUE(std::isfinite(history.kineticEnergy[k] + history.bondEnergy[k] + history.contactEnergy[k]));
  EXPECT_GT(history.bondEnergy.front(), 0.0);
  // Separated: the pulled end layer moves freely with its prescribed speed.
  EXPECT_NEAR(sim.state().particles.position[11 * 9].z, 11 * a + 20.0 * sim.time(), 1e-12);
}

// A particle that left its pellet (its bonds broken; here it starts free at 200 m/s) flies through
// empty space without NaN, exactly on its line, and the neighbour grid hashes its cells once the
// box would need more than ~2 cells per particle, so the block's particles keep cells of their own
// size (the old rule enlarged the cells until the block shared a few of them: O(N^2) builds, the
// 4 ms steps of session 8's coupled run).
TEST(Breakage, FlierStaysFiniteAndKeepsTheNeighbourCellsSmall) {
  Scene s = test::baseScene(1e-9);
  BlockSpec block;
  block.nx = block.ny = block.nz = 6;
  addBondedBlock(s, block);
  const std::size_t flier = s.particles.size();
  s.particles.push_back(test::particle({-1e-3, 0.5e-3, 0.5e-3}, {-200.0, 0, 0}));
  s.timestep.dt = 0.5 * test::criticalOf(s);
  State<double> st = makeState<double>(s);
  const ModelTables<double> tables = makeModelTables<double>(s);
  CpuBackend<double> cpu(st, tables, s);
  StepStats out;
  cpu.prime(out);
  const int steps = 3000;
  std::uint64_t builds = 0;
  for (int k = 0; k < steps; ++k) {
    cpu.step(out);
    builds += out.neighboursRebuilt;
  }
  const Vec3d x = st.particles.position[flier];
  ASSERT_TRUE(std::isfinite(x.x + x.y + x.z));
  EXPECT_NEAR(x.x, -1e-3 - 200.0 * st.time, 1e-12);
  EXPECT_EQ(x.y, 0.5e-3);
  EXPECT_GT(-x.x, 0.02) << "the flier should be far off the block (" << x.x << " m)";
  EXPECT_TRUE(cpu.neighbours().hashed());
  EXPECT_LE(cpu.neighbours().maxCellOccupancy(), 16u);
  EXPECT_GT(builds, 100u);  // it moves more than half the skin per step or so: rebuilt often
  for (const auto& p : st.particles.position) ASSERT_TRUE(std::isfinite(p.x + p.y + p.z));
}

TEST(Domain, ParticleLeavingIsRemovedAndReported) {
  // A free particle flying out (0), and a bonded pair (1, 2) thrown out by the speed of one end:
  // 2 leaves first, its bond is recorded as ended by the removal, then 1 leaves as well.
  Scene s = test::baseScene(1e-8);
  s.domain = {{-1e-3, -1e-3, -1e-3}, {1e-3, 1e-3, 1e-3}};
  s.particles = {test::particle({0.5e-3, 0, 0}, {50, 0, 0}), test::particle({-0.5e-3, 0, 0}),
                 test::particle({-0.5e-3, 0.3e-3, 0}, {0, 80, 0})};
  s.bonds = {BondSpec{1, 2, 50e-6, 0, 0}};
  s.bondMaterials[0].normalStrength = s.bondMaterials[0].shearStrength = 1e12;  // only removal ends it
  Simulation<double> sim(s);
  const double e0 = sim.energies().total();
  const auto& p = sim.state().particles;
  const double ke0 = 0.5 * p.mass[0] * 50 * 50;
  sim.run(1100);  // 1.1e-5 s: particle 0 (50 m/s) has left, particle 2 (80 m/s, bonded) not yet
  ASSERT_EQ(sim.removalEvents().size(), 1u);
  const RemovalEvent& r = sim.removalEvents()[0];
  EXPECT_EQ(r.particle, 0u);
  EXPECT_GT(r.position.x, 1e-3);
  EXPECT_NEAR(r.time, (1e-3 - 0.5e-3) / 50, 2e-8);
  EXPECT_FALSE(p.active(0));
  EXPECT_EQ(p.velocity[0].x, 0.0);
  // The removed particle no longer counts; the pair keeps its energy (undamped bond).
  EXPECT_LT(sim.energies().total(), e0 - 0.99 * ke0);
  sim.run(40000);
  ASSERT_EQ(sim.removalEvents().size(), 3u);
  EXPECT_EQ(sim.removalEvents()[1].particle, 2u);
  EXPECT_EQ(sim.removalEvents()[2].particle, 1u);
  ASSERT_EQ(sim.breakEvents().size(), 1u);
  EXPECT_EQ(sim.breakEvents()[0].mode, kBondParticleRemoved);
  EXPECT_EQ(sim.breakEvents()[0].step, sim.removalEvents()[1].step);
  EXPECT_EQ(sim.state().bonds.status[0], kBondParticleRemoved);
  EXPECT_EQ(sim.lastStep().kineticEnergy, 0.0);
}

void expectInputError(const Scene& s, const std::string& fragment) {
  try {
    Simulation<double> sim(s);
    ADD_FAILURE() << "accepted; expected an error with \"" << fragment << "\"";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Scene, InvalidInputNamesTheField) {
  Scene s = test::baseScene(1e-8);
  s.particles = {test::particle({0, 0, 0}), test::particle({300e-6, 0, 0})};
  Scene bad = s;
  bad.particles[1].radius = -1;
  expectInputError(bad, "scene: particles[1].radius is -1; expected > 0");
  bad = s;
  bad.bonds = {BondSpec{0, 2, 50e-6, 0, 0}};
  expectInputError(bad, "bonds[0].i/j is 0, 2");
  bad = s;
  bad.walls = {WallSpec{"stamp", {0, 0, 1e-4}, {0, 0, 1}, {}, 0}};
  expectInputError(bad, "behind it");
  bad = s;
  bad.domain = {{-1e-4, -1e-4, -1e-4}, {1e-4, 1e-4, 1e-4}};
  expectInputError(bad, "particles[1].position");
  bad = s;
  bad.timestep.dt = 0;
  expectInputError(bad, "timestep.dt is 0; expected > 0");
  bad = s;
  bad.particleContact.restitution = 0;
  expectInputError(bad, "particleContact.restitution is 0; expected in (0, 1]");
  bad = s;
  bad.particles[0].velocity.x = std::nan("");
  expectInputError(bad, "particles[0].velocity");
}

// Shrinkage to r/r0 = 0.6 (the char of Eq. 33-37), the shell first, the core later, as a
// devolatilizing pellet: radii, bond radii and rest lengths lowered on the host every 100 steps
// (Simulation::geometryChanged, as the coupled run does), contacts on, local damping. The shell's
// bonds break under the mismatch; whatever breaks, no particle passes into another: the deepest
// particle-particle overlap stays below 10 % of the radii sum, every position stays finite, and
// the intact bonds end within 5 % of their shrunk rest length (the incremental shear and bending
// loads built up by the mismatch stay in the bonds).
TEST(StateChange, ShellFirstShrinkageToSixTenthsKeepsParticlesApart) {
  Scene s = test::baseScene(1e-9);
  BlockSpec block;
  block.nx = block.ny = block.nz = 6;
  block.spacing = 2.0 * test::kRadius;  // touching: the shell contracting onto the core meets it
  addBondedBlock(s, block);
  s.damping.kind = DampingKind::Local;
  s.damping.coefficient = 0.2;
  s.timestep.massScaling = 100;
  s.timestep.allowAboveCritical = true;
  s.timestep.dt = 0.5 * Simulation<double>(s).timestepEstimate().critical;
  s.timestep.allowAboveCritical = false;
  Simulation<double> sim(s);
  State<double>& st = sim.state();
  const std::size_t n = st.particles.size(), m = st.bonds.size();
  Vec3d c{};
  for (const auto& x : st.particles.position) c += x;
  c = c * (1.0 / double(n));
  double rmax = 0;
  for (const auto& x : st.particles.position) rmax = std::max(rmax, norm(x - c));
  const std::vector<double> r0(st.particles.radius), rb0(st.bonds.radius), l0(st.bonds.restLength);
  std::vector<double> f(n, 1.0);
  const int stages = 80;
  for (int k = 1; k <= stages; ++k) {
    const double t = double(k) / stages;
    for (std::size_t p = 0; p < n; ++p) {  // the outer particles shrink first, all reach 0.6
      const double depth = norm(st.particles.position[p] - c) / rmax;  // 0 centre .. 1 surface
      const double start = 0.6 * (1 - depth);                           // when this particle starts
      const double u = std::clamp((t - start) / 0.4, 0.0, 1.0);
      f[p] = 1 - 0.4 * u;
      st.particles.radius[p] = r0[p] * f[p];
    }
    for (std::size_t b = 0; b < m; ++b) {
      const double g = 0.5 * (f[st.bonds.pair[b].i] + f[st.bonds.pair[b].j]);
      st.bonds.radius[b] = rb0[b] * g;
      st.bonds.restLength[b] = l0[b] * g;
    }
    sim.geometryChanged();
    sim.run(100);
  }
  sim.run(2000);  // settle
  double deepest = 0, worstBond = 0;
  for (std::size_t p = 0; p < n; ++p) {
    ASSERT_TRUE(std::isfinite(st.particles.position[p].x + st.particles.position[p].y + st.particles.position[p].z));
    EXPECT_NEAR(st.particles.radius[p], 0.6 * r0[p], 1e-12);
    for (std::size_t q = p + 1; q < n; ++q) {
      const double sum = st.particles.radius[p] + st.particles.radius[q];
      deepest = std::max(deepest, (sum - norm(st.particles.position[q] - st.particles.position[p])) / sum);
    }
  }
  std::size_t intact = 0;
  for (std::size_t b = 0; b < m; ++b) {
    if (st.bonds.status[b] != kBondIntact) continue;
    ++intact;
    const double d = norm(st.particles.position[st.bonds.pair[b].j] - st.particles.position[st.bonds.pair[b].i]);
    worstBond = std::max(worstBond, std::fabs(d / st.bonds.restLength[b] - 1));
  }
  std::printf("shrunk to 0.6: deepest overlap %.4f of the radii sum, %zu of %zu bonds intact, worst bond strain %.4f\n",
              deepest, intact, m, worstBond);
  EXPECT_LT(deepest, 0.1);
  EXPECT_LT(worstBond, 0.05);  // the incremental shear and moments of the mismatch stay locked in
  EXPECT_GT(intact, 0u);
}

TEST(StateChange, ShrinkingRestLengthPullsThePairTogether) {
  // What shrinkage (Eq. 36) will do: lower l_b during the run. The total-form normal force follows
  // at once; the pair oscillates about the new length (undamped), with an energy of
  // EA/l (dl)^2/2 put in, which the blow-up watch must accept.
  Scene s = test::baseScene(2e-8);
  s.contacts.enabled = false;
  s.particles = {test::particle({0, 0, 0}), test::particle({300e-6, 0, 0})};
  s.bonds = {BondSpec{0, 1, 50e-6, 0, 0}};
  Simulation<double> sim(s);
  sim.run(100);
  EXPECT_NEAR(sim.state().particles.force[1].x, 0.0, 1e-15);
  sim.state().bonds.restLength[0] *= 0.95;
  sim.stateChanged();
  const double k = test::kE * test::kPi * 50e-6 * 50e-6 / sim.state().bonds.restLength[0];
  EXPECT_NEAR(sim.state().particles.force[1].x / (-k * 0.05 / 0.95 * 285e-6), 1.0, 1e-9);
  double minGap = 1;
  sim.run(20000, [&](const Simulation<double>& x) {
    minGap = std::min(minGap, x.state().particles.position[1].x - x.state().particles.position[0].x);
    return true;
  });
  EXPECT_NEAR(minGap, 300e-6 - 2 * 0.05 * 300e-6, 0.5e-6);  // symmetric oscillation about 0.95 l
  EXPECT_TRUE(sim.breakEvents().empty());  // 10 % strain at most < 18.75 %
}

}  // namespace
}  // namespace pbpm
