// The imaging area provider (coupling/imaging_area_provider.h) that bpm-run injects for in-run
// surface re-detection: areas of known bodies, and a coupled run that re-detects them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <tbb/global_control.h>

#include "common/error.h"
#include "coupling/imaging_area_provider.h"
#include "scratch_dir.h"
#include "solver/io/results_h5.h"
#include "solver/io/run.h"

namespace pbpm {
namespace {

constexpr double kPi = 3.14159265358979323846;
// A mechanical step of the lagged run (below) at which a surface update is pending.
constexpr int kPendingAt = 700;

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

// A 4 x 4 x 4 bonded block of 130 um particles, coupled (thermal, chemistry, shrinkage; mass
// scaling 1e6, local damping), with these [thermal] keys and end time (s).
std::string blockScene(const std::string& thermal, const std::string& endTime) {
  return R"(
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
)" + thermal + R"(
[time]
dt_fraction_of_critical = 0.5
end_time = )" + endTime + R"(
mass_scaling = 1e6
[damping]
kind = "local"
coefficient = 0.3
[output]
history_every_time = 0.01
)";
}

// The block at 1173 K with a surface update every 0.05 s (and `extra` thermal keys).
std::string updatingScene(const std::string& extra = "") {
  return blockScene("dt_fraction_of_limit = 0.5\nbed_temperature = 1173.0\nexternal_area = \"sphere\"\n"
                    "surface_update_interval = 0.05\n" + extra, "0.2");
}

bool samePositions(const Checkpoint& a, const Checkpoint& b) {
  const auto& x = a.state.particles.position;
  const auto& y = b.state.particles.position;
  return x.size() == y.size() && std::equal(x.begin(), x.end(), y.begin(), [](const Vec3d& p, const Vec3d& q) {
           return p.x == q.x && p.y == q.y && p.z == q.z;
         });
}

// The run `o` of the scene text `scene` stopped after `steps` mechanical steps (the scene with
// [stop] max_steps, into dir/half.h5), then continued from that checkpoint to its end (dir/cont.h5).
struct Interrupted {
  RunSummary half, cont;
  std::string halfOut, contOut;
};
Interrupted interruptAndContinue(const std::filesystem::path& dir, const std::string& scene, const RunOptions& o,
                                 std::uint64_t steps) {
  std::ofstream(dir / "half.toml") << scene << "[stop]\nmax_steps = " << steps << "\n";
  RunOptions h = o;
  h.scene = (dir / "half.toml").string();
  h.out = (dir / "half.h5").string();
  Interrupted r;
  r.half = runScene(h);
  RunOptions c = o;
  c.out = (dir / "cont.h5").string();
  c.restart = h.out;
  r.cont = runScene(c);
  r.halfOut = h.out;
  r.contOut = c.out;
  return r;
}

// A coupled run with a surface update every 0.05 s: the updates happen and are reported.
TEST(ImagingAreaProvider, CoupledRunReDetectsTheSurface) {
  const std::filesystem::path dir = test::scratchDir("pbpm_area_provider_");
  const std::string scene = updatingScene();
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
  const Interrupted i = interruptAndContinue(dir, scene, o, 700);
  EXPECT_EQ(i.cont.totalSteps, s.totalSteps);
  const Checkpoint a = readCheckpoint(o.out), b = readCheckpoint(i.contOut);
  ASSERT_TRUE(a.transport && b.transport);
  EXPECT_EQ(a.transport->externalArea, b.transport->externalArea);
  EXPECT_EQ(a.transport->temperature, b.transport->temperature);
  EXPECT_EQ(a.transport->surfaceTime, b.transport->surfaceTime);
  EXPECT_TRUE(samePositions(a, b));
  // Without the provider the same scene is refused (exit 2 in bpm-run).
  o.areaProvider = nullptr;
  EXPECT_THROW(runScene(o), InputError);
}

// The cluster search runs its pair search in parallel: the labels are the same on one thread and
// on all, for a cloud of bonded clumps and loose particles at random (seeded) positions, some near
// each other and some far; and there is more than one cluster and more than one member in some.
TEST(ImagingAreaProvider, ClusterLabelsDoNotDependOnTheThreadCount) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3d> x;
  std::vector<double> r;
  std::vector<ParticlePair> pairs;
  std::vector<double> rb;
  std::vector<std::uint8_t> intact;
  for (int c = 0; c < 60; ++c) {
    const Vec3d o{u(rng) * 6e-3, u(rng) * 6e-3, u(rng) * 6e-3};
    const std::uint32_t first = std::uint32_t(x.size());
    for (int k = 0; k < 12; ++k) {
      x.push_back({o.x + u(rng) * 4e-4, o.y + u(rng) * 4e-4, o.z + u(rng) * 4e-4});
      r.push_back(60e-6 + u(rng) * 40e-6);
      if (k > 0) pairs.push_back({first + std::uint32_t(k) - 1, first + std::uint32_t(k)}), rb.push_back(30e-6),
            intact.push_back(u(rng) < 0.7 ? 1 : 0);
    }
  }
  const AreaQuery q{&x, &r, &pairs, &rb, &intact};
  std::vector<std::uint32_t> one, all;
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = surfaceClusters(q, 50e-6);
  }
  all = surfaceClusters(q, 50e-6);
  EXPECT_EQ(one, all);
  std::vector<std::uint32_t> labels = all;
  std::sort(labels.begin(), labels.end());
  const std::size_t clusters = std::unique(labels.begin(), labels.end()) - labels.begin();
  std::printf("%zu particles, %zu clusters\n", x.size(), clusters);
  EXPECT_GT(clusters, 1u);
  EXPECT_LT(clusters, x.size());
}

