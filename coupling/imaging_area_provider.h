#pragma once
// The imaging implementation of the solver's ExternalAreaProvider (solver/external_area.h): the
// current particles and intact bonds voxelized on a grid around them (imaging/voxelize.h), the
// surface of Sect. 2.5.2 (imaging/surface.h: exact-ball dilation, flood fill from the domain
// boundary, erosion, boundary voxels) and each boundary voxel's area given to the nearest particle.
// bpm-run passes makeImagingAreaProvider as the factory.
//
// Clusters: particles whose spheres come closer than twice the morphological reach (probe radius
// + 3 voxels), or that share an intact bond, are one cluster, and clusters whose boxes (grown by
// the reach) overlap are merged (one might sit in a closed cavity of the other). Each cluster is
// detected on its own window of one global voxel lattice: fragments that fly off the pellet do not
// blow up the grid, and the areas equal the whole-domain detection's.
#include <cstdint>
#include <memory>
#include <vector>

#include "solver/external_area.h"

namespace pbpm {

std::unique_ptr<ExternalAreaProvider> makeImagingAreaProvider(double voxelSize, double probeDiameter);

// The same detection on one grid around all particles (the reference of the clustered one).
std::unique_ptr<ExternalAreaProvider> makeWholeDomainAreaProvider(double voxelSize, double probeDiameter);

// Cluster label (the smallest particle index of its cluster) per particle; reach in m.
std::vector<std::uint32_t> surfaceClusters(const AreaQuery& q, double reach);

}  // namespace pbpm
