#pragma once
// The door from the solver to imaging (Sect. 2.5.2 during a run): as bonds break and pores open,
// the external area of each particle is re-detected on the voxelized current structure (particles
// and intact bonds, Eqs. 6-11, then dilation / flood fill / erosion and nearest-particle areas).
// The solver links neither OpenVDB nor ITK: it calls this interface, and bpm-run injects the
// imaging implementation (coupling/imaging_area_provider.h), as it injects the CUDA backend.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "solver/state.h"
#include "solver/vec3.h"

namespace pbpm {

struct AreaQuery {
  const std::vector<Vec3d>* position = nullptr;      // m, particle centres
  const std::vector<double>* radius = nullptr;       // m, current radii
  const std::vector<ParticlePair>* pair = nullptr;   // bonds
  const std::vector<double>* bondRadius = nullptr;   // m, current
  const std::vector<std::uint8_t>* intact = nullptr; // 1: the bond exists (broken bonds are not voxelized)
};

class ExternalAreaProvider {
public:
  virtual ~ExternalAreaProvider() = default;
  // m^2 per particle.
  virtual std::vector<double> areas(const AreaQuery& q) = 0;
  virtual std::string describe() const = 0;
};

// voxelSize (m) and probe diameter (m) of the detection (the paper: 12 um, 100 um).
using AreaProviderFactory = std::unique_ptr<ExternalAreaProvider> (*)(double voxelSize, double probeDiameter);

}  // namespace pbpm
