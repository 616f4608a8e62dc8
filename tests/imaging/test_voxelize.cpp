// Tests of the Eqs. 6-11 voxelization: the fast row iteration and the parallel whole-structure
// masks against dense brute-force evaluation of the predicates, the predicates against a direct
// metric evaluation of the paper's formulas, analytic bond counts, the grid helper, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <tuple>

#include "common/error.h"
#include "common/progress.h"
#include "imaging/voxelize.h"
#include "random_structure.h"

using namespace pbpm;

namespace {

using test::Structure;

// Voxel size 1/8 m and origins on multiples of it keep (p - origin)/vs exact, so the half-voxel
// positions below are exact ties of the snapping rule.
GridGeometry testGrid(std::array<int, 3> dims = {70, 40, 44}) {
  GridGeometry g;
  g.dims = dims;
  g.voxel_size = 0.125;
  g.origin = {-1.0, 0.5, -0.25};
  return g;
}

// n particles with radii 2-6 voxels, some hanging out of the grid; coordinates are random
// fractional voxel offsets, a quarter of them exact half-voxel ties; m bonds between near particles
// with radii 0.5-5 voxels (some thicker than a particle), plus a pair snapped onto one voxel.
Structure randomStructure(const GridGeometry& g, int n, int m, unsigned seed) {
  return test::randomStructure(g, n, m, seed, {4.0, 0.25, true, 22.0, 0.5, 4.5});
}

LatticeBond latticeOf(const GridGeometry& g, const Structure& s, std::size_t b) {
  const auto p1 = std::size_t(s.pair[2 * b]), p2 = std::size_t(s.pair[2 * b + 1]);
  return latticeBond(latticeSphere(g, &s.pos[3 * p1], s.rad[p1]), latticeSphere(g, &s.pos[3 * p2], s.rad[p2]),
                     s.brad[b] / g.voxel_size);
}

using VoxelSet = std::set<std::tuple<int, int, int>>;

}  // namespace

TEST(VoxelizeSnap, NearestVoxelAndTieRule) {
  EXPECT_EQ(snapIndex(2.49, 0.0, 1.0), 2.0);
  EXPECT_EQ(snapIndex(2.5, 0.0, 1.0), 3.0);  // exact tie rounds up
  EXPECT_EQ(snapIndex(2.51, 0.0, 1.0), 3.0);
  EXPECT_EQ(snapIndex(-2.5, 0.0, 1.0), -2.0);  // up = towards +infinity, also for negative indices
  EXPECT_EQ(snapIndex(-0.5, 0.0, 1.0), 0.0);
  EXPECT_EQ(snapIndex(-0.51, 0.0, 1.0), -1.0);
  EXPECT_EQ(snapIndex(0.0625 + 3 * 0.125, 0.0625, 0.125), 3.0);
  EXPECT_EQ(snapIndex(0.0625 + 3.5 * 0.125, 0.0625, 0.125), 4.0);
}

