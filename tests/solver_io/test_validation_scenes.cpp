// The validation scenes of data/scenes/validation, run through the bpm-run entry point
// (pbpm::runScene, the program's own code path) and checked from the results file they write,
// as a researcher's script would: the analysis below reads only results.h5. The laws themselves
// are tested in code by tests/solver; this checks the scene files, the parser, the driver and the
// results layout end to end.
//
// Analytic references (material: R = 130 um, rho = 1200 kg/m^3, E = 160 MPa, nu = 0.3):
// - Hertz (Johnson 11.1): t_c = 2.87 (m*^2/(R* E*^2 v))^(1/5), F_max = (4/3) E* sqrt(R*) d^(3/2) with
//   d = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5). The 2.87 is 2.868 rounded (0.07 %). Tolerance 1 % (the
//   brief's); dt = t_c/2000, so the sampled peak and the crossing times are good to ~1e-6 and ~1e-4.
//   Contact start/end: the overlap is recovered from the contact energy (8/15) E* sqrt(R*) d^(5/2)
//   of the history row, and the crossing is extrapolated with the approach/rebound speed.
// - Bonds (Eqs. 1-4): EA/L, GA/L, GJ/L, EI/L, A = pi R_b^2, I = pi R_b^4/4, J = 2I, G = E/(2(1+nu));
//   tolerance 0.5 % (imposed strain 4e-5: geometric nonlinearity ~1e-9).
// - Failure (Eq. 5): sigma_max A in tension, tau_max J / R_b in torsion; tolerance 1 % (the load grows
//   by 2e-4 resp. 4e-5 of it per step).
// - Lattice: relative drift of the total energy < 1e-4 (the brief's).
#include <gtest/gtest.h>


#include <algorithm>
#include <cmath>
#include <filesystem>

#include "results_read.h"
#include "scratch_dir.h"
#include "solver/io/run.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;
constexpr double kR = 130e-6, kRho = 1200, kE = 160e6, kNu = 0.3;
const double kMass = kRho * 4.0 / 3.0 * kPi * kR * kR * kR;
const double kEstar = kE / (2 * (1 - kNu * kNu));  // two bodies of the same material

std::string scene(const std::string& name) {
  return std::string(PBPM_SOURCE_DIR) + "/data/scenes/validation/" + name + ".toml";
}

fs::path outDir() {
  static const fs::path d = test::scratchDir("pbpm_validation_");
  return d;
}

// Runs a validation scene quietly in the given precision ("" = the default, double); returns the
// results file.
std::string runValidation(const std::string& name, const std::string& precision = "") {
  RunOptions o;
  o.scene = scene(name);
  o.out = (outDir() / (name + (precision.empty() ? "" : "-" + precision) + ".h5")).string();
  o.quiet = true;
  o.precision = precision;
  const RunSummary s = runScene(o);
  EXPECT_NE(s.stopReason, "interrupted");
  EXPECT_EQ(s.precision, precision.empty() ? "double" : precision);
  test::H5File h(o.out);
  EXPECT_EQ(h.stringAttr("/", "precision"), s.precision);
  return o.out;
}

double tcHertz(double ms, double rs, double v) { return 2.87 * std::pow(ms * ms / (rs * kEstar * kEstar * v), 0.2); }
double peakHertz(double ms, double rs, double v) {
  const double d = std::pow(15 * ms * v * v / (16 * kEstar * std::sqrt(rs)), 0.4);
  return 4.0 / 3.0 * kEstar * std::sqrt(rs) * std::pow(d, 1.5);
}

struct Contact {
  double start = -1, end = -1, duration = 0;
};
// Contact interval from the history: rows with contact energy > 0; the overlap at the first and the
// last such row (from the Hertz energy) is extrapolated back/forward with the given speeds.
Contact contactInterval(const std::vector<double>& t, const std::vector<double>& energy, double rs, double vIn,
                        double vOut) {
  Contact c;
  const auto overlap = [&](double e) { return std::pow(e / (8.0 / 15.0 * kEstar * std::sqrt(rs)), 0.4); };
  std::size_t first = t.size(), last = 0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (energy[k] > 0) first = std::min(first, k), last = k;
  if (first == t.size() || last + 1 >= t.size()) return c;
  c.start = t[first] - overlap(energy[first]) / vIn;
  c.end = t[last] + overlap(energy[last]) / vOut;
  c.duration = c.end - c.start;
  return c;
}

