// Runs with transport through bpm-run's entry point: a transport-only bonded block (thermal,
// drying, pyrolysis, shrinkage of radii/bonds/areas) and the coupled run (mechanics + transport +
// shrinkage, multi-rate, mass-scaled mechanics), each checked for mass and energy closure, the
// physics it must show, and a --restart that continues bit for bit on the CPU.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "crushed_block.h"
#include "results_read.h"
#include "scratch_dir.h"
#include "solver/io/results_h5.h"
#include "solver/io/run.h"
#include "solver/conversion/transport.h"
#include "same_bytes.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;

// A 6 x 6 x 6 bonded block of 130 um particles in a 1173 K bed, every particle exposed (area 4 pi
// r0^2: uniform heating, the block shrinks as one), 8 wt% moisture.
const char* kBlock = R"(
format_version = 1
[physics]
thermal = true
chemistry = true
shrinkage = true
particle_contacts = true
[[particle_material]]
name = "wood"
[[block]]
size = [6, 6, 6]
radius = 130e-6
spacing = 262e-6
bond_radius = 60e-6
bond_reach = 1.5
jitter = 0.0
seed = 7
[thermal]
dt_fraction_of_limit = 0.5
bed_temperature = 1173.0
external_area = "sphere"
[output]
history_every_time = 0.01
checkpoint_every_wall_seconds = 0.0
)";

fs::path dir() {
  static const fs::path d = test::scratchDir("pbpm_transport_");
  return d;
}

RunSummary run(const std::string& text, const std::string& name, const std::string& restart = "") {
  const fs::path scene = dir() / (name + ".toml");
  std::ofstream(scene) << text;
  RunOptions o;
  o.scene = scene.string();
  o.out = (dir() / (name + ".h5")).string();
  o.restart = restart.empty() ? "" : (dir() / (restart + ".h5")).string();
  o.quiet = true;
  return runScene(o);
}

using test::sameBytes;

void expectSameTransport(const std::string& a, const std::string& b) {
  const Checkpoint x = readCheckpoint((dir() / (a + ".h5")).string()), y = readCheckpoint((dir() / (b + ".h5")).string());
  ASSERT_TRUE(x.transport && y.transport);
  const TransportState &s = *x.transport, &t = *y.transport;
  EXPECT_EQ(s.step, t.step);
  EXPECT_EQ(s.time, t.time);
  EXPECT_TRUE(sameBytes(s.temperature, t.temperature));
  EXPECT_TRUE(sameBytes(s.moisture, t.moisture));
  EXPECT_TRUE(sameBytes(s.biomass, t.biomass));
  EXPECT_TRUE(sameBytes(s.charMass, t.charMass));
  EXPECT_TRUE(sameBytes(s.radius, t.radius));
  EXPECT_TRUE(sameBytes(s.bondRadius, t.bondRadius));
  EXPECT_TRUE(sameBytes(s.bondIntact, t.bondIntact));
  EXPECT_EQ(s.heatIn, t.heatIn);
  EXPECT_TRUE(sameBytes(x.state.particles.position, y.state.particles.position));
  EXPECT_TRUE(sameBytes(x.state.particles.velocity, y.state.particles.velocity));
  EXPECT_TRUE(sameBytes(x.state.bonds.shearForce, y.state.bonds.shearForce));
  ASSERT_EQ(x.history.names, y.history.names);
  ASSERT_EQ(x.history.rows(), y.history.rows());
  for (std::size_t c = 0; c < x.history.columns.size(); ++c)
    EXPECT_TRUE(sameBytes(x.history.columns[c], y.history.columns[c])) << x.history.names[c];
}

