// Hard cases of the time step and the watches: refusal above the critical step, the estimate's
// contact and rotation parts, energy over long undamped runs (spinning pairs, mixed precision),
// and the blow-up and energy watches. What happens in a run (breakage, fliers, the domain, invalid
// scenes, shrinkage) is in test_run_events.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <utility>

#include "common/error.h"
#include "scenes.h"
#include "solver/scene_builder.h"
#include "solver/simulation.h"

namespace pbpm {
namespace {

// Two free particles and one bond (R_b = 50 um, L = 260 um), contacts off, random motion. With
// no contact part the estimate is the bond element's own bound, within 4 % of its true highest
// frequency (the shear-rotation mode; bending adds the rest), so 1.2 x the estimate is unstable.
Scene bondedPair(double dt, unsigned seed) {
  Scene s = test::baseScene(dt);
  s.contacts.enabled = false;
  s.bondMaterials[0].normalStrength = s.bondMaterials[0].shearStrength = 1e12;  // instability, not breakage
  s.particles = {test::particle({0, 0, 0}), test::particle({260e-6, 0, 0})};
  s.bonds = {BondSpec{0, 1, 50e-6, 0, 0}};
  test::randomize(s, 1e-3, 10, seed);
  return s;
}

TEST(Timestep, AboveCriticalIsRefusedWithTheLimitInTheMessage) {
  const double critical = test::criticalOf(bondedPair(1e-9, 1));
  try {
    Simulation<double> sim(bondedPair(1.01 * critical, 1));
    FAIL() << "dt above the critical step was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("timestep.dt"), std::string::npos) << msg;
    const auto at = msg.find("use dt <= ");
    ASSERT_NE(at, std::string::npos) << msg;
    EXPECT_NEAR(std::stod(msg.substr(at + 10)) / critical, 1.0, 1e-3) << msg;
    EXPECT_NE(msg.find("allowAboveCritical"), std::string::npos) << msg;
  }
}

TEST(Timestep, JustBelowCriticalIsStable) {
  // At w dt close to 2 the synchronous energy of velocity Verlet oscillates strongly, by up to
  // 1/(1 - (w dt/2)^2) = 25 at w dt = 1.96, and the modes beat; an unstable run instead grows
  // without bound (by 1e3 within 100 steps at 1.2 x the limit). Bounded: the largest energy of the
  // second half of 1e5 steps is within 20 % of that of the first half, and below 25 x E0.
  const double critical = test::criticalOf(bondedPair(1e-9, 2));
  Simulation<double> sim(bondedPair(0.98 * critical, 2));
  const double e0 = sim.energies().total();
  double first = 0, second = 0;
  sim.run(100000, [&](const Simulation<double>& x) {
    double& m = x.stepCount() <= 50000 ? first : second;
    m = std::max(m, x.energies().total());
    return true;
  });
  std::printf("max energy / E0: first half %.3f, second half %.3f\n", first / e0, second / e0);
  EXPECT_LE(second, 1.2 * first);
  EXPECT_LE(second, 25 * e0);
}

TEST(Timestep, DenseBlockEstimateIsWithinTenPercentOfTheLimit) {
  // A jittered 10 x 10 x 10 block with 18 bonds per interior particle (the benchmark's geometry,
  // contacts off): the bound keeps the bonds' directions, so it stays close to the true limit
  // (measured: stable at 1.04, unstable at 1.06 x the estimate in a 16^3 block). At the estimate the
  // run is bounded; at 1.1 x it blows up within a few hundred steps.
  Scene s = test::baseScene(1e-9);
  s.contacts.enabled = false;
  BlockSpec block;
  block.spacing = 2.2 * test::kRadius;
  block.jitter = 0.02 * block.spacing;
  block.randomVelocity = 1e-3;
  addBondedBlock(s, block);
  const double critical = test::criticalOf(s);
  s.timestep.dt = critical;
  {
    Simulation<double> sim(s);
    const double e0 = sim.energies().total();
    sim.run(2000);
    EXPECT_LT(sim.energies().total(), 2 * e0);
  }
  s.timestep.dt = 1.1 * critical;
  s.timestep.allowAboveCritical = true;
  Simulation<double> sim(s);
  EXPECT_THROW(sim.run(1000), SimulationError);
  EXPECT_LT(sim.stepCount(), 500u);
}

// The lowest and highest total energy of `steps` steps, sampled every `every` steps.
std::pair<double, double> energyRange(Simulation<double>& sim, std::uint64_t steps, std::uint64_t every) {
  double lo = sim.energies().total(), hi = lo;
  sim.run(steps, [&](const Simulation<double>& x) {
    const double t = x.energies().total();
    hi = std::max(hi, t), lo = std::min(lo, t);
    return true;
  }, every);
  return {lo, hi};
}

// A bonded pair tumbling rigidly about z (each particle spins at w, the pair orbits its midpoint
// at w). The stiffness bound knows nothing of w; the rotation update gains energy at a rate that
// grows with w dt (measured on this pair over 1e5 steps: +0.013 % at 0.0005 rad per step, +0.05 %
// at 0.001, +0.44 % at 0.0025, +5 % at 0.005, and at 0.009 the energy grows 3.7x and the bond
// breaks), however far below the stiffness bound dt is. Here w dt_stiff = 0.16 rad (the centrifugal
// strain (w dt_stiff)^2 / 8 = 0.3 % is harmless): the estimate must be the rotation limit
// kMaxRotationPerStep / w = 0.002 / w; at 0.9 x it the pair keeps its energy within 1 % over 1e5
// steps (~6 turns), and at 0.009 rad per step (allowed above the estimate) it does not.
Scene tumblingPair(double omega, double dt) {
  Scene s = test::baseScene(dt);
  s.contacts.enabled = false;
  s.particles = {test::particle({-130e-6, 0, 0}), test::particle({130e-6, 0, 0})};
  for (ParticleSpec& q : s.particles) {
    q.angularVelocity = {0, 0, omega};
    q.velocity = cross(Vec3d{0, 0, omega}, q.position);
  }
  s.bonds = {BondSpec{0, 1, 50e-6, 0, 0}};
  return s;
}

TEST(Timestep, FastTumblingPairIsLimitedByItsRotationRate) {
  const double stiff = test::criticalOf(tumblingPair(0, 1e-9));
  const double omega = 0.16 / stiff;
  Scene s = tumblingPair(omega, 1e-9);
  s.timestep.allowAboveCritical = true;
  const TimestepEstimate e = Simulation<double>(s).timestepEstimate();
  EXPECT_NEAR(e.rotationLimit, kMaxRotationPerStep / omega, 1e-12 * e.rotationLimit);
  EXPECT_DOUBLE_EQ(e.critical, e.rotationLimit);
  EXPECT_NEAR(e.bondLimit, stiff, 1e-9 * stiff);
  EXPECT_NE(e.describe().find("rotation"), std::string::npos) << e.describe();
  s.timestep.dt = 0.9 * e.critical;
  s.timestep.allowAboveCritical = false;
  Simulation<double> sim(s);
  const double e0 = sim.energies().total();
  const auto [lo, hi] = energyRange(sim, 100000, 100);
  std::printf("tumbling pair at 0.9 x the rotation limit: energy %.6f .. %.6f of E0, broken %zu\n", lo / e0, hi / e0,
              sim.breakEvents().size());
  EXPECT_TRUE(sim.breakEvents().empty());
  EXPECT_LT(hi / e0, 1.01);
  EXPECT_GT(lo / e0, 0.99);
  s.timestep.dt = 0.009 / omega;
  s.timestep.allowAboveCritical = true;
  Simulation<double> fast(s);
  double top = e0;
  try {
    fast.run(100000, [&](const Simulation<double>& x) {
      top = std::max(top, x.energies().total());
      return x.breakEvents().empty();
    }, 100);
  } catch (const SimulationError&) {
    top = HUGE_VAL;  // the blow-up watch stopped it
  }
  std::printf("at 0.009 rad per step: max energy %.3f of E0, broken %zu\n", top / e0, fast.breakEvents().size());
  EXPECT_TRUE(!fast.breakEvents().empty() || top > 2 * e0);
}

// Undamped bonded pairs spinning at realistic rates (10^3 rad/s about random axes, the pair's
// centre orbiting too) over 10^6 steps: the energy claim that holds. The pair's elastic + kinetic
// energy is conserved by velocity Verlet only up to the incremental springs' rotation error, which
// grows with the rotation per step; the estimate keeps that below kMaxRotationPerStep = 0.001 rad
// (at 0.002 rad, the limit before session 12, this pair gained 11 % over the million steps at
// 0.95 x the estimate). Asserted: at 0.5 and at 0.95 x the estimate the total stays within 1 % of
// E0 over the million steps (measured: 0.15 % and 0.65 %) and no bond breaks.
Scene spinningPair(double omega, unsigned seed) {
  Scene s = test::baseScene(1e-9);
  s.contacts.enabled = false;
  s.particles = {test::particle({-130e-6, 0, 0}), test::particle({130e-6, 0, 0})};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto axis = [&] {
    const Vec3d a{u(rng), u(rng), u(rng)};
    return a * (1.0 / norm(a));
  };
  const Vec3d orbit = axis() * omega;
  for (ParticleSpec& q : s.particles) {
    q.angularVelocity = orbit + axis() * (0.3 * omega);  // spin = the orbit + a wobble of its own
    q.velocity = cross(orbit, q.position);
  }
  s.bonds = {BondSpec{0, 1, 50e-6, 0, 0}};
  return s;
}

TEST(Timestep, UndampedSpinningPairsKeepTheirEnergyOverAMillionSteps) {
  for (const double fraction : {0.5, 0.95}) {
    for (const unsigned seed : {1u, 2u}) {
      Scene s = spinningPair(1e3, seed);
      s.timestep.allowAboveCritical = true;
      const TimestepEstimate est = Simulation<double>(s).timestepEstimate();
      ASSERT_EQ(est.critical, est.rotationLimit);  // realistic spins: the rotation limit binds
      s.timestep.dt = fraction * est.critical;
      s.timestep.allowAboveCritical = false;
      Simulation<double> sim(s);
      const double e0 = sim.energies().total();
      const auto [lo, hi] = energyRange(sim, 1000000, 1000);
      const double end = sim.energies().total();
      std::printf("spinning pair (seed %u) at %.2f x the estimate (%.3g rad per step): energy %.6f .. %.6f of E0, end %.6f\n",
                  seed, fraction, s.timestep.dt * kMaxRotationPerStep / est.rotationLimit, lo / e0, hi / e0, end / e0);
      EXPECT_TRUE(sim.breakEvents().empty());
      EXPECT_LT(hi / e0, 1.01) << fraction << " seed " << seed;
      EXPECT_GT(lo / e0, 0.99) << fraction << " seed " << seed;
    }
  }
}

// Mixed precision (particles double, bonds float: models/bond.h, mixedBond) on an undamped bonded
// block at a pellet's coordinates (origin at 3, 3, 7 mm, where a float coordinate resolves 2.4e-10 m
// and the 1 mm/s vibrations have amplitudes of ~1.5 nm) over 10^6 steps at half the estimate: the
// energy does not grow, and it behaves as in double. Drift = mean total of the last 10 % of the
// samples against the first 10 %, relative to E0. At half the estimate velocity Verlet's shadow
// energy makes the measured total oscillate by a few percent and the windowed means differ by
// ~4e-4 in double too (measured: drift -4.0e-4 in double, -3.8e-4 in mixed, range 1.0000 .. 1.0346
// in both). Asserted: no growth (drift < 1e-4), mixed's drift and extremes within 1e-4 of double's.
// (Plain float drifts by 1.3e2 E0 in 1e5 steps on the bonded-lattice scene, mixed with the stretch
// in float by 1.2e-2: bond.h says why.)
TEST(Timestep, UndampedBondedBlockInMixedPrecisionKeepsItsEnergyOverAMillionSteps) {
  Scene s = test::baseScene(1.0);
  s.contacts.enabled = false;
  BlockSpec block;
  block.nx = block.ny = block.nz = 3;
  block.spacing = 280e-6;  // 20 um gaps: energy = kinetic + bond elastic
  block.origin = {3e-3, 3e-3, 7e-3};
  addBondedBlock(s, block);
  test::randomize(s, 1e-3, 10.0, 11);
  s.timestep.allowAboveCritical = true;
  s.timestep.dt = 0.5 * Simulation<double>(s).timestepEstimate().critical;
  s.timestep.allowAboveCritical = false;
  struct Run {
    double drift, lo, hi;
  };
  const auto run = [&](bool mixed) {
    s.mixedPrecision = mixed;
    Simulation<double> sim(s);
    const double e0 = sim.energies().total();
    constexpr std::uint64_t kSteps = 1000000, kEvery = 1000, kWindow = kSteps / 10;
    double first = 0, last = 0, lo = e0, hi = e0;
    int nFirst = 0, nLast = 0;
    sim.run(kSteps, [&](const Simulation<double>& x) {
      const double e = x.energies().total();
      lo = std::min(lo, e), hi = std::max(hi, e);
      if (x.stepCount() <= kWindow) first += e, ++nFirst;
      if (x.stepCount() > kSteps - kWindow) last += e, ++nLast;
      return true;
    }, kEvery);
    const Run r{(last / nLast - first / nFirst) / e0, lo / e0, hi / e0};
    std::printf("%s block: %zu particles, %zu bonds, dt %.3e s, drift %.2e, energy %.5f .. %.5f of E0\n",
                mixed ? "mixed" : "double", s.particles.size(), s.bonds.size(), s.timestep.dt, r.drift, r.lo, r.hi);
    EXPECT_TRUE(sim.breakEvents().empty());
    EXPECT_GT(sim.energies().bond, 0.1 * e0);  // the bonds carry energy: the test measures them
    return r;
  };
  const Run mixed = run(true), reference = run(false);
  EXPECT_LT(mixed.drift, 1e-4);
  EXPECT_NEAR(mixed.drift, reference.drift, 1e-4);
  EXPECT_NEAR(mixed.hi, reference.hi, 1e-4);
  EXPECT_NEAR(mixed.lo, reference.lo, 1e-4);
}

// The rotation watch: the estimate sees the spins of the start only; a particle that spins up
// during the run (here: the host sets its spin, as a collision or a fragment's release would) gets
// a warning above blowup.rotationWarnPerStep and stops the run above blowup.maxRotationPerStep.
TEST(Blowup, ParticleSpunUpDuringTheRunIsWarnedThenStopped) {
  Scene s = bondedPair(1e-9, 5);
  s.timestep.allowAboveCritical = true;
  s.timestep.dt = 0.5 * Simulation<double>(s).timestepEstimate().critical;
  s.timestep.allowAboveCritical = false;
  Simulation<double> sim(s);
  sim.run(20);
  EXPECT_LT(sim.lastStep().maxRotationPerStep, s.blowup.rotationWarnPerStep);
  EXPECT_TRUE(sim.energyWarning().empty());
  const double dt = s.timestep.dt;
  sim.state().particles.angularVelocity[0] = {0, 0, 0.005 / dt};  // 0.005 rad per step
  sim.stateChanged();
  sim.run(1);
  EXPECT_GT(sim.lastStep().maxRotationPerStep, 0.003);  // (the bond takes up the spin within a few steps)
  sim.run(4);
  EXPECT_NE(sim.energyWarning().find("rotated"), std::string::npos) << sim.energyWarning();
  sim.state().particles.angularVelocity[1] = {0.6 / dt, 0, 0};  // 0.6 rad per step
  sim.stateChanged();
  try {
    sim.run(5);
    ADD_FAILURE() << "a particle rotating 0.6 rad per step did not stop the run";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("rotated"), std::string::npos) << e.what();
  }
}

// A bonded block packed with overlaps of 20 % of R* (spacing 1.9 r), contacts on and undamped
// (e = 1). The contact part of the estimate assumed contact_overlap_ratio = 0.05 of R*; with the
// actual overlaps taken in, the estimate equals the one made with contact_overlap_ratio = 0.2 (the
// same overlap) and the run at 1.0 x it stays bounded.
TEST(Timestep, InitialOverlapsLargerThanAssumedEnterTheEstimate) {
  Scene s = test::baseScene(1e-9);
  s.particleContact.restitution = 1.0;
  BlockSpec block;
  block.nx = block.ny = block.nz = 5;
  block.spacing = 1.9 * test::kRadius;
  block.bondReach = 1.05;  // face neighbours
  block.randomVelocity = 1e-3;
  addBondedBlock(s, block);
  s.timestep.allowAboveCritical = true;
  const TimestepEstimate e = Simulation<double>(s).timestepEstimate();
  EXPECT_NEAR(e.maxInitialOverlapRatio, 0.2, 1e-9);
  Scene informed = s;
  informed.timestep.contactOverlapRatio = 0.2;
  const TimestepEstimate f = Simulation<double>(informed).timestepEstimate();
  EXPECT_NEAR(e.contactLimit / f.contactLimit, 1.0, 1e-9);
  EXPECT_NEAR(e.critical / f.critical, 1.0, 1e-9);
  Scene assumed = s;  // what the assumption alone gives: the same block pulled apart to no overlap
  for (ParticleSpec& q : assumed.particles) q.position = q.position * (2.2 / 1.9);
  assumed.bonds.clear();
  const TimestepEstimate g = Simulation<double>(assumed).timestepEstimate();
  EXPECT_LT(e.contactLimit, 0.8 * g.contactLimit);  // (0.05 / 0.2)^(1/4) = 0.71
  s.timestep.dt = e.critical;
  s.timestep.allowAboveCritical = false;
  Simulation<double> sim(s);
  const double e0 = sim.energies().total();
  double hi = e0;
  sim.run(5000, [&](const Simulation<double>& x) {
    hi = std::max(hi, x.energies().total());
    return true;
  }, 50);
  std::printf("overlapped block at 1.0 x the estimate: max energy %.4f of E0\n", hi / e0);
  EXPECT_LT(hi, 1.5 * e0);
}

// The energy watch against energy the system was not given, growing slowly: velocities scaled up
// behind the solver's back (no stateChanged(), so the budget does not know). Up to 1.5 x the
// budget the run is quiet; above it (here ~2-4 x) it warns once and goes on; above 10 x it stops.
TEST(Blowup, EnergyNotGivenWarnsThenStops) {
  Scene s = test::baseScene(1e-9);
  s.contacts.enabled = false;
  BlockSpec block;
  block.nx = block.ny = block.nz = 4;
  block.spacing = 2.2 * test::kRadius;
  block.randomVelocity = 1.0;  // kinetic energy far above the budget's floor (1e-6 of the bonds' capacity)
  addBondedBlock(s, block);
  s.timestep.allowAboveCritical = true;
  s.timestep.dt = 0.5 * Simulation<double>(s).timestepEstimate().critical;
  s.timestep.allowAboveCritical = false;
  Simulation<double> sim(s);
  sim.run(200);
  EXPECT_TRUE(sim.energyWarning().empty()) << sim.energyWarning();
  const auto scale = [&](double f) {
    for (auto& v : sim.state().particles.velocity) v *= f;
  };
  scale(2.0);
  sim.run(200);
  ASSERT_FALSE(sim.energyWarning().empty());
  EXPECT_NE(sim.energyWarning().find("x the energy the system can have"), std::string::npos) << sim.energyWarning();
  scale(5.0);
  EXPECT_THROW(sim.run(200), SimulationError);
}

TEST(Timestep, OverrideAboveCriticalStopsWithAClearError) {
  Scene s = bondedPair(1.2 * test::criticalOf(bondedPair(1e-9, 3)), 3);
  s.timestep.allowAboveCritical = true;
  Simulation<double> sim(s);
  try {
    sim.run(5000);
    FAIL() << "the unstable run was not stopped";
  } catch (const SimulationError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("blew up at step"), std::string::npos) << msg;
    EXPECT_NE(msg.find("allowAboveCritical was set"), std::string::npos) << msg;
    EXPECT_LT(sim.stepCount(), 5000u);
    // Stopped before any state became non-finite.
    for (const auto& x : sim.state().particles.position) EXPECT_TRUE(std::isfinite(x.x + x.y + x.z));
  }
}

}  // namespace
}  // namespace pbpm
