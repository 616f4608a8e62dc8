// The compression curve (analysis/compression.h) on hand-made histories with known answers.
#include <gtest/gtest.h>

#include "analysis/compression.h"

namespace pbpm {
namespace {

// Platens at 1 mm/s each over 0.3 s (0.6 mm together) on a 6 mm pellet: 10 % strain; bonds break
// linearly, 2 % of the 1000 bonds per 1 % strain; a force ramp that drops after its peak at 6 % strain.
CompressionHistory ramp() {
  CompressionHistory h;
  for (int k = 0; k <= 300; ++k) {
    const double t = k * 1e-3, d = 1e-3 * t, e = 2 * d / 6e-3;
    h.displacementA.push_back(d);
    h.displacementB.push_back(d);
    const double f = e <= 0.06 + 1e-12 ? 100 * e : 2.0;
    h.forceA.push_back(-f);  // the reaction's sign does not matter
    h.forceB.push_back(f);
    h.brokenBonds.push_back(2000 * e);  // 20 of the 1000 bonds per 1 % strain
    h.contactFraction.push_back(0.05 + e);
    h.brokenPerContactParticle.push_back(3 * e);
    h.brokenPerOtherParticle.push_back(e);
  }
  return h;
}

TEST(Compression, StrainForcePeakAndBrokenBondsPerPercent) {
  const CompressionCurve c = compressionCurve(ramp(), 1000, 6e-3);
  ASSERT_EQ(c.strain.size(), 301u);
  EXPECT_NEAR(c.finalStrain, 0.1, 1e-12);
  EXPECT_NEAR(c.peakForce, 6.0, 1e-9);
  EXPECT_NEAR(c.peakStrain, 0.06, 1e-9);
  // 2000 e broken of 1000 bonds: a fraction of 2 e, 0.02 per 1 % strain, in each of the 10 intervals.
  ASSERT_EQ(c.brokenPerPercent.size(), 10u);
  for (const double b : c.brokenPerPercent) EXPECT_NEAR(b, 0.02, 1e-9);
  EXPECT_NEAR(c.meanBrokenPerPercent, 0.02, 1e-9);
  EXPECT_NEAR(c.finalBrokenFraction, 0.2, 1e-9);
  EXPECT_NEAR(c.brokenRatioContactToOther, 3.0, 1e-12);
  EXPECT_NEAR(c.contactFraction.back(), 0.15, 1e-12);
}

// A run that stops at 4.5 % strain has four complete 1 % intervals; no history gives no numbers.
TEST(Compression, IncompleteIntervalsAndEmptyHistory) {
  CompressionHistory h = ramp();
  for (auto* v : {&h.displacementA, &h.displacementB, &h.forceA, &h.forceB, &h.brokenBonds}) v->resize(136);
  const CompressionCurve c = compressionCurve(h, 1000, 6e-3);
  EXPECT_NEAR(c.finalStrain, 0.045, 1e-12);
  EXPECT_EQ(c.brokenPerPercent.size(), 4u);
  const CompressionCurve e = compressionCurve(CompressionHistory{}, 1000, 6e-3);
  EXPECT_TRUE(e.strain.empty());
  EXPECT_TRUE(std::isnan(e.meanBrokenPerPercent));
}

}  // namespace
}  // namespace pbpm