TEST(TransportRun, TransportOnlyBlockConvertsShrinksAndRestartsBitwise) {
  std::string text = kBlock;
  text.replace(text.find("[physics]\n"), 10, "[physics]\nmechanics = false\n");
  const RunSummary a = run(text + "[time]\nend_time = 2.0\n", "only-a");
  EXPECT_EQ(a.stopReason, "end_time");
  EXPECT_LT(std::fabs(a.energyResidual), 1e-10);
  // Full conversion at 1173 K: char yield ~0.12-0.15 of the wet mass (single-particle reference 0.1469).
  EXPECT_GT(a.massRatio, 0.10);
  EXPECT_LT(a.massRatio, 0.17);
  test::H5File h((dir() / "only-a.h5").string());
  const std::vector<double> vol = h.read("/history/particle_volume"), area = h.read("/history/external_area");
  // Eqs. 33-35: r/r0 = (Y / (1 - alpha))^{1/3}: the volume ratio is Y / 0.625.
  EXPECT_NEAR(vol.back() / vol.front(), a.massRatio / 0.625, 1e-3 * a.massRatio);
  EXPECT_NEAR(area.back() / area.front(), std::pow(a.massRatio / 0.625, 2.0 / 3.0), 1e-3);
  // Interrupted at step 10, continued: the same state and history bit for bit.
  run(text + "[time]\nend_time = 2.0\n[stop]\nmax_steps = 10\n", "only-b");
  const RunSummary c = run(text + "[time]\nend_time = 2.0\n", "only-c", "only-b");
  EXPECT_EQ(c.totalSteps, a.totalSteps);
  expectSameTransport("only-a", "only-c");
}

// The steepest gradient of the 1173 K runs, in its simplest form: a bonded chain of 30 particles
// at 300 K whose first particle alone faces the 1173 K bed (h = 550 plus radiation: its neighbours
// end up hundreds of kelvin apart). Heat only (no chemistry), at 0.9 x the explicit stability
// limit: each step is a convex combination of the old temperatures and the bed's, so every
// temperature stays within [300, 1173] K, never falls, and stays ordered along the chain (hotter
// nearer the exposed end): the discrete maximum principle the step limit is chosen for.
TEST(TransportRun, SteepGradientStaysBoundedAndMonotoneAtNineTenthsOfTheLimit) {
  std::string text = R"(
format_version = 1
[physics]
mechanics = false
thermal = true
[[particle_material]]
name = "wood"
)";
  const int n = 30;
  for (int k = 0; k < n; ++k) {
    char b[200];
    std::snprintf(b, sizeof b, "[[particle]]\nposition = [%.9g, 0.0, 0.0]\nradius = 130e-6\nexternal_area = %s\n",
                  k * 262e-6, k == 0 ? "2.1e-7" : "0.0");
    text += b;
  }
  for (int k = 0; k + 1 < n; ++k) text += "[[bond]]\nparticles = [" + std::to_string(k) + ", " + std::to_string(k + 1) + "]\nradius = 60e-6\n";
  text += "[thermal]\ndt_fraction_of_limit = 0.9\nbed_temperature = 1173.0\nexternal_area = \"structure\"\n"
          "[time]\nend_time = 3.0\n[output]\nsnapshot_every_steps = 1\nhistory_every_steps = 1\ncheckpoint_every_wall_seconds = 0.0\n";
  const RunSummary r = run(text, "chain");
  EXPECT_EQ(r.stopReason, "end_time");
  test::H5File h((dir() / "chain.h5").string());
  std::vector<double> prev(n, 300.0);
  std::size_t snapshots = 0;
  double firstGap = 0;
  for (int s = 0;; ++s) {
    char name[64];
    std::snprintf(name, sizeof name, "/snapshots/%06d/particles/temperature", s);
    std::vector<double> t;
    try {
      t = h.read(name);
    } catch (const std::runtime_error&) {
      break;
    }
    ASSERT_EQ(t.size(), std::size_t(n));
    for (int k = 0; k < n; ++k) {
      ASSERT_GE(t[k], 300.0 - 1e-9) << s << " " << k;
      ASSERT_LE(t[k], 1173.0 + 1e-9) << s << " " << k;
      ASSERT_GE(t[k], prev[k] - 1e-9) << "temperature fell at snapshot " << s << ", particle " << k;
      if (k) {
        ASSERT_LE(t[k], t[k - 1] + 1e-9) << "order broken at snapshot " << s << ", particle " << k;
      }
    }
    firstGap = std::max(firstGap, t[0] - t[1]);
    prev = t;
    ++snapshots;
  }
  std::printf("chain: %zu snapshots, largest neighbour difference %.0f K, end %.0f .. %.0f K\n", snapshots, firstGap,
              prev[n - 1], prev[0]);
  EXPECT_GT(snapshots, 20u);  // every step (0.11 s each here)
  EXPECT_GT(firstGap, 300.0);  // a steep front: neighbours hundreds of kelvin apart
}

