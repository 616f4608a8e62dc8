// The imaging area provider (coupling/imaging_area_provider.h) that bpm-run injects for in-run
// surface re-detection: areas of known bodies, and a coupled run that re-detects them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "coupling/imaging_area_provider.h"
#include "scratch_dir.h"
#include "solver/io/results_h5.h"
#include "solver/io/run.h"

namespace pbpm {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<double> areasOf(const std::vector<Vec3d>& x, const std::vector<double>& r,
                            const std::vector<ParticlePair>& pairs, const std::vector<double>& rb) {
  const std::vector<std::uint8_t> intact(pairs.size(), 1);
  const auto p = makeImagingAreaProvider(12e-6, 100e-6);
  return p->areas({&x, &r, &pairs, &rb, &intact});
}

// A lone sphere of r = 130 um (10.8 voxels): the normal-weighted voxel area against 4 pi r^2
// (measured -7.1 %: at 10.8 voxels the sphere is strongly curved for the 3x3x3 normal estimate;
// imaging/surface.h measures -1.9 % on a R = 40 voxel cylinder). Bound: 10 %.
TEST(ImagingAreaProvider, LoneSphere) {
  const std::vector<double> a = areasOf({{0, 0, 0}}, {130e-6}, {}, {});
  ASSERT_EQ(a.size(), 1u);
  std::printf("lone sphere: %.4f of 4 pi r^2\n", a[0] / (4 * kPi * 130e-6 * 130e-6));
  EXPECT_NEAR(a[0] / (4 * kPi * 130e-6 * 130e-6), 1.0, 0.10);
}

// Two touching spheres hide their contact region and the neck the 100 um probe cannot reach:
// each has less than a lone sphere's area, symmetrically; a bond between spheres 40 um apart
// changes the areas (its mantle is exposed, the gap is bridged), and removing it (broken) gives
// back the unbonded areas exactly.
TEST(ImagingAreaProvider, ContactsAndBondsChangeTheAreas) {
  const std::vector<double> r = {130e-6, 130e-6};
  const double lone = areasOf({{0, 0, 0}}, {130e-6}, {}, {})[0];
  const std::vector<double> touching = areasOf({{0, 0, 0}, {260e-6, 0, 0}}, r, {}, {});
  std::printf("touching pair: %.4f and %.4f of a lone sphere\n", touching[0] / lone, touching[1] / lone);
  EXPECT_LT(touching[0] + touching[1], 2 * 0.98 * lone);  // measured 0.9705
  EXPECT_NEAR(touching[0], touching[1], 0.05 * touching[0]);  // voxels on the mid-plane go to the lower index
  const std::vector<Vec3d> x = {{0, 0, 0}, {300e-6, 0, 0}};
  const std::vector<double> apart = areasOf(x, r, {}, {});
  const std::vector<double> bonded = areasOf(x, r, {{0, 1}}, {100e-6});
  EXPECT_GT(std::fabs(bonded[0] - apart[0]), 0.005 * apart[0]);
  const std::vector<std::uint8_t> broken = {0};
  const std::vector<ParticlePair> pairs = {{0, 1}};
  const std::vector<double> rb = {100e-6};
  const auto p = makeImagingAreaProvider(12e-6, 100e-6);
  EXPECT_EQ(p->areas({&x, &r, &pairs, &rb, &broken}), apart);
}

// Fragments that fly off do not share the pellet's grid (a 10 cm cloud of 24 um voxels would be
// 10^11 voxels; session 10's GPU run spent 39 s per detection there). A bonded 4 x 4 x 4 block, a
// particle 60 um off its face (within the probe's reach: same cluster), a lone particle 2 mm away
// and a bonded pair 3 mm away: three clusters, and the same areas as one grid around everything.
// Tolerance: the windows sit on the same lattice, but a voxel centre is computed from a different
// origin, so one voxel in a few thousand may flip at a sphere's edge: <= 2 voxel areas per
// particle, 1e-4 of the total.
TEST(ImagingAreaProvider, FarClustersGetTheirOwnGridWithTheSameAreas) {
  std::vector<Vec3d> x;
  std::vector<double> r;
  std::vector<ParticlePair> pairs;
  std::vector<double> rb;
  const double R = 130e-6, s = 262e-6;
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) {
        x.push_back({i * s, j * s, k * s});
        r.push_back(R);
      }
  for (std::uint32_t p = 0; p < 64; ++p) {
    if (p % 4 != 3) pairs.push_back({p, p + 1}), rb.push_back(60e-6);
    if ((p / 4) % 4 != 3) pairs.push_back({p, p + 4}), rb.push_back(60e-6);
    if (p / 16 != 3) pairs.push_back({p, p + 16}), rb.push_back(60e-6);
  }
  x.push_back({3 * s + 2 * R + 60e-6, 1.5 * s, 1.5 * s}), r.push_back(R);  // 64: near the face
  x.push_back({-2e-3, 0, 0}), r.push_back(R);                               // 65: alone
  x.push_back({0, 3e-3, 0}), r.push_back(R);                                // 66-67: a pair
  x.push_back({0, 3e-3 + 2 * R + 20e-6, 0}), r.push_back(R);
  pairs.push_back({66, 67}), rb.push_back(80e-6);
  const std::vector<std::uint8_t> intact(pairs.size(), 1);
  const AreaQuery q{&x, &r, &pairs, &rb, &intact};
  const std::vector<std::uint32_t> label = surfaceClusters(q, (4 + 3) * 12e-6);
  for (int p = 0; p < 65; ++p) EXPECT_EQ(label[p], 0u) << p;
  EXPECT_EQ(label[65], 65u);
  EXPECT_EQ(label[66], 66u);
  EXPECT_EQ(label[67], 66u);
  const auto clustered = makeImagingAreaProvider(12e-6, 100e-6);
  const std::vector<double> a = clustered->areas(q);
  const std::vector<double> ref = makeWholeDomainAreaProvider(12e-6, 100e-6)->areas(q);
  EXPECT_NE(clustered->describe().find("3 clusters"), std::string::npos) << clustered->describe();
  double total = 0, refTotal = 0, worst = 0;
  for (std::size_t p = 0; p < x.size(); ++p) {
    total += a[p], refTotal += ref[p];
    worst = std::max(worst, std::fabs(a[p] - ref[p]));
  }
  std::printf("clustered vs one grid: total %.6e vs %.6e m^2, worst particle %.2f voxel areas\n", total, refTotal,
              worst / (12e-6 * 12e-6));
  EXPECT_LE(worst, 2 * 12e-6 * 12e-6);
  EXPECT_NEAR(total, refTotal, 1e-4 * refTotal);
  EXPECT_GT(a[64], 0.0);
  // A flier 1 m away (one grid would need 10^14 voxels): the block's areas do not change and the
  // flier gets a lone sphere's.
  std::vector<Vec3d> far = x;
  std::vector<double> farR = r;
  far.push_back({1.0, 0.5, -0.7}), farR.push_back(R);
  const std::vector<double> b = clustered->areas({&far, &farR, &pairs, &rb, &intact});
  for (std::size_t p = 0; p < x.size(); ++p) EXPECT_EQ(b[p], a[p]) << p;
  EXPECT_EQ(b.back(), areasOf({{0, 0, 0}}, {R}, {}, {})[0]);
}

