// Fragments (analysis/fragments.h) on hand-built bond graphs with known components.
#include <gtest/gtest.h>

#include <vector>

#include "analysis/fragments.h"

namespace pbpm {
namespace {

struct P {
  std::uint32_t i, j;
};

Fragments run(std::size_t n, const std::vector<P>& pairs, const std::vector<int>& intact,
              const std::vector<int>& active = {}, const std::vector<double>& mass = {}) {
  return findFragments(
      n, pairs, [&](std::size_t b) { return intact[b] != 0; },
      [&](std::size_t k) { return active.empty() || active[k] != 0; }, mass.empty() ? nullptr : mass.data());
}

TEST(Fragments, ChainCutInTheMiddleGivesTwo) {
  // 0-1-2-3-4-5 with bond 2-3 broken: {0,1,2} and {3,4,5}.
  const std::vector<P> chain{{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}};
  const Fragments f = run(6, chain, {1, 1, 0, 1, 1});
  EXPECT_EQ(f.count(), 2u);
  EXPECT_EQ(f.id, (std::vector<std::uint32_t>{0, 0, 0, 1, 1, 1}));
  EXPECT_EQ(f.size, (std::vector<std::uint32_t>{3, 3}));
  EXPECT_DOUBLE_EQ(f.largestFraction(), 0.5);
  EXPECT_EQ(f.singles(), 0u);
}

TEST(Fragments, LabelsFollowTheSmallestParticleNotTheBondOrder) {
  // Two triangles {1,3,5} and {0,2,4} given in an order that meets the first one first.
  const std::vector<P> a{{3, 5}, {1, 5}, {1, 3}, {2, 4}, {0, 4}};
  const Fragments f = run(6, a, {1, 1, 1, 1, 1});
  EXPECT_EQ(f.id, (std::vector<std::uint32_t>{0, 1, 0, 1, 0, 1}));
}

TEST(Fragments, AllBondsBrokenEveryParticleIsOne) {
  const std::vector<P> g{{0, 1}, {1, 2}, {0, 2}};
  const Fragments f = run(4, g, {0, 0, 0});  // particle 3 had no bond at all
  EXPECT_EQ(f.count(), 4u);
  EXPECT_EQ(f.singles(), 4u);
  EXPECT_DOUBLE_EQ(f.largestFraction(), 0.25);
}

TEST(Fragments, RemovedParticlesBelongToNone) {
  // 0-1-2 with particle 1 removed: its bonds no longer join 0 and 2.
  const Fragments f = run(3, {{0, 1}, {1, 2}}, {1, 1}, {1, 0, 1});
  EXPECT_EQ(f.count(), 2u);
  EXPECT_EQ(f.id[1], kNoFragment);
  EXPECT_EQ(f.id[0], 0u);
  EXPECT_EQ(f.id[2], 1u);
}

TEST(Fragments, LargestFractionIsByMass) {
  // {0,1} of mass 1 + 1 against the single particle 2 of mass 8: the single is the largest.
  const Fragments f = run(3, {{0, 1}, {1, 2}}, {1, 0}, {}, {1.0, 1.0, 8.0});
  EXPECT_EQ(f.count(), 2u);
  EXPECT_DOUBLE_EQ(f.largestFraction(), 0.8);
}

TEST(Fragments, CycleAndDuplicateBondsCountOnce) {
  const Fragments f = run(4, {{0, 1}, {1, 2}, {2, 0}, {0, 1}, {2, 3}}, {1, 1, 1, 1, 1});
  EXPECT_EQ(f.count(), 1u);
  EXPECT_EQ(f.size[0], 4u);
}

}  // namespace
}  // namespace pbpm
