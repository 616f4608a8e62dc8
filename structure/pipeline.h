#pragma once
// The structure generator of Sect. 2.2.2 end to end: CT solid mask -> bonded-particle structure.
//   1 hull + force-biased packing   (hull.h, packing.h)
//   2 pore carving                  (carving.h)
//   3 bonding                       (bonding.h)
//   4 bond trimming                 (trimming.h)
//   5 flux normalization            (normalize.h)
//   6 external areas (Sect. 2.5.2)  (imaging/surface.h on the voxelized structure)
// Every voxel operation runs on the lattice of the CT mask (same origin and voxel size), so
// particle, bond, pore and hull voxels line up one to one.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "imaging/bitmask.h"
#include "imaging/surface.h"
#include "imaging/voxelize.h"
#include "structure/bonding.h"
#include "structure/carving.h"
#include "structure/hull.h"
#include "structure/normalize.h"
#include "structure/packing.h"
#include "structure/structure.h"
#include "structure/trimming.h"

namespace pbpm {

class Progress;

struct BuildParams {
  HullParams hull;
  PackingParams packing;
  CarvingParams carving;
  BondingParams bonding;
  TrimmingParams trimming;
  NormalizeParams normalize;
  SurfaceOptions surface;  // probe 100 um (paper Sect. 2.5.2); area rule: see imaging/surface.h
  std::uint64_t seed = 1;
};

// Throws InputError naming the first bad field.
void validate(const BuildParams& p);

struct BuildReport {
  struct Step {
    std::string name;
    double seconds = 0;     // wall clock
    double cpuSeconds = 0;  // CPU time of the whole process (all threads) during the step
  };
  std::vector<Step> steps;  // in pipeline order
  std::string hull;         // Hull::describe()
  double hullVolume = 0;    // m^3
  std::size_t hullVoxels = 0;
  PackingResult packing;    // without positions
  // porosities inside the hull (1 - occupied / hull voxels)
  double ctPorosity = 0;              // the CT mask
  double packingVoxelPorosity = 0;    // particle voxels of the packing (before carving)
  double structurePorosity = 0;       // particle | bond voxels of the final structure
  double structureParticlePorosity = 0;  // particle voxels only
  std::size_t carvedParticles = 0;
  std::size_t particles = 0;
  std::size_t bondsFound = 0, bondsReduced = 0, bondsDeleted = 0, bondsEmpty = 0, bonds = 0;
  double bondRatioFound = 0, bondRatio = 0;  // bonds per particle
  double bondMaxGap = 0;                     // m: the gap used for bonding (chosen with bonding.target_ratio)
  NormalizeResult normalize;          // without radii
  std::array<double, 3> bondRadiusMeanByAxis{0, 0, 0};  // mean final radius of bonds closest to each axis (m)
  double bondRadiusMean = 0, bondRadiusMin = 0, bondRadiusMax = 0;  // m
  std::size_t boundaryVoxels = 0;
  double externalArea = 0;            // m^2, sum over particles
  std::size_t surfaceParticles = 0;   // particles with external area > 0
};

// The structure's particle and bond voxel masks, for --vdb output.
struct BuildVoxels {
  BitMask particle, bond;
};

// Runs steps 1-6 on a solid mask (true = solid; geometry = the CT volume's). Fills `report` (may be
// null) and `voxels` (may be null). The returned structure has no attributes except those of the
// generator's results; parameters and provenance are added by the caller (build_config.h).
// Throws InputError for unusable input (empty mask, radius larger than the hull, every particle
// carved away) and Interrupted when cancelled.
Structure buildStructure(const BitMask& solid, const BuildParams& p, BuildReport* report = nullptr,
                         BuildVoxels* voxels = nullptr, Progress* progress = nullptr);

}  // namespace pbpm