// surface_update_lag = 2: the detection runs beside the run and takes effect 2 transport steps
// after its trigger. The history the same bits up to the first trigger, the old areas in use
// until the update takes effect, the same number of updates (triggers at 0.05 s intervals, 2 x 0.0132 s lag),
// the same bits whatever the thread timing, and a run interrupted while an update is pending (its
// areas in the checkpoint) continues to the uninterrupted run's state.
TEST(ImagingAreaProvider, ALaggedSurfaceUpdateIsDeterministicAndRestartable) {
  const std::filesystem::path dir = test::scratchDir("pbpm_area_lag_");
  const std::string lagged = updatingScene("surface_update_lag = 2\n");
  std::ofstream(dir / "now.toml") << updatingScene();
  std::ofstream(dir / "lag.toml") << lagged;
  RunOptions o;
  o.quiet = true;
  o.areaProvider = &makeImagingAreaProvider;
  o.scene = (dir / "now.toml").string();
  o.out = (dir / "now.h5").string();
  const RunSummary now = runScene(o);
  o.scene = (dir / "lag.toml").string();
  o.out = (dir / "lag.h5").string();
  const RunSummary lag = runScene(o);
  std::printf("transport dt %.4g s, %llu steps; mass ratio %.8f now, %.8f lagged\n", lag.transportDt,
              static_cast<unsigned long long>(lag.totalSteps), now.massRatio, lag.massRatio);
  EXPECT_EQ(lag.surfaceUpdates, now.surfaceUpdates);
  EXPECT_EQ(lag.totalSteps, now.totalSteps);
  const Checkpoint n = readCheckpoint((dir / "now.h5").string());
  const Checkpoint l = readCheckpoint(o.out);
  ASSERT_TRUE(n.transport && l.transport);
  ASSERT_EQ(n.history.names, l.history.names);
  const std::size_t time = std::find(n.history.names.begin(), n.history.names.end(), "time") - n.history.names.begin(),
                    area = std::find(n.history.names.begin(), n.history.names.end(), "external_area") -
                           n.history.names.begin();
  ASSERT_LT(area, n.history.names.size());
  // The first trigger is the first transport step at t >= 0.05 s; its areas apply 2 steps later.
  const double dt = lag.transportDt, first = std::ceil(0.05 / dt - 1e-9) * dt, applied = first + 2 * dt;
  std::size_t before = 0, between = 0, betweenSame = 0;
  for (std::size_t r = 0; r < n.history.rows(); ++r) {
    const double t = n.history.columns[time][r];
    const bool same = n.history.columns[area][r] == l.history.columns[area][r];
    if (t < first - 1e-9) before += same ? 0 : 1;  // before the trigger: nothing changed yet
    else if (t < applied - 1e-9) ++between, betweenSame += same ? 1 : 0;  // the old areas still in use
  }
  EXPECT_EQ(before, 0u) << "rows before the trigger at " << first << " s that differ";
  EXPECT_GT(between, 0u);
  EXPECT_EQ(betweenSame, 0u) << "rows between the trigger and " << applied << " s with the unlagged run's areas";
  // Again: the same bits (the wait is at a fixed step, not when the thread happens to finish).
  o.out = (dir / "lag2.h5").string();
  runScene(o);
  const Checkpoint l2 = readCheckpoint(o.out);
  ASSERT_TRUE(l2.transport);
  EXPECT_EQ(l2.transport->externalArea, l.transport->externalArea);
  EXPECT_TRUE(samePositions(l, l2));
  // Interrupted with an update pending (triggered at transport step 8, applied at 10; 77
  // mechanical steps each), and continued.
  const Interrupted i = interruptAndContinue(dir, lagged, o, kPendingAt);
  const Checkpoint half = readCheckpoint(i.halfOut);
  ASSERT_TRUE(half.transport);
  ASSERT_EQ(half.transport->pendingArea0.size(), half.transport->size()) << "no update pending at step " << kPendingAt;
  const Checkpoint cont = readCheckpoint(i.contOut);
  ASSERT_TRUE(cont.transport);
  EXPECT_EQ(cont.transport->externalArea, l.transport->externalArea);
  EXPECT_EQ(cont.transport->temperature, l.transport->temperature);
  EXPECT_EQ(cont.transport->pendingArea0, l.transport->pendingArea0);
  EXPECT_TRUE(samePositions(cont, l));
}

