#include "imaging/morphology.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "common/error.h"
#include "imaging/bitrow.h"

namespace pbpm {
using bitrow::Word;

std::size_t Ball::voxelCount() const {
  std::size_t n = 0;
  for (const auto& c : chords) n += 2 * c.halfWidth + 1;
  return n;
}

Ball makeBall(double radiusVoxels) {
  if (!(radiusVoxels >= 0) || radiusVoxels > 63)
    throw InputError("ball radius " + std::to_string(radiusVoxels) +
                     " voxels: expected a finite value in [0, 63]");
  Ball b;
  b.radius = radiusVoxels;
  const double r2 = radiusVoxels * radiusVoxels + 1e-9;
  b.reach = int(std::floor(radiusVoxels + 1e-9));
  for (int dz = -b.reach; dz <= b.reach; ++dz)
    for (int dy = -b.reach; dy <= b.reach; ++dy) {
      const double rest = r2 - double(dy) * dy - double(dz) * dz;
      if (rest < 0) continue;
      b.chords.push_back({dy, dz, int(std::floor(std::sqrt(rest)))});
    }
  return b;
}

double probeRadiusVoxels(double diameter, double voxelSize) {
  if (!(diameter > 0) || !std::isfinite(diameter))
    throw InputError("probe diameter " + std::to_string(diameter) + " m: expected a positive length");
  if (!(voxelSize > 0) || !std::isfinite(voxelSize))
    throw InputError("voxel size " + std::to_string(voxelSize) + " m: expected a positive length");
  return std::round(diameter / voxelSize) / 2.0;
}

namespace {

template <bool Dilate>
BitMask morph(const BitMask& in, const Ball& ball) {
  const int nw = in.wordsPerRow, ny = in.ny(), nz = in.nz();
  const Word last = in.validBits(nw - 1);
  // x-dilated (or eroded) copies, one per distinct chord half-width
  std::map<int, BitMask> xs;
  for (const auto& c : ball.chords) xs.try_emplace(c.halfWidth, in.geom);
  for (auto& [w, m] : xs) {
    const int hw = w;
    BitMask& dst = m;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, std::size_t(ny) * nz),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t row = r.begin(); row != r.end(); ++row)
                          bitrow::xMorph<Dilate>(in.words.data() + row * nw,
                                                 dst.words.data() + row * nw, nw, hw, last);
                      });
  }
  std::vector<std::pair<const BallChord*, const BitMask*>> chords;
  for (const auto& c : ball.chords) chords.emplace_back(&c, &xs.at(c.halfWidth));

  BitMask out(in.geom);
  tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int>& r) {
    for (int z = r.begin(); z != r.end(); ++z)
      for (int y = 0; y < ny; ++y) {
        Word* o = out.row(y, z);
        if constexpr (!Dilate) std::fill(o, o + nw, ~Word(0));
        bool empty = false;
        for (const auto& [c, m] : chords) {
          const int yy = y + c->dy, zz = z + c->dz;
          if (yy < 0 || zz < 0 || yy >= ny || zz >= nz) {
            if constexpr (!Dilate) { empty = true; break; }
            continue;
          }
          const Word* s = m->row(yy, zz);
          for (int i = 0; i < nw; ++i) {
            if constexpr (Dilate) o[i] |= s[i];
            else o[i] &= s[i];
          }
        }
        if (empty) std::fill(o, o + nw, Word(0));
        o[nw - 1] &= last;
      }
  });
  return out;
}

struct Run {
  int x0, x1;  // inclusive
};

int findRoot(std::vector<std::uint32_t>& parent, std::uint32_t a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return int(a);
}
void unite(std::vector<std::uint32_t>& parent, std::uint32_t a, std::uint32_t b) {
  a = std::uint32_t(findRoot(parent, a));
  b = std::uint32_t(findRoot(parent, b));
  if (a == b) return;
  if (a < b) parent[b] = a;
  else parent[a] = b;
}

}  // namespace

BitMask dilate(const BitMask& in, const Ball& ball) { return morph<true>(in, ball); }
BitMask erode(const BitMask& in, const Ball& ball) { return morph<false>(in, ball); }