struct HertzResult {
  double rebound, duration, peak;
};
HertzResult checkHertzPair(const std::string& name, double restitution, const std::string& precision = "") {
  const std::string f = runValidation(name, precision);
  test::H5File h(f);
  const auto t = h.read("/history/time"), ec = h.read("/history/contact_energy"), fmax = h.read("/history/max_particle_force");
  const std::string last = h.lastSnapshot();
  const auto v = h.read(last + "/particles/velocity");
  const double v0 = 0.2, rebound = (v[3] - v[0]) / v0;  // relative separation speed / approach speed
  const double ms = kMass / 2, rs = kR / 2;
  EXPECT_NEAR(rebound / restitution, 1.0, 0.01) << name;
  const Contact c = contactInterval(t, ec, rs, v0, rebound * v0);
  EXPECT_GT(c.duration, 0) << name << ": no complete contact in the history";
  const double peak = *std::max_element(fmax.begin(), fmax.end());
  std::printf("%s %s: rebound ratio %.6f (e = %.2f, error %.2e), duration %.5e s, peak force %.5e N\n",
              name.c_str(), precision.c_str(), rebound, restitution, rebound / restitution - 1, c.duration, peak);
  if (restitution == 1.0) {
    const double tc = tcHertz(ms, rs, v0), fp = peakHertz(ms, rs, v0);
    std::printf("  elastic: duration / t_c = %.6f, peak / analytic = %.6f\n", c.duration / tc, peak / fp);
    EXPECT_NEAR(c.duration / tc, 1.0, 0.01);
    EXPECT_NEAR(peak / fp, 1.0, 0.01);
  } else {
    // Damped: shorter peak than the elastic one, contact still of the Hertz time scale.
    EXPECT_LT(peak, peakHertz(ms, rs, v0));
    EXPECT_NEAR(c.duration / tcHertz(ms, rs, v0), 1.0, 0.2);
  }
  EXPECT_EQ(h.stringAttr("/", "stop_reason"), "end_time");
  EXPECT_EQ(h.attr("/", "complete"), 1.0);
  return {rebound, c.duration, peak};
}

// True when every particle position of every snapshot is a float widened to double: the state the
// file was written from was float (a double run's positions are not, after a few steps).
bool positionsAreFloats(const std::string& file) {
  test::H5File h(file);
  for (std::size_t k = 0; k < h.snapshots(); ++k)
    for (double x : h.read(h.snapshot(k) + "/particles/position"))
      if (double(float(x)) != x) return false;
  return true;
}

TEST(ValidationScenes, HertzImpactElastic) { checkHertzPair("hertz-impact", 1.0); }
TEST(ValidationScenes, HertzImpactRestitutionHalf) { checkHertzPair("hertz-impact-e05", 0.5); }
// Precision float (bpm-run --precision float). Against the analytic values the tolerances are the
// double test's (1 %: the 2.87 of t_c and the sampling); float adds rounding well inside them: the
// position quantum at |x| = 130 um is 2^-36 m = 1.5e-11 m, 2.4e-5 of the 0.6 um peak overlap, and
// each step's drift of 0.45 nm rounds by up to half a quantum; a random walk over the ~2000 contact
// steps is ~20 quanta, 5e-4 of the overlap. So against the double run the float run must agree to
// 2e-3 in duration and 1e-3 in rebound ratio and peak force (measured: 6.4e-4, 4.6e-5, 4.8e-5) —
// far tighter than the analytic tolerance, so a float-only error cannot hide in it.
TEST(ValidationScenes, HertzImpactElasticFloat) {
  const HertzResult f = checkHertzPair("hertz-impact", 1.0, "float");
  const HertzResult d = checkHertzPair("hertz-impact", 1.0);
  std::printf("hertz-impact float vs double: rebound %.2e, duration %.2e, peak %.2e\n", f.rebound / d.rebound - 1,
              f.duration / d.duration - 1, f.peak / d.peak - 1);
  EXPECT_NEAR(f.rebound / d.rebound, 1.0, 1e-3);
  EXPECT_NEAR(f.duration / d.duration, 1.0, 2e-3);
  EXPECT_NEAR(f.peak / d.peak, 1.0, 1e-3);
  EXPECT_TRUE(positionsAreFloats((outDir() / "hertz-impact-float.h5").string())) << "the float run did not run in float";
  EXPECT_FALSE(positionsAreFloats((outDir() / "hertz-impact.h5").string()));
}

TEST(ValidationScenes, WallImpactReboundIsRestitution) {
  const std::string f = runValidation("wall-impact");
  test::H5File h(f);
  const auto v = h.read(h.lastSnapshot() + "/particles/velocity");
  const double ratio = v[2] / 0.1;
  const auto fz = h.read("/history/wall0_force_z"), t = h.read("/history/time");
  const double peak = -*std::min_element(fz.begin(), fz.end());  // the wall is pushed down (-z)
  std::printf("wall-impact: rebound ratio %.6f (e = 0.5, error %.2e), peak wall force %.5e N (elastic %.5e N)\n", ratio,
              ratio / 0.5 - 1, peak, peakHertz(kMass, kR, 0.1));
  EXPECT_NEAR(ratio / 0.5, 1.0, 0.01);
  // The wall force history is the contact: it starts and ends, and is bounded by the elastic peak.
  EXPECT_GT(peak, 0.3 * peakHertz(kMass, kR, 0.1));
  EXPECT_LT(peak, peakHertz(kMass, kR, 0.1));
  EXPECT_EQ(fz.front(), 0.0);
  EXPECT_EQ(fz.back(), 0.0);
}

