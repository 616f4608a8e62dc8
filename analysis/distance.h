#pragma once
// Exact Euclidean distance transform and local thickness of a binary volume (the pore-size
// analysis of porecompare; PoreSpy's and BoneJ's "local thickness").
//
// squaredDistance(m): for every voxel that is on in m, the squared Euclidean distance (in voxel
// units, an exact integer) to the nearest voxel that is off; off voxels get 0. Voxels outside the
// grid count as off (a pore is measured inside the volume). The project's one distance transform,
// imaging/distance_transform.h, on the complement.
//
// localThickness(m, d2): per on-voxel the diameter (voxels) of the largest ball inside m that
// covers it: max over centres c with |x - c|^2 < d2(c) of 2 sqrt(d2(c)). Only the centres whose
// ball is not inside a neighbour's ball are painted (r_n >= r_c + |n - c| for a 26-neighbour n),
// row by row as intervals (cost ~ sum of r^2, not r^3); each z slice is written by one task, so
// the result is independent of the thread count.
#include <cstdint>
#include <vector>

#include "imaging/bitmask.h"

namespace pbpm {

std::vector<float> squaredDistance(const BitMask& m);

// Diameters in voxels (0 where m is off); d2 from squaredDistance(m).
std::vector<float> localThickness(const BitMask& m, const std::vector<float>& d2);

// Volume-weighted distribution of the local thickness over the on-voxels (diameters in m).
struct PoreSizes {
  std::size_t voxels = 0;
  double mean = 0, d10 = 0, d50 = 0, d90 = 0;  // m; d50 is the volume-weighted median
  std::vector<double> binEdges;                // m, for the histogram
  std::vector<double> volumeFraction;          // per bin, sums to 1
};
PoreSizes poreSizes(const std::vector<float>& thickness, double voxelSize, int bins = 40);
// The same from a pore mask, holding at most the distance transform and one covering-radius array
// at a time (porecompare: ~2.7 GB instead of ~4 GB for a 332 M-voxel pellet).
PoreSizes poreSizesOf(const BitMask& pores, int bins = 40);

}  // namespace pbpm