// The lattice predicates equal the paper's Eqs. 6-11 evaluated in metres with the snapped centre
// found by searching the nearest voxel centre (independent of snapIndex), away from the surfaces.
TEST(VoxelizePredicates, MatchMetricEquations) {
  const GridGeometry g = testGrid({30, 30, 30});
  const Structure s = randomStructure(g, 60, 150, 7);
  auto nearestCentre = [&](const double* p) {
    std::array<double, 3> best{};
    for (int a = 0; a < 3; ++a) {
      double bd = 1e300;
      const int n0 = int(std::floor((p[a] - g.origin[a]) / g.voxel_size));
      for (int n = n0 - 1; n <= n0 + 2; ++n) {
        const double c = g.origin[a] + n * g.voxel_size, d = std::abs(p[a] - c);
        if (d <= bd) bd = d, best[a] = c;  // "<=": equal distance -> the higher index (tie rule)
      }
    }
    return best;
  };
  const double eps = 1e-9 * g.voxel_size * g.voxel_size;
  std::size_t checked = 0;
  for (std::size_t b = 0; b < s.brad.size(); ++b) {
    const auto p1 = std::size_t(s.pair[2 * b]), p2 = std::size_t(s.pair[2 * b + 1]);
    const auto x1 = nearestCentre(&s.pos[3 * p1]), x2 = nearestCentre(&s.pos[3 * p2]);
    const double r1 = s.rad[p1], r2 = s.rad[p2], rb = s.brad[b];
    const LatticeSphere ls1 = latticeSphere(g, &s.pos[3 * p1], r1);
    const LatticeBond lb = latticeOf(g, s, b);
    double e[3], ee = 0;
    for (int a = 0; a < 3; ++a) e[a] = x2[a] - x1[a], ee += e[a] * e[a];
    for (int k = 0; k < g.dims[2]; ++k)
      for (int j = 0; j < g.dims[1]; ++j)
        for (int i = 0; i < g.dims[0]; ++i) {
          const auto x = g.centre(i, j, k);
          double d1[3], d2[3], n1 = 0, n2 = 0, de1 = 0, de2 = 0;
          for (int a = 0; a < 3; ++a) {
            d1[a] = x[a] - x1[a], d2[a] = x[a] - x2[a];
            n1 += d1[a] * d1[a], n2 += d2[a] * d2[a], de1 += d1[a] * e[a], de2 += d2[a] * e[a];
          }
          if (std::abs(n1 - r1 * r1) > eps) {  // Eq. 6
            ASSERT_EQ(n1 <= r1 * r1, inParticle(ls1, i, j, k)) << b << " " << i << " " << j << " " << k;
            ++checked;
          }
          if (ee == 0) {
            ASSERT_FALSE(inBond(lb, i, j, k));
            continue;
          }
          const double cr[3] = {d1[1] * e[2] - d1[2] * e[1], d1[2] * e[0] - d1[0] * e[2], d1[0] * e[1] - d1[1] * e[0]};
          const double dist = std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]) / std::sqrt(ee);
          const double m[5] = {de1, de2, dist - rb, n1 - r1 * r1, n2 - r2 * r2};
          bool nearSurface = false;
          for (double v : m) nearSurface |= std::abs(v) < 1e-9 * g.voxel_size;
          if (nearSurface) continue;
          const bool metric = de1 >= 0 && de2 <= 0 && dist <= rb && n1 > r1 * r1 && n2 > r2 * r2;
          ASSERT_EQ(metric, inBond(lb, i, j, k)) << "bond " << b << " voxel " << i << " " << j << " " << k;
        }
  }
  EXPECT_GT(checked, 100000u);
}

TEST(VoxelizeParticle, RowsMatchBruteForce) {
  const GridGeometry g = testGrid();
  Structure s = randomStructure(g, 200, 1, 11);
  for (std::size_t p = 0; p < 40; ++p) s.rad[p] = double(p % 7) * g.voxel_size;  // exact r^2: surface ties
  for (std::size_t p = 0; p < s.rad.size(); ++p) {
    VoxelSet fast, brute;
    forEachParticleVoxel(g, &s.pos[3 * p], s.rad[p], [&](int i, int j, int k) {
      EXPECT_TRUE(fast.emplace(i, j, k).second) << "voxel reported twice";
    });
    const LatticeSphere sp = latticeSphere(g, &s.pos[3 * p], s.rad[p]);
    for (int k = 0; k < g.dims[2]; ++k)
      for (int j = 0; j < g.dims[1]; ++j)
        for (int i = 0; i < g.dims[0]; ++i)
          if (inParticle(sp, i, j, k)) brute.emplace(i, j, k);
    ASSERT_EQ(fast, brute) << "particle " << p;
  }
}

TEST(VoxelizeBond, RowsMatchBruteForcePerBond) {
  const GridGeometry g = testGrid();
  const Structure s = randomStructure(g, 200, 400, 13);
  std::size_t nonEmpty = 0;
  for (std::size_t b = 0; b < s.brad.size(); ++b) {
    const auto p1 = std::size_t(s.pair[2 * b]), p2 = std::size_t(s.pair[2 * b + 1]);
    VoxelSet fast, brute;
    forEachBondVoxel(g, &s.pos[3 * p1], s.rad[p1], &s.pos[3 * p2], s.rad[p2], s.brad[b], [&](int i, int j, int k) {
      EXPECT_TRUE(fast.emplace(i, j, k).second) << "voxel reported twice";
    });
    const LatticeBond lb = latticeOf(g, s, b);
    for (int k = 0; k < g.dims[2]; ++k)
      for (int j = 0; j < g.dims[1]; ++j)
        for (int i = 0; i < g.dims[0]; ++i)
          if (inBond(lb, i, j, k)) brute.emplace(i, j, k);
    ASSERT_EQ(fast, brute) << "bond " << b;
    nonEmpty += !brute.empty();
  }
  EXPECT_GT(nonEmpty, 200u);  // the test exercises real bonds, not only empty ones
}