constexpr double kL = 260e-6, kRb = 50e-6;
constexpr double kG = kE / (2 * (1 + kNu));
constexpr double kA = kPi * kRb * kRb, kI = kPi * kRb * kRb * kRb * kRb / 4, kJ = 2 * kI;

struct Ends {
  std::vector<double> x, f, m;
  double time;
};
Ends finalEnds(const std::string& name, const std::string& precision = "") {
  test::H5File h(runValidation(name, precision));
  const std::string s = h.lastSnapshot();
  return {h.read(s + "/particles/position"), h.read(s + "/particles/force"), h.read(s + "/particles/torque"),
          h.attr(s, "time")};
}

// Stiffness of one bond mode from the final snapshot of its scene, and the analytic value.
struct Stiffness {
  double k, ref;
};
Stiffness bondStiffness(const std::string& mode, const std::string& precision = "") {
  const Ends e = finalEnds("bond-modes-" + mode, precision);
  Stiffness s{};
  if (mode == "tension") s = {-e.f[3] / (e.x[3] - kL), kE * kA / kL};
  else if (mode == "shear") s = {-e.f[4] / e.x[4], kG * kA / kL};
  else if (mode == "torsion") s = {-e.m[3] / (4.0 * e.time), kG * kJ / kL};  // relative spin 4 rad/s
  else s = {-e.m[5] / (4.0 * e.time), kE * kI / kL};
  std::printf("%-7s %-6s k = %.6e, analytic %.6e, error %.2e\n", mode.c_str(), precision.c_str(), s.k, s.ref,
              s.k / s.ref - 1);
  return s;
}
const char* const kModes[] = {"tension", "shear", "torsion", "bending"};

TEST(ValidationScenes, BondStiffnesses) {
  for (const char* mode : kModes) {
    const Stiffness s = bondStiffness(mode);
    EXPECT_NEAR(s.k / s.ref, 1.0, 0.005) << mode;
  }
}

// Precision float: the double test's 0.5 % against the analytic stiffness. Float's share: the
// imposed 1e-8 m is 340 position quanta (2^-35 m at 260 um), so the bond length rounds to <= 1.5e-3
// of the displacement in tension; shear displaces from 0 (fine quanta), and torsion and bending
// accumulate 100 increments of relative rounding 6e-8. Against the double run: 2e-3 (measured:
// tension 8.1e-5, the others <= 2.5e-6).
TEST(ValidationScenes, BondStiffnessesFloat) {
  for (const char* mode : kModes) {
    const Stiffness f = bondStiffness(mode, "float"), d = bondStiffness(mode);
    EXPECT_NEAR(f.k / f.ref, 1.0, 0.005) << mode;
    EXPECT_NEAR(f.k / d.k, 1.0, 2e-3) << mode;
    EXPECT_NE(f.k, d.k) << mode << ": the float run gave the double run's stiffness to the last bit";
  }
  EXPECT_TRUE(positionsAreFloats((outDir() / "bond-modes-tension-float.h5").string()));
}

TEST(ValidationScenes, BondBreakLoadsAreEq5) {
  {
    test::H5File h(runValidation("bond-modes-break-tension"));
    const auto f = h.read("/history/max_particle_force");
    const double peak = *std::max_element(f.begin(), f.end()), ref = 30e6 * kA;
    const auto mode = h.read("/events/broken_bonds/mode"), pos = h.read("/events/broken_bonds/position");
    std::printf("tension failure %.6e N, Eq. 5 %.6e N, error %.2e, strain at break %.4f\n", peak, ref, peak / ref - 1,
                2 * pos[0] / kL - 1);
    EXPECT_NEAR(peak / ref, 1.0, 0.01);
    ASSERT_EQ(mode.size(), 1u);
    EXPECT_EQ(mode[0], 1.0);                                 // kBondBrokeNormal
    EXPECT_NEAR(2 * pos[0] / kL - 1, 30e6 / kE, 0.01);       // failure strain sigma_max / E = 18.75 %
    EXPECT_EQ(h.stringAttr("/", "stop_reason"), "broken_bond_fraction");
    EXPECT_EQ(h.read("/history/broken_bonds").back(), 1.0);
  }
  {
    test::H5File h(runValidation("bond-modes-break-torsion"));
    const auto m = h.read("/history/max_particle_torque");
    const double peak = *std::max_element(m.begin(), m.end()), ref = 30e6 * kJ / kRb;
    const auto mode = h.read("/events/broken_bonds/mode");
    std::printf("torsion failure %.6e N m, Eq. 5 %.6e N m, error %.2e\n", peak, ref, peak / ref - 1);
    EXPECT_NEAR(peak / ref, 1.0, 0.01);
    ASSERT_EQ(mode.size(), 1u);
    EXPECT_EQ(mode[0], 2.0);  // kBondBrokeShear
  }
}

