#pragma once
// The simulated state that porecompare voxelizes: a structure.h5 (ct2bpm build) or one snapshot of
// a results.h5 (bpm-run; docs/results.md): particle centres, radii, internal porosity phi (Eq. 33;
// 0 for a structure), the bonds and whether each is intact. The results-file reader shared by
// porecompare and its tests.
#include <cstdint>
#include <string>
#include <vector>

namespace pbpm {

struct ModelState {
  std::vector<double> position;        // N x 3, m
  std::vector<double> radius;          // N, m
  std::vector<double> porosity;        // N (zeros without the field)
  std::vector<std::int64_t> pair;      // M x 2
  std::vector<double> bondRadius;      // M, m
  std::vector<double> restLength;      // M, m: the bond's (shrunk) rest length (empty if not stored)
  std::vector<std::uint8_t> active;    // N: 0 once the run removed the particle
  std::vector<std::uint8_t> intact;    // M
  std::vector<double> mass;            // N, kg (empty for a structure): the mechanics' (mass-scaled) mass
  std::vector<double> speciesMass;     // N, kg: moisture + biomass + char of a coupled run (empty if not stored)
  std::string scene;                   // the results file's resolved scene (TOML; "" for a structure)
  double time = 0;                     // s (snapshot time; 0 for a structure)
  std::string snapshot;                // "000012" or "" for a structure
  double voxelSize = 0;                // m, the structure's voxel size (0 if not recorded)
};

// The /history columns of a results file that exist among `names` (name -> values).
std::vector<std::pair<std::string, std::vector<double>>> readHistory(const std::string& path,
                                                                     const std::vector<std::string>& names);

// Throws InputError naming the file and dataset when something is missing or malformed.
ModelState readStructureState(const std::string& path);
// snapshot: "last" or a number (the NNNNNN of /snapshots/NNNNNN).
ModelState readResultsState(const std::string& path, const std::string& snapshot);

}  // namespace pbpm