// Halving the transport step changes the final mass ratio by < 0.1 % (the conversion issue's
// criterion; the explicit step is first order in dt).
TEST(TransportRun, HalvingTheTransportStepChangesTheMassRatioBelow1e3) {
  std::string text = kBlock;
  text.replace(text.find("[physics]\n"), 10, "[physics]\nmechanics = false\n");
  text += "[time]\nend_time = 0.5\n";
  const RunSummary a = run(text, "dt-full");
  std::string half = text;
  half.replace(half.find("dt_fraction_of_limit = 0.5"), 26, "dt_fraction_of_limit = 0.25");
  const RunSummary b = run(half, "dt-half");
  std::printf("t = 0.5 s: mass ratio %.6f (dt %.4g s) vs %.6f (dt %.4g s): relative change %.2e\n", a.massRatio,
              a.transportDt, b.massRatio, b.transportDt, std::fabs(a.massRatio / b.massRatio - 1));
  EXPECT_LT(std::fabs(a.massRatio / b.massRatio - 1), 1e-3);
  EXPECT_NE(a.massRatio, b.massRatio);
}

// The char onset and the breakage statistic on hand-set values: X_C = char / (moisture + biomass +
// char) reaches 0.1 at the step it is first marked; a bond's onset is its earlier particle's.
TEST(TransportRun, CharOnsetAndBreakagesAfterIt) {
  TransportState st;
  st.temperature.assign(4, 300.0);
  st.moisture.assign(4, 0.0);
  st.biomass = {1.0, 0.95, 0.8, 1.0};
  st.charMass = {0.0, 0.05, 0.2, 0.0};  // X_C = 0, 0.05, 0.2, 0
  st.pair = {{0, 1}, {1, 2}, {2, 3}, {0, 3}};
  st.time = 1.0;
  markCharOnset(st);
  EXPECT_EQ(st.charOnset, (std::vector<double>{-1, -1, 1.0, -1}));
  st.time = 2.0;
  st.charMass[1] = 0.11;      // X_C = 0.104
  st.charMass[2] = 0.9;       // already marked: keeps t = 1
  markCharOnset(st);
  EXPECT_EQ(st.charOnset[1], 2.0);
  EXPECT_EQ(st.charOnset[2], 1.0);
  // bond 1 (onset 1.0) at 1.3: within; bond 2 (onset 1.0) at 1.6: after the window;
  // bond 0 (onset 2.0) at 2.5: within (the edge counts); bond 3 (no onset): before; bond 0 at 1.9: before.
  const OnsetStatistic s = breakagesAfterCharOnset(st, {1, 2, 0, 3, 0}, {1.3, 1.6, 2.5, 4.0, 1.9}, 0.5);
  EXPECT_EQ(s.breakages, 5u);
  EXPECT_EQ(s.withinWindow, 2u);
  EXPECT_EQ(s.beforeOnset, 2u);
}

