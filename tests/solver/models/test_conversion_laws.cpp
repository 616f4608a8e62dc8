// The conversion laws one by one (solver/models/{species,conduction,external_heat,drying,pyrolysis,
// shrinkage,particle_conversion}.h) against values computed by hand from the paper's equations
// and Table 1, and the transport pass on small networks with exact discrete solutions.
#include <gtest/gtest.h>

#include <cmath>

#include <tbb/global_control.h>

#include "solver/conversion/transport.h"
#include "solver/models/conduction.h"
#include "solver/models/drying.h"
#include "solver/models/external_heat.h"
#include "solver/models/particle_conversion.h"
#include "solver/models/pyrolysis.h"
#include "solver/models/shrinkage.h"
#include "solver/models/species.h"

namespace pbpm {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Species, Table1HeatCapacities) {
  // Table 1: c_B = 1500 + T, c_C = 420 + 2.09 T - 6.85e-4 T^2 (exact polynomials: 1e-12).
  EXPECT_NEAR(biomassHeatCapacity(300), 1800, 1e-12);
  EXPECT_NEAR(charHeatCapacity(1000), 420 + 2090 - 685, 1e-9);
  SpeciesParams p;
  // m c = 1 g moisture x 4200 + 2 g wood at 400 K x 1900 + 3 g char at 400 K x (420 + 836 - 109.6).
  const double want = 1e-3 * 4200 + 2e-3 * 1900 + 3e-3 * (420 + 836 - 109.6);
  EXPECT_NEAR(particleHeatCapacity(p, 1e-3, 2e-3, 3e-3, 400), want, 1e-12);
  p.heatCapacity = HeatCapacityLaw::Constant;
  p.constantHeatCapacity = 1800;
  EXPECT_NEAR(particleHeatCapacity(p, 1e-3, 2e-3, 3e-3, 400), 6e-3 * 1800, 1e-12);
}

TEST(Species, ConductivityWeightsDryMassOnly) {
  const SpeciesParams p;
  EXPECT_DOUBLE_EQ(particleConductivity(p, 1.0, 0.0), 0.184);
  EXPECT_DOUBLE_EQ(particleConductivity(p, 0.0, 1.0), 0.1);
  EXPECT_NEAR(particleConductivity(p, 1.0, 3.0), 0.25 * 0.184 + 0.75 * 0.1, 1e-15);
  EXPECT_DOUBLE_EQ(particleConductivity(p, 0.0, 0.0), 0.184);  // nothing left: keeps wood's
}

TEST(Conduction, Eq18) {
  // k_mean A_b / L with k_mean the mean of both ends.
  const double G = bondConductance(0.2, 0.1, 50e-6, 260e-6);
  EXPECT_NEAR(G, 0.15 * kPi * 50e-6 * 50e-6 / 260e-6, 1e-18);
  EXPECT_DOUBLE_EQ(bondHeatFlow(G, 300, 400), G * 100);
  EXPECT_DOUBLE_EQ(bondHeatFlow(G, 400, 300), -G * 100);
}

TEST(ExternalHeat, Eqs17And31And32) {
  // Eq. 32 with e_p = 0.9, B = 0.667: DESIGN.md's ~0.965 (here to 5e-4).
  EXPECT_NEAR(bulkEmissivity(0.9, 0.667), 0.965, 5e-4);
  ExternalHeatParams p;
  p.bedTemperature = 1173;
  p.emissivityBed = 0.9;
  p.emissivitySurface = 0.8;
  // At T = T_b, Eq. 31 is 4 sigma T^3 / (1/eps_b + 1/eps_s - 1).
  const double hr = 4 * 5.670e-8 * std::pow(1173.0, 3) / (1 / 0.9 + 1 / 0.8 - 1);
  EXPECT_NEAR(radiativeHtc(p, 1173), hr, 1e-9 * hr);
  // Heat flows from the bed into a colder particle: A (h + h_rad) (T_b - T).
  const double A = 1e-7, T = 500;
  EXPECT_NEAR(externalHeat(p, A, T), A * (550 + radiativeHtc(p, T)) * (1173 - T), 1e-15);
  EXPECT_GT(externalHeat(p, A, T), 0);
  p.radiation = false;
  EXPECT_DOUBLE_EQ(radiativeHtc(p, T), 0);
}