BitMask floodFillFromBoundary(const BitMask& open) {
  const int nx = open.nx(), ny = open.ny(), nz = open.nz();
  const std::size_t rows = std::size_t(ny) * nz;
  // 1. runs of every row (count, prefix sum, fill)
  std::vector<std::uint32_t> start(rows + 1, 0);
  auto forRuns = [&](std::size_t row, auto&& f) {
    const Word* w = open.words.data() + row * open.wordsPerRow;
    int x = bitrow::nextBit(w, nx, 0, true);
    while (x < nx) {
      const int e = bitrow::nextBit(w, nx, x, false);
      f(x, e - 1);
      x = e < nx ? bitrow::nextBit(w, nx, e, true) : nx;
    }
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows), [&](const auto& r) {
    for (std::size_t row = r.begin(); row != r.end(); ++row) {
      std::uint32_t n = 0;
      forRuns(row, [&](int, int) { ++n; });
      start[row + 1] = n;
    }
  });
  std::partial_sum(start.begin(), start.end(), start.begin());
  const std::size_t nRuns = start[rows];
  std::vector<Run> runs(nRuns);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows), [&](const auto& r) {
    for (std::size_t row = r.begin(); row != r.end(); ++row) {
      std::uint32_t k = start[row];
      forRuns(row, [&](int a, int b) { runs[k++] = {a, b}; });
    }
  });
  // 2. union overlapping runs of face-adjacent rows; z slabs in parallel, then the slab seams
  std::vector<std::uint32_t> parent(nRuns);
  std::iota(parent.begin(), parent.end(), 0u);
  auto uniteRows = [&](std::size_t ra, std::size_t rb) {
    std::uint32_t i = start[ra], ie = start[ra + 1], j = start[rb], je = start[rb + 1];
    while (i < ie && j < je) {
      if (runs[i].x0 <= runs[j].x1 && runs[j].x0 <= runs[i].x1) unite(parent, i, j);
      if (runs[i].x1 < runs[j].x1) ++i;
      else ++j;
    }
  };
  const int slabs = std::max(1, std::min(nz, 64));
  auto slabBegin = [&](int s) { return int(std::int64_t(nz) * s / slabs); };
  tbb::parallel_for(0, slabs, [&](int s) {
    for (int z = slabBegin(s); z < slabBegin(s + 1); ++z)
      for (int y = 0; y < ny; ++y) {
        const std::size_t row = open.rowIndex(y, z);
        if (y > 0) uniteRows(row, open.rowIndex(y - 1, z));
        if (z > slabBegin(s)) uniteRows(row, open.rowIndex(y, z - 1));
      }
  });
  for (int s = 1; s < slabs; ++s) {
    const int z = slabBegin(s);
    if (z <= 0 || z >= nz) continue;
    for (int y = 0; y < ny; ++y) uniteRows(open.rowIndex(y, z), open.rowIndex(y, z - 1));
  }
  // 3. components touching the domain boundary
  std::vector<std::uint8_t> outside(nRuns, 0);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const std::size_t row = open.rowIndex(y, z);
      const bool faceRow = y == 0 || z == 0 || y == ny - 1 || z == nz - 1;
      for (std::uint32_t k = start[row]; k < start[row + 1]; ++k)
        if (faceRow || runs[k].x0 == 0 || runs[k].x1 == nx - 1) outside[findRoot(parent, k)] = 1;
    }
  BitMask out(open.geom);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows), [&](const auto& r) {
    for (std::size_t row = r.begin(); row != r.end(); ++row) {
      Word* o = out.words.data() + row * out.wordsPerRow;
      for (std::uint32_t k = start[row]; k < start[row + 1]; ++k) {
        // roots were fully resolved above only for boundary runs; resolve without writing here
        std::uint32_t a = k;
        while (parent[a] != a) a = parent[a];
        if (!outside[a]) continue;
        for (long x = runs[k].x0; x <= runs[k].x1; x += 64)
          bitrow::or64(o, out.wordsPerRow, x, ~Word(0), int(std::min<long>(64, runs[k].x1 - x + 1)));
      }
    }
  });
  return out;
}