TEST(TransportRun, CoupledBlockShrinksUnderItsBondsAndRestartsBitwise) {
  // Mass scaling 1e6: the mechanical step is 1000 x the unscaled one, still ~100 per transport step.
  std::string text = std::string(kBlock) +
                     "[time]\ndt_fraction_of_critical = 0.5\nend_time = 0.6\nmass_scaling = 1e6\n"
                     "[damping]\nkind = \"local\"\ncoefficient = 0.3\n";
  const RunSummary a = run(text, "coupled-a");
  EXPECT_EQ(a.stopReason, "end_time");
  std::printf("coupled block: %llu mechanical steps, transport every %.0f, mass ratio %.4f, %llu of %llu bonds broken, "
              "energy residual %.3g\n",
              static_cast<unsigned long long>(a.totalSteps), a.transportDt / a.dt, a.massRatio,
              static_cast<unsigned long long>(a.brokenBonds), static_cast<unsigned long long>(a.bonds), a.energyResidual);
  EXPECT_GT(a.transportDt / a.dt, 10.0);
  EXPECT_LT(std::fabs(a.energyResidual), 1e-10);
  EXPECT_LT(a.massRatio, 0.2);
  // The bonds pulled the block together: its bounding box follows the particles' shrinkage
  // (Eq. 36 keeps l_b / (r_i + r_j)), within 3 % of (Y / 0.625)^{1/3}.
  test::H5File h((dir() / "coupled-a.h5").string());
  const std::vector<double> x0 = h.read("/snapshots/000000/particles/position"), x1 = h.read(h.lastSnapshot() + "/particles/position");
  const auto extent = [](const std::vector<double>& x) {
    double lo = 1e9, hi = -1e9;
    for (std::size_t k = 0; k < x.size(); k += 3) lo = std::min(lo, x[k]), hi = std::max(hi, x[k]);
    return hi - lo;
  };
  const double expected = std::cbrt(a.massRatio / 0.625);
  EXPECT_NEAR(extent(x1) / extent(x0), expected, 0.03 * expected);
  // No bond broke: one fragment holding all the mass, and every particle's fragment id is 0.
  EXPECT_EQ(h.read("/history/fragments").back(), 1.0);
  EXPECT_DOUBLE_EQ(h.read("/history/largest_fragment_fraction").back(), 1.0);
  for (const double id : h.read(h.lastSnapshot() + "/particles/fragment")) EXPECT_EQ(id, 0.0);
  // Every particle converted, so every one has its char onset (X_C >= 0.1) inside the run.
  const std::vector<double> onset = h.read(h.lastSnapshot() + "/particles/char_onset_time");
  ASSERT_EQ(onset.size(), x1.size() / 3);
  for (const double t : onset) {
    EXPECT_GT(t, 0.0);
    EXPECT_LE(t, 0.6);
  }
  run(text + "[stop]\nmax_steps = 1500\n", "coupled-b");
  const RunSummary c = run(text, "coupled-c", "coupled-b");
  EXPECT_EQ(c.totalSteps, a.totalSteps);
  expectSameTransport("coupled-a", "coupled-c");
}

// The Verlet skin is a speed setting only: a pair inside the list but not touching adds exact
// zeros and keeps no spring, and the list is rebuilt before any pair outside it can touch, so a
// coupled run that shrinks, breaks bonds and presses platens is the same bit for bit with the
// default skin (0.1 x the mean radius) and one five times wider, with fewer neighbour builds.
TEST(TransportRun, TheVerletSkinChangesTheNeighbourBuildsAndNothingElse) {
  const RunSummary a = run(test::kCrushedBlock, "skin-default");
  const RunSummary b = run(std::string(test::kCrushedBlock) + "[contact]\nskin = 65e-6\n", "skin-wide");
  std::printf("crushed block: %llu steps, %llu of %llu bonds broken, mass ratio %.4f; neighbour builds %llu with the "
              "default skin, %llu with 65 um\n",
              static_cast<unsigned long long>(a.totalSteps), static_cast<unsigned long long>(a.brokenBonds),
              static_cast<unsigned long long>(a.bonds), a.massRatio, static_cast<unsigned long long>(a.neighbourBuilds),
              static_cast<unsigned long long>(b.neighbourBuilds));
  EXPECT_GT(a.brokenBonds, 0u);
  EXPECT_LT(a.massRatio, 0.5);
  EXPECT_LT(b.neighbourBuilds, a.neighbourBuilds);
  EXPECT_EQ(a.brokenBonds, b.brokenBonds);
  expectSameTransport("skin-default", "skin-wide");
}

}  // namespace
}  // namespace pbpm