TEST(Drying, HeatLimitedAtTvap) {
  const DryingParams p;
  const double C = 2e-5;  // J/K
  // Below T_vap nothing evaporates.
  DryingStep d = dryingStep(p, 1e-9, C, 372.0);
  EXPECT_DOUBLE_EQ(d.temperature, 372.0);
  EXPECT_DOUBLE_EQ(d.evaporated, 0.0);
  // Excess 2 K x C = 4e-5 J evaporates 4e-5 / 2257e3 kg; the particle stays at 373 K.
  d = dryingStep(p, 1e-9, C, 375.0);
  EXPECT_DOUBLE_EQ(d.temperature, 373.0);
  EXPECT_NEAR(d.evaporated, 4e-5 / 2257e3, 1e-24);
  // Too little moisture: all goes, the rest heats above T_vap; energy is conserved.
  const double m = 1e-12;
  d = dryingStep(p, m, C, 375.0);
  EXPECT_DOUBLE_EQ(d.evaporated, m);
  EXPECT_NEAR(C * (d.temperature - 373) + m * 2257e3, C * 2.0, 1e-18);
}

TEST(Pyrolysis, ExactOverAStepAtFixedT) {
  const PyrolysisParams p;
  const double T = 700, m = 1e-8;
  const PyrolysisRates r = pyrolysisRates(p, T);
  // Table 1 by hand at 700 K.
  EXPECT_NEAR(r.toChar, 1.08e7 * std::exp(-121e3 / (8.314 * T)), 1e-12 * r.toChar);
  EXPECT_NEAR(r.toTar, 2.0e8 * std::exp(-133e3 / (8.314 * T)), 1e-12 * r.toTar);
  EXPECT_NEAR(r.toGas, 1.3e8 * std::exp(-140e3 / (8.314 * T)), 1e-12 * r.toGas);
  // One step of 10 s equals two of 5 s (exact integration, 1e-14 relative) and m e^{-K t}.
  const PyrolysisStep one = pyrolysisStep(p, m, T, 10.0);
  const PyrolysisStep a = pyrolysisStep(p, m, T, 5.0);
  const PyrolysisStep b = pyrolysisStep(p, m - a.biomassConsumed, T, 5.0);
  EXPECT_NEAR(one.biomassConsumed, a.biomassConsumed + b.biomassConsumed, 1e-14 * m);
  EXPECT_NEAR(one.charFormed, a.charFormed + b.charFormed, 1e-14 * m);
  EXPECT_NEAR(m - one.biomassConsumed, m * std::exp(-r.total() * 10.0), 1e-14 * m);
  // Split in the ratio of the rates; mass conserved.
  EXPECT_NEAR(one.charFormed / one.biomassConsumed, r.toChar / r.total(), 1e-14);
  EXPECT_NEAR(one.charFormed + one.volatiles, one.biomassConsumed, 1e-22);
  // Any step is stable: at 1e6 s all biomass is gone, none is created.
  const PyrolysisStep huge = pyrolysisStep(p, m, 1173, 1e6);
  EXPECT_DOUBLE_EQ(huge.biomassConsumed, m);
}

TEST(Shrinkage, Eqs33To37) {
  const ShrinkageParams p;  // alpha 0.375, phi0 0
  const double m0 = 1e-8, mM0 = 0.08 * m0, mB0 = 0.92 * m0;
  EXPECT_DOUBLE_EQ(particlePorosity(p, m0, mM0, mB0, mM0, mB0), 0.0);
  // Fully converted: loss = 1, phi = alpha; a char yield Y gives r/r0 = (Y / (1 - alpha))^{1/3}.
  const double Y = 0.17;
  const double phi = particlePorosity(p, m0, mM0, mB0, 0, 0);
  EXPECT_NEAR(phi, 0.375, 1e-15);
  EXPECT_NEAR(shrunkRadius(p, 130e-6, m0, Y * m0, phi) / 130e-6, std::cbrt(Y / 0.625), 1e-14);
  EXPECT_DOUBLE_EQ(bondShrinkFactor(1, 3, 2, 2), 1.0);
  EXPECT_DOUBLE_EQ(bondShrinkFactor(1, 1, 2, 2), 0.5);
}

