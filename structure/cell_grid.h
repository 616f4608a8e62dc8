#pragma once
// Uniform cell grid over particle centres for neighbour search (packing and bonding).
//
// Cells are at least as large as the search distance, so every neighbour of a point lies in the
// 3 x 3 x 3 block of cells around it. Particles are binned by a counting sort in index order, so
// each cell lists its particles in ascending index: a neighbour loop visits candidates in an order
// that depends only on the positions, never on threads (the packing's sums are deterministic).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

namespace pbpm {

class CellGrid {
public:
  CellGrid() = default;

  // pos: n x 3 centres (m). cell: edge length (m), > 0. The grid spans the centres' bounding box;
  // its size is capped at maxCells cells (the cell edge grows if needed), so a few far-away
  // points cannot exhaust memory.
  CellGrid(const double* pos, std::size_t n, double cell, std::size_t maxCells = std::size_t(1) << 24) {
    if (!(cell > 0) || !std::isfinite(cell)) throw std::invalid_argument("CellGrid: cell size must be finite and > 0");
    for (int a = 0; a < 3; ++a) {
      lo_[a] = std::numeric_limits<double>::infinity();
      double hi = -lo_[a];
      for (std::size_t i = 0; i < n; ++i) {
        lo_[a] = std::min(lo_[a], pos[3 * i + a]);
        hi = std::max(hi, pos[3 * i + a]);
      }
      if (n == 0) lo_[a] = hi = 0;
      span_[a] = hi - lo_[a];
    }
    h_ = cell;
    for (;;) {
      std::size_t total = 1;
      for (int a = 0; a < 3; ++a) {
        dims_[a] = std::max(1, int(std::min(span_[a] / h_, 1e9)) + 1);
        total *= std::size_t(dims_[a]);
      }
      if (total <= maxCells) break;
      h_ *= 1.25;
    }
    start_.assign(cellCount() + 1, 0);
    items_.resize(n);
    std::vector<std::uint32_t> cellOf(n);
    for (std::size_t i = 0; i < n; ++i) {
      cellOf[i] = std::uint32_t(cellIndex(pos + 3 * i));
      ++start_[cellOf[i] + 1];
    }
    for (std::size_t c = 0; c < cellCount(); ++c) start_[c + 1] += start_[c];
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) items_[fill[cellOf[i]]++] = std::uint32_t(i);
  }

  std::size_t cellCount() const { return std::size_t(dims_[0]) * dims_[1] * dims_[2]; }
  double cellSize() const { return h_; }

  std::array<int, 3> cellCoord(const double* x) const {
    std::array<int, 3> c;
    for (int a = 0; a < 3; ++a) {
      const double t = std::floor((x[a] - lo_[a]) / h_);
      c[a] = int(std::clamp(t, 0.0, double(dims_[a] - 1)));
    }
    return c;
  }
  std::size_t cellIndex(const double* x) const {
    const auto c = cellCoord(x);
    return std::size_t(c[0]) + std::size_t(dims_[0]) * (std::size_t(c[1]) + std::size_t(dims_[1]) * c[2]);
  }

  // Calls f(j) for every particle j in the 27 cells around x (x itself included if it is a
  // particle), cell by cell in z, y, x order, ascending index within a cell. Points outside the
  // grid are clamped to its border cells, which is exact because cells hold no points beyond it.
  template <class F>
  void forEachCandidate(const double* x, F&& f) const {
    const auto c = cellCoord(x);
    for (int k = std::max(0, c[2] - 1); k <= std::min(dims_[2] - 1, c[2] + 1); ++k)
      for (int j = std::max(0, c[1] - 1); j <= std::min(dims_[1] - 1, c[1] + 1); ++j)
        for (int i = std::max(0, c[0] - 1); i <= std::min(dims_[0] - 1, c[0] + 1); ++i) {
          const std::size_t ci = std::size_t(i) + std::size_t(dims_[0]) * (std::size_t(j) + std::size_t(dims_[1]) * k);
          for (std::uint32_t q = start_[ci]; q < start_[ci + 1]; ++q) f(items_[q]);
        }
  }

  // The particles in cell order (z, then y, then x), ascending index within a cell.
  const std::vector<std::uint32_t>& order() const { return items_; }

private:
  std::array<double, 3> lo_{0, 0, 0}, span_{0, 0, 0};
  std::array<int, 3> dims_{1, 1, 1};
  double h_ = 1;
  std::vector<std::uint32_t> start_, items_;
};

}  // namespace pbpm