// A block whose given areas are zero (external_area = "structure" on a [[block]]) in a strongly
// convective bed (h = 3000 W m^-2 K^-1): the transport step comes from conduction alone (0.061 s).
// The first re-detection (t = 0.55 s) gives the outer particles their areas, and C / (sum G + A h)
// falls to 0.04 s and, as they heat, to 0.014 s: the step after it ran above its limit (a
// SimulationError before), is undone and redone in more sub-steps (2, then 8), and the run goes
// on. Checked: sub-steps happened, the energy balance closes (1e-9 of the heat in: an undone step
// leaves no trace in the balances), no temperature beyond the bed's, and a run interrupted at the
// update's step continues bit for bit.
TEST(ImagingAreaProvider, AnUpdateThatLowersTheLimitSplitsTheTransportStep) {
  const std::filesystem::path dir = test::scratchDir("pbpm_area_split_");
  const std::string scene = blockScene("dt_fraction_of_limit = 0.9\nbed_temperature = 1173.0\nexternal_area = \"structure\"\n"
                                       "convection = 3000.0\nsurface_update_interval = 0.5\n", "2.0");
  std::ofstream(dir / "s.toml") << scene;
  RunOptions o;
  o.quiet = true;
  o.areaProvider = &makeImagingAreaProvider;
  o.scene = (dir / "s.toml").string();
  o.out = (dir / "r.h5").string();
  const RunSummary r = runScene(o);
  std::printf("transport dt %.4g s (limit %.4g s), %llu split steps, %llu updates\n", r.transportDt, r.transportLimit,
              static_cast<unsigned long long>(r.transportSplitSteps), static_cast<unsigned long long>(r.surfaceUpdates));
  EXPECT_GT(r.transportSplitSteps, 0u);
  EXPECT_GE(r.surfaceUpdates, 1u);
  EXPECT_LT(std::abs(r.energyResidual), 1e-9 * r.heatIn);
  const Checkpoint c = readCheckpoint(o.out);
  ASSERT_TRUE(c.transport);
  for (double T : c.transport->temperature) EXPECT_LE(T, 1173.0 * (1 + 1e-12));
  // The first update comes at the first transport step at t >= 0.5 s; stop right after it.
  const std::uint64_t substeps = static_cast<std::uint64_t>(std::llround(r.transportDt / r.dt));
  const std::uint64_t at = static_cast<std::uint64_t>(std::ceil(0.5 / r.transportDt - 1e-9)) * substeps;
  const Interrupted i = interruptAndContinue(dir, scene, o, at);
  EXPECT_EQ(i.half.surfaceUpdates, 1u) << "the half run should end at the step of the first update";
  EXPECT_GT(i.cont.transportSplitSteps, 0u);
  const Checkpoint d = readCheckpoint(i.contOut);
  ASSERT_TRUE(d.transport);
  EXPECT_EQ(d.transport->temperature, c.transport->temperature);
  EXPECT_EQ(d.transport->externalArea, c.transport->externalArea);
  EXPECT_EQ(d.transport->lastLimit, c.transport->lastLimit);
  EXPECT_TRUE(samePositions(c, d));
}

}  // namespace
}  // namespace pbpm
