#pragma once
// The imaging implementation of the solver's ExternalAreaProvider (solver/external_area.h): the
// current particles and intact bonds voxelized on a grid around them (imaging/voxelize.h), the
// surface of Sect. 2.5.2 (imaging/surface.h: exact-ball dilation, flood fill from the domain
// boundary, erosion, boundary voxels) and each boundary voxel's area given to the nearest particle.
// bpm-run passes makeImagingAreaProvider as the factory.
#include <memory>

#include "solver/external_area.h"

namespace pbpm {

std::unique_ptr<ExternalAreaProvider> makeImagingAreaProvider(double voxelSize, double probeDiameter);

}  // namespace pbpm