// The undamped lattice's total energy over 1e5 steps: drift (mean of the last tenth against the
// first tenth) and largest deviation, relative to E0.
void checkLatticeEnergy(const std::string& scene, const std::string& precision, double driftLimit,
                        double deviationLimit) {
  test::H5File h(runValidation(scene, precision));
  const auto e = h.read("/history/total_energy"), step = h.read("/history/step"), bond = h.read("/history/bond_energy");
  ASSERT_EQ(step.back(), 100000.0);
  const double e0 = e.front();
  double first = 0, last = 0, maxDev = 0;
  int nf = 0, nl = 0;
  for (std::size_t k = 1; k < e.size(); ++k) {
    maxDev = std::max(maxDev, std::fabs(e[k] / e0 - 1));
    if (step[k] <= 10000) first += e[k], ++nf;
    if (step[k] > 90000) last += e[k], ++nl;
  }
  const double drift = std::fabs(last / nl - first / nf) / e0;
  std::printf("%s %s: %zu records, E0 = %.5e J, drift %.2e, max deviation %.2e, final bond energy %.2e of E0\n",
              scene.c_str(), precision.empty() ? "double" : precision.c_str(), e.size(), e0, drift, maxDev,
              bond.back() / e0);
  EXPECT_LT(drift, driftLimit);
  EXPECT_LT(maxDev, deviationLimit);
  EXPECT_GT(*std::max_element(bond.begin(), bond.end()), 0.1 * e0);  // the bonds are loaded
  EXPECT_EQ(h.read("/history/broken_bonds").back(), 0.0);
}

TEST(ValidationScenes, BondedLatticeEnergyDoesNotDrift) { checkLatticeEnergy("bonded-lattice", "", 1e-4, 1e-3); }
// Float does not meet the 1e-4 drift limit on an undamped lattice (measured): its positions resolve
// ~1e-10 m at millimetre coordinates (ulp 6e-8 of the position), while the lattice's vibrations at
// 1 mm/s have amplitudes of ~1.5 nm (v / omega, omega = sqrt(k / m) = 6.6e5 rad/s). There the
// energy error reached 230 E0 over 1e5 steps; with 0.1 m/s velocities (amplitudes ~150 nm) it is
// drift 6.3e-3, largest deviation 1.2e-2 (double: 1.2e-6, 5.4e-4); 2.4e-3 and 6.0e-3 while the bond
// law stored last step's axis instead of taking it from x - v dt (docs/solver.md: the float
// rounding of the drift then enters the frame rotation). This test keeps float at least that good
// (limits 1.6x and 2x above the measurement); use double for small-amplitude undamped dynamics.
TEST(ValidationScenes, BondedLatticeFloatEnergyErrorStaysBounded) {
  checkLatticeEnergy("bonded-lattice-fast", "float", 1e-2, 2.5e-2);
}

// Mixed precision (particles double, bonds float with the stretch formed in double: models/bond.h)
// meets double's criterion on both lattices (measured: drift 3.3e-7 / 2.5e-6, largest deviation
// 5.4e-4 in both; double 1.2e-6 / 2.1e-6).
TEST(ValidationScenes, BondedLatticeMixedEnergyDoesNotDrift) {
  checkLatticeEnergy("bonded-lattice", "mixed", 1e-4, 1e-3);
  checkLatticeEnergy("bonded-lattice-fast", "mixed", 1e-4, 1e-3);
}

TEST(ValidationScenes, BondBreakLoadIsEq5InFloat) {
  test::H5File h(runValidation("bond-modes-break-tension", "float"));
  const auto f = h.read("/history/max_particle_force");
  const double peak = *std::max_element(f.begin(), f.end()), ref = 30e6 * kA;
  std::printf("tension failure (float) %.6e N, Eq. 5 %.6e N, error %.2e\n", peak, ref, peak / ref - 1);
  EXPECT_NEAR(peak / ref, 1.0, 0.01);  // the double test's tolerance; float's share is ~1e-6 of it
  EXPECT_EQ(h.read("/history/broken_bonds").back(), 1.0);
}

}  // namespace
}  // namespace pbpm
