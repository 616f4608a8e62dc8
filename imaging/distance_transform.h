#pragma once
// Exact squared Euclidean distance transform on a bit mask (Felzenszwalb & Huttenlocher,
// "Distance transforms of sampled functions", Theory of Computing 8, 2012): one 1-D lower
// envelope of parabolas per line and axis, lines in parallel. The one transform of the project:
// the pellet hull's signed distance (structure/hull.cpp) and porecompare's local thickness
// (analysis/distance.h) both call it.
//
// d[v] = squared distance, in voxels, from voxel v to the nearest voxel set in `feature` (0 on
// it); kNoFeature where there is none. With outsideIsFeature, every voxel just outside the grid
// counts as a feature voxel too. Values are exact integers (floats hold them exactly up to 2^24,
// a distance of 4096 voxels).
#include <vector>

#include "imaging/bitmask.h"

namespace pbpm {

inline constexpr float kNoFeature = 1e20f;

void squaredDistanceTransform(const BitMask& feature, std::vector<float>& d, bool outsideIsFeature = false);

}  // namespace pbpm