// A coupled run with a surface update every 0.05 s: the updates happen and are reported.
TEST(ImagingAreaProvider, CoupledRunReDetectsTheSurface) {
  const std::filesystem::path dir = test::scratchDir("pbpm_area_provider_");
  const std::string scene = R"(
format_version = 1
[physics]
thermal = true
chemistry = true
shrinkage = true
[[particle_material]]
name = "wood"
[[block]]
size = [4, 4, 4]
radius = 130e-6
spacing = 262e-6
bond_radius = 60e-6
[thermal]
dt_fraction_of_limit = 0.5
bed_temperature = 1173.0
external_area = "sphere"
surface_update_interval = 0.05
[time]
dt_fraction_of_critical = 0.5
end_time = 0.2
mass_scaling = 1e6
[damping]
kind = "local"
coefficient = 0.3
)";
  std::ofstream(dir / "s.toml") << scene;
  RunOptions o;
  o.scene = (dir / "s.toml").string();
  o.out = (dir / "r.h5").string();
  o.quiet = true;
  o.areaProvider = &makeImagingAreaProvider;
  const RunSummary s = runScene(o);
  std::printf("%llu surface updates in %.3f s wall\n", static_cast<unsigned long long>(s.surfaceUpdates), s.surfaceSeconds);
  EXPECT_GE(s.surfaceUpdates, 3u);
  EXPECT_LE(s.surfaceUpdates, 4u);
  // Interrupted after 700 steps and continued: the same surface updates at the same steps, so the
  // same state bit for bit (the triggers' counters travel in the checkpoint).
  std::ofstream(dir / "half.toml") << scene << "[stop]\nmax_steps = 700\n";
  RunOptions h = o;
  h.scene = (dir / "half.toml").string();
  h.out = (dir / "half.h5").string();
  runScene(h);
  RunOptions c = o;
  c.out = (dir / "cont.h5").string();
  c.restart = h.out;
  const RunSummary cs = runScene(c);
  EXPECT_EQ(cs.totalSteps, s.totalSteps);
  const Checkpoint a = readCheckpoint(o.out), b = readCheckpoint(c.out);
  ASSERT_TRUE(a.transport && b.transport);
  EXPECT_EQ(a.transport->externalArea, b.transport->externalArea);
  EXPECT_EQ(a.transport->temperature, b.transport->temperature);
  EXPECT_EQ(a.transport->surfaceTime, b.transport->surfaceTime);
  EXPECT_TRUE(a.state.particles.position.size() == b.state.particles.position.size() &&
              std::equal(a.state.particles.position.begin(), a.state.particles.position.end(),
                         b.state.particles.position.begin(),
                         [](const Vec3d& x, const Vec3d& y) { return x.x == y.x && x.y == y.y && x.z == y.z; }));
  // Without the provider the same scene is refused (exit 2 in bpm-run).
  o.areaProvider = nullptr;
  EXPECT_THROW(runScene(o), InputError);
}

}  // namespace
}  // namespace pbpm