// Lattice-aligned centres with integer radii put many voxels exactly on the sphere and cylinder
// surfaces (and on the end planes of Eqs. 7-8): the row bounds must not lose any of them.
TEST(VoxelizeBond, ExactSurfaceTiesMatchBruteForce) {
  GridGeometry g = testGrid({48, 48, 48});
  g.origin = {0, 0, 0};
  const double vs = g.voxel_size;
  const int dirs[][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1},
                         {1, 2, 2}, {2, -1, 2}, {3, 4, 0}, {-3, 0, 4}, {2, 3, 6}, {1, -1, 0}, {5, 1, -2}};
  std::size_t surfaceVoxels = 0, total = 0;
  for (const auto& d : dirs)
    for (int len : {2, 3, 4}) {
      for (auto [R1, R2, rb] : {std::tuple{5.0, 5.0, 3.0}, std::tuple{3.0, 4.0, 2.0}, std::tuple{2.0, 2.0, 5.0},
                                std::tuple{0.0, 1.0, 1.0}, std::tuple{4.0, 6.0, 0.0}}) {
        const double c1[3] = {20 * vs, 21 * vs, 22 * vs};
        const double c2[3] = {c1[0] + len * d[0] * vs, c1[1] + len * d[1] * vs, c1[2] + len * d[2] * vs};
        const LatticeBond lb = latticeBond(latticeSphere(g, c1, R1 * vs), latticeSphere(g, c2, R2 * vs), rb);
        ASSERT_EQ(lb.rbsq, rb * rb);
        VoxelSet fast, brute;
        forEachBondVoxel(g, c1, R1 * vs, c2, R2 * vs, rb * vs, [&](int i, int j, int k) { fast.emplace(i, j, k); });
        for (int k = 0; k < g.dims[2]; ++k)
          for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i)
              if (inBond(lb, i, j, k)) {
                brute.emplace(i, j, k);
                const double dx = i - lb.c1[0], dy = j - lb.c1[1], dz = k - lb.c1[2];
                const double ex = lb.c2[0] - lb.c1[0], ey = lb.c2[1] - lb.c1[1], ez = lb.c2[2] - lb.c1[2];
                const double ee = ex * ex + ey * ey + ez * ez, de = dx * ex + dy * ey + dz * ez;
                surfaceVoxels += (dx * dx + dy * dy + dz * dz) * ee - de * de == lb.rbsq * ee || de == 0 || de == ee;
              }
        ASSERT_EQ(fast, brute) << "dir " << d[0] << d[1] << d[2] << " len " << len << " R1 " << R1 << " rb " << rb;
        total += brute.size();
      }
    }
  EXPECT_GT(surfaceVoxels, 1000u);  // ties were really exercised
  EXPECT_GT(total, 20000u);
}

// Clipped iteration (the block decomposition) gives exactly the voxels of the box.
TEST(VoxelizeBond, ClipBoxSelectsExactly) {
  const GridGeometry g = testGrid();
  const Structure s = randomStructure(g, 100, 200, 17);
  const VoxelBox clip{{5, 7, 9}, {50, 23, 30}};
  auto inside = [&](int i, int j, int k) {
    return i >= clip.lo[0] && i < clip.hi[0] && j >= clip.lo[1] && j < clip.hi[1] && k >= clip.lo[2] && k < clip.hi[2];
  };
  for (std::size_t b = 0; b < s.brad.size(); ++b) {
    const LatticeBond lb = latticeOf(g, s, b);
    VoxelSet all, clipped, expected;
    forEachBondRun(gridBox(g), lb, [&](int j, int k, int i0, int i1) {
      for (int i = i0; i < i1; ++i)
        if (inside(i, j, k)) expected.emplace(i, j, k);
    });
    forEachBondRun(clip, lb, [&](int j, int k, int i0, int i1) {
      for (int i = i0; i < i1; ++i) clipped.emplace(i, j, k);
    });
    ASSERT_EQ(clipped, expected) << "bond " << b;
  }
}

