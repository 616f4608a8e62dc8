// The conversion validation scenes (data/scenes/validation/single-particle-*.toml), run through
// bpm-run's entry point and checked from the results file against an independent reference: the
// same equations (Eqs. 17-31, Table 1, Eq. 32 bed emissivity) integrated by an adaptive
// Dormand-Prince 5(4) at rtol 1e-10, with the drying plateau at T_vap = 373 K as a separate phase
// located by events (tests/reference/single_particle_ode.h). The solver steps explicitly with
// dt = 2e-4 s, 1/600 of the particle's thermal time constant C/(A h) ~ 0.12 s: its first-order
// error is ~dt/(2 tau) ~ 1e-3 of the temperature span during heat-up, and the kinetics (exact at
// fixed T) inherit it through T. Tolerances: temperature 0.2 % of the span T_bed - T0 (the
// conversion issue asks 3 %; measured 2.7e-4, with margin for the plateau edges, which the solver resolves to a
// step), mass ratio 1e-3 and char 5e-4 of the initial mass, final char within 0.5 %; energy closure
// (heat in = sensible + latent + reaction) 1e-6 and mass closure exact to rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "reference/single_particle_ode.h"
#include "results_read.h"
#include "scratch_dir.h"
#include "solver/io/run.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

fs::path outDir() {
  static const fs::path d = test::scratchDir("pbpm_conversion_");
  return d;
}

std::string runConversionScene(const std::string& name) {
  RunOptions o;
  o.scene = std::string(PBPM_SOURCE_DIR) + "/data/scenes/validation/" + name + ".toml";
  o.out = (outDir() / (name + ".h5")).string();
  o.quiet = true;
  const RunSummary s = runScene(o);
  EXPECT_EQ(s.stopReason, "end_time");
  EXPECT_TRUE(s.transport);
  std::printf("%s: %llu steps in %.2f s wall; final mass ratio %.6f; energy residual %.3g of heat in\n", name.c_str(),
              static_cast<unsigned long long>(s.steps), s.wallSeconds, s.massRatio, s.energyResidual);
  return o.out;
}

void compareWithReference(const std::string& name, double Tbed) {
  const std::string file = runConversionScene(name);
  test::H5File h(file);
  const std::vector<double> t = h.read("/history/time"), T = h.read("/history/core_temperature"),
                            ratio = h.read("/history/mass_ratio"), charMass = h.read("/history/char_mass"),
                            moisture = h.read("/history/moisture_mass"), total = h.read("/history/total_mass"),
                            heatIn = h.read("/history/heat_in"), residual = h.read("/history/energy_residual");
  ASSERT_GT(t.size(), 100u);
  const double r0 = 130e-6, m0 = 1200 * 4.0 / 3.0 * kPi * r0 * r0 * r0;
  reference::SingleParticleParams p;
  p.T_bed = Tbed;
  p.h = 550;
  p.area = 4 * kPi * r0 * r0;
  reference::SingleParticleState s0;
  s0.T = 300;
  s0.mM = 0.08 * m0;
  s0.mB = 0.92 * m0;
  const reference::SingleParticleReference ref(p, s0);
  const reference::SingleParticleSolution sol = ref.solve(t.back(), t);
  ASSERT_EQ(sol.samples.size(), t.size());
  double maxT = 0, maxRatio = 0, maxChar = 0, maxResidual = 0;
  std::size_t atT = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const reference::SingleParticleSample& q = sol.samples[k];
    const double eT = std::fabs(T[k] - q.T) / (Tbed - 300);
    if (eT > maxT) maxT = eT, atT = k;
    maxRatio = std::max(maxRatio, std::fabs(ratio[k] - q.mass() / m0));
    maxChar = std::max(maxChar, std::fabs(charMass[k] - q.mC) / m0);
    if (heatIn[k] > 0) maxResidual = std::max(maxResidual, std::fabs(residual[k]) / heatIn[k]);
    EXPECT_NEAR(total[k] / total[0], ratio[k], 1e-14);  // mass ratio = m(t)/m(0) of the total column
  }
  const reference::SingleParticleSample& last = sol.samples.back();
  std::printf("%s: plateau %.4f-%.4f s (reference); max |dT| %.3g of the span (t = %.4g s), max |d mass ratio| %.3g, "
              "max |d char| %.3g m0; final char %.6f m0 (reference %.6f)\n",
              name.c_str(), sol.plateauStart, sol.plateauEnd, maxT, t[atT], maxRatio, maxChar, charMass.back() / m0,
              last.mC / m0);
  EXPECT_LT(maxT, 2e-3);  // measured 2.7e-4 (1173 K), 1.1e-4 (673 K)
  EXPECT_LT(maxRatio, 1e-3);  // measured 2.2e-4, 2.3e-6
  EXPECT_LT(maxChar, 5e-4);  // measured 3.1e-5, 8.7e-7
  EXPECT_NEAR(charMass.back() / last.mC, 1.0, 5e-3);
  EXPECT_LT(maxResidual, 1e-6);
  EXPECT_EQ(moisture.back(), 0.0);  // the plateau ended: all moisture gone
}

TEST(ConversionScenes, SingleParticle1173K) { compareWithReference("single-particle-1173K", 1173); }
TEST(ConversionScenes, SingleParticle673K) { compareWithReference("single-particle-673K", 673); }

}  // namespace
}  // namespace pbpm