BitMask innerBoundary(const BitMask& m) {
  const int nw = m.wordsPerRow, ny = m.ny(), nz = m.nz();
  BitMask out(m.geom);
  tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int>& r) {
    for (int z = r.begin(); z != r.end(); ++z)
      for (int y = 0; y < ny; ++y) {
        const Word* c = m.row(y, z);
        const Word* ym = y > 0 ? m.row(y - 1, z) : nullptr;
        const Word* yp = y + 1 < ny ? m.row(y + 1, z) : nullptr;
        const Word* zm = z > 0 ? m.row(y, z - 1) : nullptr;
        const Word* zp = z + 1 < nz ? m.row(y, z + 1) : nullptr;
        Word* o = out.row(y, z);
        for (int i = 0; i < nw; ++i) {
          const Word l = i > 0 ? c[i - 1] : 0, rr = i + 1 < nw ? c[i + 1] : 0;
          Word all = ((c[i] << 1) | (l >> 63)) & ((c[i] >> 1) | (rr << 63));
          all &= ym ? ym[i] : 0;
          all &= yp ? yp[i] : 0;
          all &= zm ? zm[i] : 0;
          all &= zp ? zp[i] : 0;
          o[i] = c[i] & ~all;
        }
      }
  });
  return out;
}

BitMask pad(const BitMask& m, int margin) {
  GridGeometry g = m.geom;
  for (int a = 0; a < 3; ++a) {
    g.dims[a] += 2 * margin;
    g.origin[a] -= margin * g.voxel_size;
  }
  BitMask out(g);
  tbb::parallel_for(0, m.nz(), [&](int z) {
    for (int y = 0; y < m.ny(); ++y) {
      const Word* s = m.row(y, z);
      Word* d = out.row(y + margin, z + margin);
      for (long x = 0; x < m.nx(); x += 64)
        bitrow::or64(d, out.wordsPerRow, x + margin, bitrow::read64(s, m.wordsPerRow, x),
                     int(std::min<long>(64, m.nx() - x)));
    }
  });
  return out;
}

BitMask crop(const BitMask& m, const GridGeometry& target) {
  int off[3];
  for (int a = 0; a < 3; ++a) {
    const double o = (target.origin[a] - m.geom.origin[a]) / m.geom.voxel_size;
    off[a] = int(std::lround(o));
    if (std::abs(o - off[a]) > 1e-6 || off[a] < 0 || off[a] + target.dims[a] > m.geom.dims[a])
      throw std::logic_error("crop: target geometry is not a sub-grid of the mask");
  }
  BitMask out(target);
  tbb::parallel_for(0, target.dims[2], [&](int z) {
    for (int y = 0; y < target.dims[1]; ++y) {
      const Word* s = m.row(y + off[1], z + off[2]);
      Word* d = out.row(y, z);
      for (long x = 0; x < target.dims[0]; x += 64)
        bitrow::or64(d, out.wordsPerRow, x, bitrow::read64(s, m.wordsPerRow, x + off[0]),
                     int(std::min<long>(64, target.dims[0] - x)));
    }
  });
  return out;
}

GridGeometry boundingGrid(const BitMask& m) {
  const GridGeometry& g = m.geom;
  int lo[3] = {g.dims[0], g.dims[1], g.dims[2]}, hi[3] = {-1, -1, -1};
  for (int z = 0; z < g.dims[2]; ++z)
    for (int y = 0; y < g.dims[1]; ++y) {
      const auto [first, last] = m.rowSpan(y, z);
      if (first < 0) continue;
      lo[0] = std::min(lo[0], first), hi[0] = std::max(hi[0], last);
      lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y), lo[2] = std::min(lo[2], z), hi[2] = std::max(hi[2], z);
    }
  if (hi[0] < 0) return g;
  GridGeometry b = g;
  for (int a = 0; a < 3; ++a) {
    b.dims[a] = hi[a] - lo[a] + 1;
    b.origin[a] = g.origin[a] + lo[a] * g.voxel_size;
  }
  return b;
}

BitMask complement(const BitMask& m) {
  BitMask out(m.geom);
  const int nw = m.wordsPerRow;
  const Word last = m.validBits(nw - 1);
  for (std::size_t i = 0; i < m.words.size(); ++i) out.words[i] = ~m.words[i];
  for (std::size_t r = 0; r < std::size_t(m.ny()) * m.nz(); ++r) out.words[r * nw + nw - 1] &= last;
  return out;
}
void andInPlace(BitMask& a, const BitMask& b) {
  for (std::size_t i = 0; i < a.words.size(); ++i) a.words[i] &= b.words[i];
}
void orInPlace(BitMask& a, const BitMask& b) {
  for (std::size_t i = 0; i < a.words.size(); ++i) a.words[i] |= b.words[i];
}
void andNotInPlace(BitMask& a, const BitMask& b) {
  for (std::size_t i = 0; i < a.words.size(); ++i) a.words[i] &= ~b.words[i];
}

}  // namespace pbpm