namespace {
// Lattice count of an axis-aligned bond from c1 to c1 + L e_x, by rows: disc points (dy,dz) with
// dy^2+dz^2 <= rb^2, and per row the i in [0, L] outside both end spheres.
std::size_t axisBondCount(int L, double R1, double R2, double rb) {
  std::size_t n = 0;
  const int m = int(std::ceil(rb)) + 1;
  for (int dz = -m; dz <= m; ++dz)
    for (int dy = -m; dy <= m; ++dy) {
      const double q = double(dy * dy + dz * dz);
      if (q > rb * rb) continue;
      for (int i = 0; i <= L; ++i)
        if (i * i + q > R1 * R1 && (L - i) * (L - i) + q > R2 * R2) ++n;
    }
  return n;
}
}  // namespace

TEST(VoxelizeBond, AxisBondCountsMatchLatticeCount) {
  GridGeometry g = testGrid({80, 80, 80});
  g.origin = {0, 0, 0};
  const double vs = g.voxel_size;
  for (int axis = 0; axis < 3; ++axis) {
    for (auto [L, R1, R2, rb] : {std::tuple{30, 5.0, 5.0, 3.0}, std::tuple{17, 6.2, 4.1, 2.7},
                                 std::tuple{12, 6.0, 6.0, 6.5}, std::tuple{40, 2.0, 3.0, 5.0}}) {
      double c1[3] = {20 * vs, 30 * vs, 25 * vs}, c2[3] = {c1[0], c1[1], c1[2]};
      c2[axis] += L * vs;
      std::size_t n = 0;
      forEachBondVoxel(g, c1, R1 * vs, c2, R2 * vs, rb * vs, [&](int, int, int) { ++n; });
      EXPECT_EQ(n, axisBondCount(L, R1, R2, rb)) << "axis " << axis << " L " << L;
    }
  }
}

// pi r_b^2 (L - r1 - r2) leaves out that the end spheres cut caps, not flat discs, out of the
// cylinder (+0.6 % here) and the lattice disc count of radius 15.7 (777 vs 774.4, +0.3 %); some
// radii are unlucky (15.3: +1.8 %), so the radius is fixed.
TEST(VoxelizeBond, ThickLongBondNearCylinderVolume) {
  const double vs = 12e-6, R = 40, rb = 15.7;
  const int L = 600;
  for (int axis = 0; axis < 3; ++axis) {
    GridGeometry g;
    g.voxel_size = vs;
    g.dims = {50, 50, 50};
    g.dims[axis] = L + 20;
    double c1[3] = {25 * vs, 25 * vs, 25 * vs}, c2[3] = {c1[0], c1[1], c1[2]};
    c1[axis] = 10 * vs;
    c2[axis] = (10 + L) * vs;
    std::size_t n = 0;
    forEachBondVoxel(g, c1, R * vs, c2, R * vs, rb * vs, [&](int, int, int) { ++n; });
    const double expected = M_PI * rb * rb * (L - 2 * R);
    EXPECT_NEAR(double(n) / expected, 1.0, 0.02) << "axis " << axis << " count " << n;
  }
}

TEST(Voxelize, MasksMatchDenseBruteForce) {
  const GridGeometry g = testGrid();
  const Structure s = randomStructure(g, 300, 900, 23);
  Progress progress("test", true);
  const Voxelization v = voxelize(g, s.P(), s.B(), &progress);
  std::vector<LatticeSphere> sp;
  for (std::size_t p = 0; p < s.rad.size(); ++p) sp.push_back(latticeSphere(g, &s.pos[3 * p], s.rad[p]));
  std::vector<LatticeBond> bd;
  for (std::size_t b = 0; b < s.brad.size(); ++b) bd.push_back(latticeOf(g, s, b));
  std::size_t np = 0, nb = 0, mismatches = 0;
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i) {
        bool part = false, bond = false;
        for (const auto& x : sp) part = part || inParticle(x, i, j, k);
        if (!part)
          for (const auto& x : bd) bond = bond || inBond(x, i, j, k);
        np += part, nb += bond;
        mismatches += (v.particle.get(i, j, k) != part) + (v.bond.get(i, j, k) != bond);
      }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(v.particleVoxels, np);
  EXPECT_EQ(v.bondVoxels, nb);
  EXPECT_EQ(v.particle.countOn(), np);
  EXPECT_EQ(v.bond.countOn(), nb);
  EXPECT_GT(np, 10000u);
  EXPECT_GT(nb, 1000u);
  // padding bits past nx stay zero (BitMask invariant)
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j) {
      const int w = v.particle.wordsPerRow - 1;
      EXPECT_EQ(v.particle.row(j, k)[w] & ~v.particle.validBits(w), 0u);
      EXPECT_EQ(v.bond.row(j, k)[w] & ~v.bond.validBits(w), 0u);
    }
}

