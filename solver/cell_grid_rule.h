#pragma once
// The cell grid of the neighbour list, one rule for the CPU (solver/neighbor.cpp) and the CUDA
// (solver/cuda/neighbor.cu) builds, so that both list the same pairs (C++17: the CUDA host code
// includes it). The cell edge is a little above the largest cutoff 2 R_max + skin, so rounding of
// the cell coordinates cannot put a listed pair two cells apart; the number of cells is capped at
// ~2 per active particle by enlarging the cells.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>

namespace pbpm {

struct CellGridShape {
  double cell;            // m
  std::int64_t dims[3];
};

// ext: extent of the active particles' bounding box per axis (m); rMax: largest radius; active:
// number of active particles. Throws std::runtime_error for non-finite positions or radii.
inline CellGridShape cellGridShape(const double ext[3], double rMax, double skin, std::size_t active) {
  if (!std::isfinite(ext[0] + ext[1] + ext[2]) || !std::isfinite(rMax))
    throw std::runtime_error("neighbour list: non-finite particle position or radius");
  double cell = std::max((2.0 * rMax + skin) * 1.0001, 1e-300);
  const double cap = 2.0 * static_cast<double>(active) + 8.0;
  double d[3];
  for (;;) {
    for (int a = 0; a < 3; ++a) d[a] = std::floor(ext[a] / cell) + 1.0;
    if (d[0] * d[1] * d[2] <= cap) break;
    cell *= std::max(1.26, std::cbrt(d[0] * d[1] * d[2] / cap));
  }
  CellGridShape g{cell, {0, 0, 0}};
  for (int a = 0; a < 3; ++a) g.dims[a] = static_cast<std::int64_t>(d[a]);
  return g;
}

}  // namespace pbpm
