// Progress: the fraction done and its floor (a run that stops at a conversion criterion before its
// end time reports the conversion, not the steps towards the end time).
#include <gtest/gtest.h>

#include "common/progress.h"

namespace pbpm {
namespace {

TEST(Progress, FractionIsTheUnitsOrTheCallersFloorWhicheverIsLarger) {
  Progress p("test", true);
  p.stage("steps", 1000);
  p.advance(100);
  EXPECT_DOUBLE_EQ(p.fraction(), 0.1);
  p.setFractionFloor(0.4);  // e.g. 40 % of the biomass converted towards the stop criterion
  EXPECT_DOUBLE_EQ(p.fraction(), 0.4);
  p.advance(400);
  EXPECT_DOUBLE_EQ(p.fraction(), 0.5);  // the units ahead again
  p.setFractionFloor(1.5);
  EXPECT_DOUBLE_EQ(p.fraction(), 1.0);  // never above 1
  p.stage("next", 10);                  // a new stage forgets the floor
  EXPECT_DOUBLE_EQ(p.fraction(), 0.0);
}

}  // namespace
}  // namespace pbpm
