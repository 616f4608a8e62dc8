// Tests of the flux measure (Sect. 2.2.2 step 5): analytic single/orthogonal/diagonal bonds, and
// meanFlux / bondVoxelCounts against a per-voxel brute-force accumulation on random structures.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/error.h"
#include "imaging/flux.h"
#include "imaging/voxelize.h"
#include "random_structure.h"

using namespace pbpm;

namespace {

using test::Structure;

GridGeometry grid(int n, double vs = 1e-5) {
  GridGeometry g;
  g.dims = {n, n, n};
  g.voxel_size = vs;
  return g;
}

BitMask full(const GridGeometry& g) {
  BitMask m(g);
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j) setRun(m.row(j, k), 0, g.dims[0]);
  return m;
}

// Random structure (positions in voxel units with fractional offsets, radii 2-6 voxels) and bonds
// between near particles.
Structure randomStructure(const GridGeometry& g, int n, int m, unsigned seed) {
  return test::randomStructure(g, n, m, seed, {3.0, 0.0, false, 20.0, 0.8, 3.5});
}

std::size_t countBondVoxels(const GridGeometry& g, const Structure& s, std::size_t b, const BitMask& region,
                            const BitMask& exclude) {
  std::size_t n = 0;
  const auto p1 = std::size_t(s.pair[2 * b]), p2 = std::size_t(s.pair[2 * b + 1]);
  forEachBondVoxel(g, &s.pos[3 * p1], s.rad[p1], &s.pos[3 * p2], s.rad[p2], s.brad[b],
                   [&](int i, int j, int k) { n += region.get(i, j, k) && !exclude.get(i, j, k); });
  return n;
}

}  // namespace

TEST(Flux, SingleBondAlongX) {
  const GridGeometry g = grid(40);
  const double vs = g.voxel_size;
  Structure s;
  s.bond(s.particle(8 * vs, 20 * vs, 20 * vs, 5 * vs), s.particle(30 * vs, 20 * vs, 20 * vs, 5 * vs), 3 * vs);
  const Voxelization v = voxelize(g, s.P(), s.B());
  const BitMask region = full(g);
  std::size_t n = 0;
  const auto f = meanFlux(g, s.P(), s.B(), region, v.particle, &n);
  EXPECT_EQ(n, g.count() - v.particleVoxels);
  const std::size_t nb = countBondVoxels(g, s, 0, region, v.particle);
  EXPECT_EQ(nb, v.bondVoxels);
  EXPECT_GT(nb, 100u);
  EXPECT_DOUBLE_EQ(f[0], double(nb) / double(n));
  EXPECT_EQ(f[1], 0.0);
  EXPECT_EQ(f[2], 0.0);
}