TEST(ParticleConversion, StepBooksEveryJoule) {
  ConversionLaws L;
  L.external.bedTemperature = 1173;
  ConversionFlows f;
  const ParticleThermo s{360, 1e-10, 1e-8, 2e-9};  // moist, below T_vap
  const ParticleThermo n = conversionStep(L, s, 2e-7, 3e-3, 1e-3, f);
  // sensible + latent + reaction = external + conducted heat (rounding: 1e-12 relative).
  EXPECT_NEAR(f.sensible + f.latent + f.reaction, f.heatIn + f.conducted, 1e-12 * (f.heatIn + f.conducted));
  // Mass: what left is evaporated moisture + volatiles.
  EXPECT_NEAR((s.moisture + s.biomass + s.charMass) - (n.moisture + n.biomass + n.charMass), f.evaporated + f.volatiles,
              1e-22);
  EXPECT_GT(n.temperature, s.temperature);
}

// Two particles joined by one bond, no external heat: the explicit step is T_d <- (1 - 2 G dt / C) T_d
// for the difference and keeps the mean (equal C, constant c): exact to rounding after 100 steps.
TEST(TransportPass, TwoParticleBondMatchesTheDiscreteSolution) {
  Scene scene;
  scene.thermal.mechanics = false;
  scene.thermal.thermal = true;
  scene.thermal.laws.species.heatCapacity = HeatCapacityLaw::Constant;
  scene.thermal.moistureFraction = 0;
  scene.particles.resize(2);
  scene.particles[0].position = {0, 0, 0};
  scene.particles[1].position = {260e-6, 0, 0};
  for (auto& p : scene.particles) p.radius = 130e-6;
  scene.bonds.push_back({0, 1, 60e-6, 0.0, 0});
  TransportState st = makeTransportState(scene);
  st.temperature = {300, 500};
  TransportPass pass(st, scene);
  const double m = 1200 * 4.0 / 3.0 * kPi * std::pow(130e-6, 3), C = m * 1800;
  const double G = bondConductance(0.184, 0.184, 60e-6, 260e-6);
  const double dt = 0.2 * C / G;
  for (int k = 0; k < 100; ++k) pass.step(dt);
  const double diff = 200 * std::pow(1 - 2 * G * dt / C, 100);
  EXPECT_NEAR(st.temperature[1] - st.temperature[0], diff, 1e-9);
  EXPECT_NEAR(st.temperature[1] + st.temperature[0], 800, 1e-9);
  EXPECT_NEAR(st.sensible, 0.0, 1e-12 * C * 100);  // conduction moves heat, adds none
  // The stability limit of each particle is C / G.
  EXPECT_NEAR(transportLimit(st, scene).dt, C / G, 1e-12 * C / G);
}

// The same network gives the same numbers whatever the number of threads (fixed reduction tree).
TEST(TransportPass, IndependentOfThreadCount) {
  Scene scene;
  scene.thermal.mechanics = false;
  scene.thermal.thermal = scene.thermal.chemistry = scene.thermal.shrinkage = true;
  scene.thermal.laws.external.bedTemperature = 1173;
  const int n = 30;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < 4; ++k) {
        ParticleSpec p;
        p.position = {i * 250e-6, j * 250e-6, k * 250e-6};
        p.radius = 130e-6;
        p.externalArea = (i == 0 || j == 0 || k == 0) ? 6e-8 : 0.0;
        scene.particles.push_back(p);
      }
  const auto id = [&](int i, int j, int k) { return static_cast<std::uint32_t>((i * n + j) * 4 + k); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < 4; ++k) {
        if (i + 1 < n) scene.bonds.push_back({id(i, j, k), id(i + 1, j, k), 70e-6, 0.0, 0});
        if (j + 1 < n) scene.bonds.push_back({id(i, j, k), id(i, j + 1, k), 70e-6, 0.0, 0});
        if (k + 1 < 4) scene.bonds.push_back({id(i, j, k), id(i, j, k + 1), 70e-6, 0.0, 0});
      }
  const auto run = [&](int threads) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
    TransportState st = makeTransportState(scene);
    TransportPass pass(st, scene);
    const double dt = 0.5 * transportLimit(st, scene).dt;
    for (int s = 0; s < 200; ++s) pass.step(dt);
    return st;
  };
  const TransportState a = run(1), b = run(2);
  EXPECT_EQ(a.temperature, b.temperature);
  EXPECT_EQ(a.charMass, b.charMass);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.heatIn, b.heatIn);
  // And the balance closes (rounding over 200 steps: 1e-9 of the heat in).
  EXPECT_NEAR(a.heatIn, a.sensible + a.latent + a.reaction, 1e-9 * a.heatIn);
}

}  // namespace
}  // namespace pbpm
