#pragma once
// Porosity of a pellet in the paper's sense (Sect. 3.3, Fig. 6/8; docs/porecompare.md): pores are
// the voxels that are not solid, counted inside the pellet's hull.
//  - hull: given by the caller; porecompare takes the hull ct2bpm packs the particles into
//    (structure/hull.h: the CT solid closed by a 500 um ball on a 2-voxel grid), so that model and
//    CT are counted in the same pellet volume.
//  - open pores: pore voxels inside the hull that the bed-material probe of Sect. 2.5.2 (100 um)
//    reaches from outside: the hull minus the object closed with that probe.
// Profiles are porosities in radial shells around the pellet axis (z, through the hull's centroid)
// and in axial slabs along z.
#include <cstddef>
#include <vector>

#include "imaging/bitmask.h"

namespace pbpm {

// The object of Sect. 2.5.2's closing of `solid` with a ball of `diameter` (m), on solid's grid
// (imaging/surface.h: dilation, flood fill of the outside from the padded boundary, erosion).
BitMask closedObject(const BitMask& solid, double diameter);

struct Profile {
  std::vector<double> centre;    // m: radius from the axis (radial) or z (axial) of each bin
  std::vector<double> porosity;  // pore voxels / hull voxels in the bin (NaN: no hull voxel)
  std::vector<std::size_t> hullVoxels;
};

struct PorosityResult {
  std::size_t hullVoxels = 0, poreVoxels = 0, openPoreVoxels = 0;
  double porosity = 0;       // pores in the hull / hull
  double openPorosity = 0;   // open pores in the hull / hull
  double axisX = 0, axisY = 0;  // m, the hull's centroid axis
  Profile radial, axial;
};

// pore = hull & ~solid; open = pore & ~closedObject(solid, probe). bins: radial and axial.
PorosityResult porosity(const BitMask& solid, const BitMask& hull, const BitMask& probeClosed, int radialBins = 30,
                        int axialBins = 60);

// 2 |A & B| / (|A| + |B|) counted inside `within` (1 when both are empty).
double dice(const BitMask& a, const BitMask& b, const BitMask& within);

}  // namespace pbpm