TEST(Flux, ThreeOrthogonalBondsShareOnePerAxis) {
  const GridGeometry g = grid(48);
  const double vs = g.voxel_size, c = 10 * vs, L = 25 * vs, r = 4 * vs;
  Structure s;
  const int o = s.particle(c, c, c, r);
  s.bond(o, s.particle(c + L, c, c, r), 3 * vs);
  s.bond(o, s.particle(c, c + L, c, r), 3 * vs);
  s.bond(o, s.particle(c, c, c + L, r), 3 * vs);
  const Voxelization v = voxelize(g, s.P(), s.B());
  const BitMask region = full(g);
  std::size_t n = 0;
  const auto f = meanFlux(g, s.P(), s.B(), region, v.particle, &n);
  // the three bonds are the same cylinder turned onto the three axes: equal counts, one axis each
  const auto counts = bondVoxelCounts(g, s.P(), s.B(), region, &v.particle);
  ASSERT_EQ(counts.size(), 3u);
  EXPECT_EQ(counts[0], counts[1]);
  EXPECT_EQ(counts[1], counts[2]);
  for (int a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(f[a], double(counts[a]) / double(n)) << a;
  EXPECT_DOUBLE_EQ(f[0], f[1]);
  EXPECT_DOUBLE_EQ(f[1], f[2]);
  // a single voxel crossed by exactly three orthogonal bonds (the paper's ideal) has F = (1,1,1):
  // the three shares of each bond sum to one and each bond gives its whole share to one axis
  double F[3] = {0, 0, 0};
  for (std::size_t b = 0; b < 3; ++b) {
    const auto u = bondDirection(s.P(), s.B(), b);
    for (int a = 0; a < 3; ++a) F[a] += u[a] * u[a];
  }
  for (double x : F) EXPECT_DOUBLE_EQ(x, 1.0);
}

TEST(Flux, DiagonalBondSplitsHalfHalf) {
  const GridGeometry g = grid(48);
  const double vs = g.voxel_size;
  Structure s;
  s.bond(s.particle(10 * vs, 10 * vs, 20 * vs, 4 * vs), s.particle(30 * vs, 30 * vs, 20 * vs, 4 * vs), 3 * vs);
  const auto u = bondDirection(s.P(), s.B(), 0);
  EXPECT_NEAR(u[0] * u[0], 0.5, 1e-15);
  EXPECT_NEAR(u[1] * u[1], 0.5, 1e-15);
  EXPECT_EQ(u[2], 0.0);
  const Voxelization v = voxelize(g, s.P(), s.B());
  std::size_t n = 0;
  const auto f = meanFlux(g, s.P(), s.B(), full(g), v.particle, &n);
  EXPECT_GT(v.bondVoxels, 100u);
  EXPECT_NEAR(f[0], 0.5 * double(v.bondVoxels) / double(n), 1e-15);
  EXPECT_NEAR(f[1], 0.5 * double(v.bondVoxels) / double(n), 1e-15);
  EXPECT_EQ(f[2], 0.0);
}

TEST(Flux, MeanFluxMatchesPerVoxelBruteForce) {
  for (unsigned seed : {1u, 2u, 3u}) {
    GridGeometry g = grid(40, 12e-6);
    g.dims = {70, 36, 40};
    g.origin = {-3e-4, 1e-4, 2.5e-5};
    const Structure s = randomStructure(g, 250, 800, seed);
    const Voxelization v = voxelize(g, s.P(), s.B());
    // region: an ellipsoid-ish "pellet" inside the grid, so voxels outside it are left out
    BitMask region(g);
    for (int k = 0; k < g.dims[2]; ++k)
      for (int j = 0; j < g.dims[1]; ++j)
        for (int i = 0; i < g.dims[0]; ++i) {
          const double x = (i - 35.0) / 33, y = (j - 18.0) / 16, z = (k - 20.0) / 18;
          if (x * x + y * y + z * z <= 1.0) region.set(i, j, k);
        }
    std::vector<LatticeBond> lb;
    for (std::size_t b = 0; b < s.brad.size(); ++b) {
      const auto p1 = std::size_t(s.pair[2 * b]), p2 = std::size_t(s.pair[2 * b + 1]);
      lb.push_back(latticeBond(latticeSphere(g, &s.pos[3 * p1], s.rad[p1]), latticeSphere(g, &s.pos[3 * p2], s.rad[p2]),
                               s.brad[b] / g.voxel_size));
    }
    double sum[3] = {0, 0, 0};
    std::size_t nv = 0;
    std::vector<std::uint32_t> brute(s.brad.size(), 0);
    for (int k = 0; k < g.dims[2]; ++k)
      for (int j = 0; j < g.dims[1]; ++j)
        for (int i = 0; i < g.dims[0]; ++i) {
          if (!region.get(i, j, k) || v.particle.get(i, j, k)) continue;
          ++nv;
          double F[3] = {0, 0, 0};
          for (std::size_t b = 0; b < lb.size(); ++b)
            if (inBond(lb[b], i, j, k)) {
              const auto u = bondDirection(s.P(), s.B(), b);
              for (int a = 0; a < 3; ++a) F[a] += u[a] * u[a];
              ++brute[b];
            }
          for (int a = 0; a < 3; ++a) sum[a] += F[a];
        }
    std::size_t n = 0;
    const auto f = meanFlux(g, s.P(), s.B(), region, v.particle, &n);
    EXPECT_EQ(n, nv);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GT(f[a], 0.0);
      EXPECT_NEAR(f[a], sum[a] / double(nv), 1e-12 * f[a]) << "seed " << seed << " axis " << a;
    }
    EXPECT_EQ(bondVoxelCounts(g, s.P(), s.B(), region, &v.particle), brute);
  }
}

TEST(Flux, BondVoxelCountsMatchIteration) {
  GridGeometry g = grid(40, 12e-6);
  const Structure s = randomStructure(g, 150, 500, 9);
  const auto all = bondVoxelCounts(g, s.P(), s.B());
  BitMask region(g);  // every third x column
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; i += 3) region.set(i, j, k);
  const auto some = bondVoxelCounts(g, s.P(), s.B(), region);
  for (std::size_t b = 0; b < s.brad.size(); ++b) {
    std::size_t na = 0, ns = 0;
    const auto p1 = std::size_t(s.pair[2 * b]), p2 = std::size_t(s.pair[2 * b + 1]);
    forEachBondVoxel(g, &s.pos[3 * p1], s.rad[p1], &s.pos[3 * p2], s.rad[p2], s.brad[b], [&](int i, int j, int k) {
      ++na;
      ns += region.get(i, j, k);
    });
    ASSERT_EQ(all[b], na) << b;
    ASSERT_EQ(some[b], ns) << b;
  }
  const auto mf = meanFluxFromCounts(s.P(), s.B(), all, 1000);
  EXPECT_GT(mf[0] + mf[1] + mf[2], 0.0);
  EXPECT_EQ(meanFluxFromCounts(s.P(), s.B(), all, 0)[0], 0.0);
  EXPECT_THROW(meanFluxFromCounts(s.P(), s.B(), {1, 2}, 10), InputError);
}

TEST(Flux, MismatchedMasksAndBadInputThrow) {
  const GridGeometry g = grid(20);
  Structure s;
  s.bond(s.particle(5e-5, 5e-5, 5e-5, 3e-5), s.particle(1.5e-4, 5e-5, 5e-5, 3e-5), 2e-5);
  const BitMask region = full(g);
  const BitMask other = full(grid(21));
  EXPECT_THROW(meanFlux(g, s.P(), s.B(), other, region), InputError);
  EXPECT_THROW(meanFlux(g, s.P(), s.B(), region, other), InputError);
  EXPECT_THROW(bondVoxelCounts(g, s.P(), s.B(), other), InputError);
  Structure t = s;
  t.pair[1] = 7;
  EXPECT_THROW(meanFlux(g, t.P(), t.B(), region, region), InputError);
  // coincident particles: no direction, no voxels, no contribution
  Structure c;
  c.bond(c.particle(5e-5, 5e-5, 5e-5, 3e-5), c.particle(5e-5, 5e-5, 5e-5, 3e-5), 2e-5);
  EXPECT_EQ(bondDirection(c.P(), c.B(), 0), (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(bondVoxelCounts(g, c.P(), c.B())[0], 0u);
}
