#pragma once
// A dense binary volume packed 64 voxels per word along x: the working format of the morphology
// and surface code. A 560 x 560 x 1110 mask takes 45 MB, and whole rows are combined with word
// operations (an exact Euclidean ball dilation is 49 word-row ORs per row for radius 4).
//
// Rows are (y, z) pairs; bit b of word w of row (y,z) is voxel x = 64*w + b. Bits past nx in the
// last word of a row are always zero (every operation keeps that invariant).
#include <bit>
#include <cstdint>
#include <utility>
#include <vector>

#include "imaging/volume.h"

namespace pbpm {

struct BitMask {
  GridGeometry geom;
  int wordsPerRow = 0;
  std::vector<std::uint64_t> words;

  BitMask() = default;
  explicit BitMask(const GridGeometry& g)
      : geom(g), wordsPerRow((g.dims[0] + 63) / 64),
        words(std::size_t(wordsPerRow) * g.dims[1] * g.dims[2], 0) {}

  int nx() const { return geom.dims[0]; }
  int ny() const { return geom.dims[1]; }
  int nz() const { return geom.dims[2]; }
  std::size_t rowIndex(int y, int z) const { return std::size_t(y) + std::size_t(ny()) * z; }
  std::uint64_t* row(int y, int z) { return words.data() + rowIndex(y, z) * wordsPerRow; }
  const std::uint64_t* row(int y, int z) const { return words.data() + rowIndex(y, z) * wordsPerRow; }

  bool get(int x, int y, int z) const { return (row(y, z)[x >> 6] >> (x & 63)) & 1u; }
  bool getOr0(int x, int y, int z) const {
    if (x < 0 || y < 0 || z < 0 || x >= nx() || y >= ny() || z >= nz()) return false;
    return get(x, y, z);
  }
  void set(int x, int y, int z, bool v = true) {
    std::uint64_t& w = row(y, z)[x >> 6];
    const std::uint64_t m = std::uint64_t(1) << (x & 63);
    w = v ? (w | m) : (w & ~m);
  }
  // Mask of the valid bits of word w of a row.
  std::uint64_t validBits(int w) const {
    const int rem = nx() - 64 * w;
    return rem >= 64 ? ~std::uint64_t(0) : ((std::uint64_t(1) << rem) - 1);
  }
  std::size_t countOn() const {
    std::size_t n = 0;
    for (auto w : words) n += std::popcount(w);
    return n;
  }
  // x of the first and the last on-voxel of row (y, z); {-1, -1} for an empty row.
  std::pair<int, int> rowSpan(int y, int z) const {
    const std::uint64_t* r = row(y, z);
    int first = -1, last = -1;
    for (int w = 0; w < wordsPerRow; ++w)
      if (r[w]) {
        if (first < 0) first = 64 * w + std::countr_zero(r[w]);
        last = 64 * w + 63 - std::countl_zero(r[w]);
      }
    return {first, last};
  }
};

}  // namespace pbpm
