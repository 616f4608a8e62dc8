#pragma once
// The cell grid of the neighbour list, one rule for the CPU (solver/neighbor.cpp) and the CUDA
// (solver/cuda/neighbor.cu) builds (C++17 + PBPM_HD: the CUDA code includes it). The cell edge is a
// little above the largest cutoff 2 R_max + skin, so rounding of the cell coordinates cannot put a
// listed pair two cells apart. Cell coordinates are clamped to the grid's range (clamping never
// moves two coordinates further apart, so a listed pair stays in neighbouring cells).
//
// Dense grid: while the bounding box holds at most ~2 cells per active particle, a cell's bucket is
// its linear index. Hashed grid: when particles are spread out (a particle or a fragment that flew
// off: the box grows without bound while the particles do not), the cells keep their edge and are
// hashed into 2 N + 8 buckets, so the work stays ~27 cells x the particles per cell whatever the
// extent (enlarging the cells instead put the whole pellet into a few cells: O(N^2) per build).
// Distinct cells may share a bucket: their particles are extra candidates, rejected by distance.
// Hashed coordinates are taken from the origin in double (x / cell + 2^29), not from the box corner,
// so that a far particle cannot cost the others their coordinate precision.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "solver/hd.h"
#include "solver/vec3.h"

namespace pbpm {

// Hashed grids: coordinates x / cell + 2^29, clamped to [0, 2^30) (+-145 km for 0.27 mm cells).
constexpr std::int64_t kMaxCellCoord = std::int64_t(1) << 30;
constexpr double kHashedCellOffset = double(std::int64_t(1) << 29);

struct CellGridShape {
  double cell;              // m
  std::int64_t dims[3];     // cells per axis (hashed: kMaxCellCoord, the coordinate range)
  std::uint64_t buckets;    // dense: dims[0] dims[1] dims[2]; hashed: 2 N + 8
  bool hashed;
};

// ext: extent of the active particles' bounding box per axis (m); rMax: largest radius; active:
// number of active particles. Throws std::runtime_error for non-finite positions or radii.
inline CellGridShape cellGridShape(const double ext[3], double rMax, double skin, std::size_t active) {
  if (!std::isfinite(ext[0] + ext[1] + ext[2]) || !std::isfinite(rMax))
    throw std::runtime_error("neighbour list: non-finite particle position or radius");
  const double cell = std::max((2.0 * rMax + skin) * 1.0001, 1e-300);
  const double cap = 2.0 * static_cast<double>(active) + 8.0;
  double d[3];
  for (int a = 0; a < 3; ++a) d[a] = std::floor(ext[a] / cell) + 1.0;
  CellGridShape g{cell, {0, 0, 0}, 0, false};
  if (d[0] * d[1] * d[2] <= cap) {
    for (int a = 0; a < 3; ++a) g.dims[a] = static_cast<std::int64_t>(d[a]);
    g.buckets = static_cast<std::uint64_t>(g.dims[0] * g.dims[1] * g.dims[2]);
  } else {
    g.hashed = true;
    for (int a = 0; a < 3; ++a) g.dims[a] = kMaxCellCoord;
    g.buckets = static_cast<std::uint64_t>(cap);
  }
  return g;
}

// Cell coordinate of v = (x - lo) / cell, clamped to [0, d - 1] (NaN: 0) before any conversion.
template <class T>
PBPM_HD std::int64_t cellCoord(T v, std::int64_t d) {
  if (!(v > T(0))) return 0;
  if (v >= T(d - 1)) return d - 1;
  return static_cast<std::int64_t>(v);
}

// The cell of position x: dense, from the box corner lo in T (cellSize = T(cell)); hashed, from the
// origin in double.
template <class T>
PBPM_HD void cellCoords(const Vec3<T>& x, const Vec3<T>& lo, T cellSize, double cell, const std::int64_t dims[3],
                        bool hashed, std::int64_t c[3]) {
  if (hashed) {
    c[0] = cellCoord(double(x.x) / cell + kHashedCellOffset, dims[0]);
    c[1] = cellCoord(double(x.y) / cell + kHashedCellOffset, dims[1]);
    c[2] = cellCoord(double(x.z) / cell + kHashedCellOffset, dims[2]);
  } else {
    const Vec3<T> r = (x - lo) / cellSize;
    c[0] = cellCoord(r.x, dims[0]);
    c[1] = cellCoord(r.y, dims[1]);
    c[2] = cellCoord(r.z, dims[2]);
  }
}

// The bucket of cell (x, y, z).
PBPM_HD std::uint64_t cellBucket(std::int64_t x, std::int64_t y, std::int64_t z, const std::int64_t dims[3],
                                 std::uint64_t buckets, bool hashed) {
  if (!hashed) return static_cast<std::uint64_t>(x + dims[0] * (y + dims[1] * z));
  std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
                    static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^
                    static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ull;
  h ^= h >> 29;
  return h % buckets;
}

}  // namespace pbpm