TEST(Voxelize, EmptyStructureAndEmptyGrid) {
  const GridGeometry g = testGrid({10, 10, 10});
  const Voxelization v = voxelize(g, {}, {});
  EXPECT_EQ(v.particleVoxels + v.bondVoxels, 0u);
  GridGeometry e = g;
  e.dims = {0, 5, 5};
  const Structure s = randomStructure(g, 5, 3, 1);
  EXPECT_EQ(voxelize(e, s.P(), s.B()).particleVoxels, 0u);
}

TEST(Voxelize, GridForCoversWithMarginAndAligns) {
  GridGeometry ref = testGrid();
  ref.voxel_size = 12e-6;
  const Structure s = randomStructure(ref, 50, 1, 5);
  const int margin = 3;
  const GridGeometry g = gridFor(s.P(), ref.voxel_size, margin);
  for (int a = 0; a < 3; ++a) {
    const double n = g.origin[a] / g.voxel_size;
    EXPECT_NEAR(n, std::round(n), 1e-9);
  }
  const VoxelBox everywhere{{-1 << 20, -1 << 20, -1 << 20}, {1 << 20, 1 << 20, 1 << 20}};
  for (std::size_t p = 0; p < s.rad.size(); ++p)
    forEachParticleRun(everywhere, latticeSphere(g, &s.pos[3 * p], s.rad[p]), [&](int j, int k, int i0, int i1) {
      ASSERT_GE(i0, margin);
      ASSERT_LE(i1, g.dims[0] - margin);
      ASSERT_GE(j, margin);
      ASSERT_LT(j, g.dims[1] - margin);
      ASSERT_GE(k, margin);
      ASSERT_LT(k, g.dims[2] - margin);
    });
  // a different structure with the same voxel size lands on the same lattice
  Structure t = s;
  for (double& x : t.pos) x += 0.37e-3;
  const GridGeometry h = gridFor(t.P(), ref.voxel_size, 0);
  for (int a = 0; a < 3; ++a) {
    const double shift = (h.origin[a] - g.origin[a]) / g.voxel_size;
    EXPECT_NEAR(shift, std::round(shift), 1e-6);
  }
  EXPECT_THROW(gridFor({}, 12e-6, 1), InputError);
  EXPECT_THROW(gridFor(s.P(), -1.0, 1), InputError);
}

TEST(Voxelize, BadInputThrowsNamingArrayAndIndex) {
  const GridGeometry g = testGrid({10, 10, 10});
  const Structure base = randomStructure(g, 6, 4, 3);
  auto expectError = [&](const Structure& s, const std::string& needle) {
    try {
      voxelize(g, s.P(), s.B());
      ADD_FAILURE() << "no InputError for " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  Structure s = base;
  s.pos[3 * 4 + 1] = std::nan("");
  expectError(s, "particles.position[4][1]");
  s = base;
  s.rad[2] = std::nan("");
  expectError(s, "particles.radius[2]");
  s = base;
  s.rad[5] = -1e-3;
  expectError(s, "particles.radius[5]");
  s = base;
  s.pair[2 * 1 + 1] = 99;
  expectError(s, "bonds.pair[1][1]");
  s = base;
  s.pair[2 * 2] = -1;
  expectError(s, "bonds.pair[2][0]");
  s = base;
  s.pair[2 * 3] = s.pair[2 * 3 + 1];
  expectError(s, "bonds.pair[3]");
  s = base;
  s.brad[0] = -0.1;
  expectError(s, "bonds.radius[0]");
  s = base;
  s.pos[0] = std::numeric_limits<double>::infinity();
  expectError(s, "particles.position[0][0]");
  GridGeometry bad = g;
  bad.voxel_size = 0;
  EXPECT_THROW(voxelize(bad, base.P(), base.B()), InputError);
  ParticlesView missing{nullptr, nullptr, 3};
  EXPECT_THROW(voxelize(g, missing, {}), InputError);
}
