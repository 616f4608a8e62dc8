// forEachBondRun against forEachBondRunScan (the same runs, run for run) and against the
// inBond predicate voxel by voxel.
#include <gtest/gtest.h>

#include <random>
#include <tuple>
#include <vector>

#include "imaging/voxelize.h"

using namespace pbpm;

namespace {
using Runs = std::vector<std::tuple<int, int, int, int>>;
Runs slow(const VoxelBox& c, const LatticeBond& b) {
  Runs r;
  forEachBondRunScan(c, b, [&](int j, int k, int i0, int i1) { r.emplace_back(j, k, i0, i1); });
  return r;
}
Runs fast(const VoxelBox& c, const LatticeBond& b) {
  Runs r;
  forEachBondRun(c, b, [&](int j, int k, int i0, int i1) { r.emplace_back(j, k, i0, i1); });
  return r;
}
// Maximal runs of inBond over a box, by brute force.
Runs brute(const VoxelBox& c, const LatticeBond& b) {
  Runs r;
  for (int k = c.lo[2]; k < c.hi[2]; ++k)
    for (int j = c.lo[1]; j < c.hi[1]; ++j)
      for (int i = c.lo[0]; i < c.hi[0]; ++i) {
        if (!inBond(b, i, j, k)) continue;
        int e = i;
        while (e < c.hi[0] && inBond(b, e, j, k)) ++e;
        r.emplace_back(j, k, i, e);
        i = e;
      }
  return r;
}
}  // namespace

TEST(BondRuns, EqualsForEachBondRunOnRandomBonds) {
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<int> C(-30, 30);
  std::uniform_real_distribution<double> R(0.0, 14.0), U(0, 1);
  std::size_t voxels = 0;
  for (int n = 0; n < 4000; ++n) {
    LatticeBond b;
    for (int a = 0; a < 3; ++a) {
      b.c1[a] = C(rng) * 0.5;  // up to 15 voxels apart, some along axes, some coincident ends
      b.c2[a] = (n % 7 == 0 && a > 0) ? b.c1[a] : C(rng) * 0.5;
    }
    // positive lattice coordinates: forEachBondRunScan's contract (it marks "no open run" with -1)
    for (int a = 0; a < 3; ++a) b.c1[a] = 40 + std::round(b.c1[a]), b.c2[a] = 40 + std::round(b.c2[a]);
    b.r1sq = std::pow(R(rng), 2);
    b.r2sq = n % 5 == 0 ? b.r1sq : std::pow(R(rng), 2);
    b.rbsq = std::pow(U(rng) < 0.1 ? 0.3 * U(rng) : R(rng), 2);
    VoxelBox all{{0, 0, 0}, {100, 100, 100}};
    const Runs want = slow(all, b);
    ASSERT_EQ(fast(all, b), want) << "bond " << n;
    for (const auto& r : want) voxels += std::get<3>(r) - std::get<2>(r);
    // a clip box through the bond
    VoxelBox clip{{40 + C(rng), 40 + C(rng), 40 + C(rng)}, {0, 0, 0}};
    for (int a = 0; a < 3; ++a) clip.hi[a] = clip.lo[a] + 1 + int(U(rng) * 25);
    ASSERT_EQ(fast(clip, b), slow(clip, b)) << "bond " << n << " clipped";
  }
  EXPECT_GT(voxels, 100000u);
}

TEST(BondRuns, EqualsThePredicateAtNegativeIndices) {
  // runs that start below index 0 (voxels outside a grid, as trimming counts them)
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> C(-12, 12);
  std::uniform_real_distribution<double> R(0.5, 9.0);
  for (int n = 0; n < 300; ++n) {
    LatticeBond b;
    for (int a = 0; a < 3; ++a) b.c1[a] = C(rng), b.c2[a] = C(rng);
    b.r1sq = std::pow(R(rng), 2);
    b.r2sq = std::pow(R(rng), 2);
    b.rbsq = std::pow(R(rng), 2);
    const VoxelBox box{{-30, -30, -30}, {30, 30, 30}};
    ASSERT_EQ(fast(box, b), brute(box, b)) << "bond " << n;
  }
}
