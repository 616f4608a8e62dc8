// Bonding (step 3) against a brute-force O(N^2) pair search.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/error.h"
#include "structure/bonding.h"

using namespace pbpm;

TEST(Bonding, MatchesBruteForce) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0, 2e-3), R(80e-6, 140e-6);
  const std::size_t n = 1500;
  std::vector<double> x(3 * n), r(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) x[3 * i + a] = U(rng) - (a == 2 ? 1e-3 : 0);
    r[i] = R(rng);
  }
  const ParticlesView P{x.data(), r.data(), n};
  BondingParams p;
  p.initialRadiusFactor = 0.5;
  const BondList b = findBonds(P, p);
  std::vector<std::int64_t> want;
  std::vector<double> len;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double d = std::hypot(x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]);
      if (d - r[i] - r[j] < p.maxGap) {
        want.push_back(std::int64_t(i));
        want.push_back(std::int64_t(j));
        len.push_back(d);
      }
    }
  ASSERT_EQ(b.pair, want);
  ASSERT_EQ(b.length0.size(), len.size());
  for (std::size_t k = 0; k < len.size(); ++k) {
    EXPECT_DOUBLE_EQ(b.length0[k], len[k]);
    EXPECT_DOUBLE_EQ(b.radius[k], 0.5 * std::min(r[std::size_t(want[2 * k])], r[std::size_t(want[2 * k + 1])]));
  }
  EXPECT_GT(want.size(), 2 * n);  // a dense enough set to mean something
}

TEST(Bonding, GapIsStrictAndOverlapsBond) {
  // dyadic lengths, so that the gap at the threshold is computed exactly
  const double r = std::ldexp(1.0, -13), g = r;  // 122 um
  BondingParams p;
  p.maxGap = g;
  // p1: gap exactly g (not bonded: "less than"); p2: gap just below g; p3: overlapping p0
  std::vector<double> x = {0, 0, 0, 2 * r + g, 0, 0, 0, 2 * r + 0.999 * g, 0, 0, 0, 1.5 * r};
  std::vector<double> rad(4, r);
  const BondList b = findBonds({x.data(), rad.data(), 4}, p);
  const std::vector<std::int64_t> want = {0, 2, 0, 3};  // (1,3), (2,3): gaps ~1.35 r > g
  EXPECT_EQ(b.pair, want);
  EXPECT_DOUBLE_EQ(b.length0[1], 1.5 * r);
}

TEST(Bonding, RejectsBadParameters) {
  std::vector<double> x = {0, 0, 0}, r = {1e-4};
  BondingParams p;
  p.maxGap = std::nan("");
  EXPECT_THROW(findBonds({x.data(), r.data(), 1}, p), InputError);
  p = BondingParams{};
  p.initialRadiusFactor = 1.5;
  EXPECT_THROW(findBonds({x.data(), r.data(), 1}, p), InputError);
}

// bonding.target_ratio: the gap is chosen so that the bond count is ratio x N (random radii and
// positions: no ties), and bonding with that gap as max_gap gives the same bonds.
TEST(Bonding, TargetRatioFindsTheGap) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(0, 2e-3), R(80e-6, 140e-6);
  const std::size_t n = 1200;
  std::vector<double> x(3 * n), r(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) x[3 * i + a] = 2 * U(rng);  // 4 mm box: solid fraction ~0.1, gaps > 0
    r[i] = R(rng);
  }
  const ParticlesView P{x.data(), r.data(), n};
  for (double ratio : {1.0, 2.5, 4.0}) {
    BondingParams p;
    p.targetRatio = ratio;
    const BondList b = findBonds(P, p);
    EXPECT_EQ(b.length0.size(), static_cast<std::size_t>(std::llround(ratio * n))) << ratio;
    BondingParams q;
    q.maxGap = b.maxGap;
    EXPECT_EQ(findBonds(P, q).pair, b.pair);
  }
  BondingParams bad;
  bad.targetRatio = 10;  // more bonds than there are pairs closer than 2 r_max (5089)
  EXPECT_THROW(findBonds(P, bad), InputError);
}
