#include "analysis/distance.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace pbpm {
namespace {

constexpr std::uint64_t kInf = std::numeric_limits<std::uint64_t>::max() / 4;

// One 1-D pass: g[i] (squared distances so far, kInf = none) -> min_j g[j] + (i - j)^2 over the
// line, with the sites outside the line at 0 one step beyond each end (outside counts as off).
void envelope(std::vector<std::uint64_t>& g, std::vector<int>& v, std::vector<double>& z, std::vector<std::uint64_t>& out) {
  const int n = static_cast<int>(g.size());
  // Sites: -1 and n (outside, value 0), and i with g[i] < kInf.
  const auto f = [&](int i) -> double { return (i < 0 || i >= n) ? 0.0 : double(g[i]); };
  v.clear();
  z.clear();
  const auto push = [&](int q) {
    while (!v.empty()) {
      const int p = v.back();
      const double s = ((f(q) + double(q) * q) - (f(p) + double(p) * p)) / (2.0 * (q - p));
      if (s <= z.back()) {
        v.pop_back();
        z.pop_back();
        continue;
      }
      v.push_back(q);
      z.push_back(s);
      return;
    }
    v.push_back(q);
    z.push_back(-std::numeric_limits<double>::infinity());
  };
  push(-1);
  for (int i = 0; i < n; ++i)
    if (g[i] < kInf) push(i);
  push(n);
  out.resize(n);
  std::size_t k = 0;
  for (int i = 0; i < n; ++i) {
    while (k + 1 < v.size() && z[k + 1] < i) ++k;
    const int p = v[k];
    const std::int64_t d = i - p;
    out[i] = (p < 0 || p >= n ? 0 : g[p]) + std::uint64_t(d * d);
  }
}

}  // namespace

std::vector<std::uint32_t> squaredDistance(const BitMask& m) {
  const int nx = m.nx(), ny = m.ny(), nz = m.nz();
  const GridGeometry& g = m.geom;
  std::vector<std::uint32_t> d(g.count(), 0);
  // x: the 1-D distance along each row, exact by the envelope (the sites: off voxels). Rows without
  // an on voxel stay 0.
  tbb::parallel_for(tbb::blocked_range<int>(0, ny * nz), [&](const tbb::blocked_range<int>& r) {
    std::vector<std::uint64_t> line(nx), out;
    std::vector<int> v;
    std::vector<double> zz;
    for (int row = r.begin(); row != r.end(); ++row) {
      const int y = row % ny, z = row / ny;
      const std::uint64_t* w = m.row(y, z);
      bool any = false;
      for (int k = 0; k < m.wordsPerRow && !any; ++k) any = w[k] != 0;
      if (!any) continue;
      for (int x = 0; x < nx; ++x) line[x] = (w[x >> 6] >> (x & 63)) & 1u ? kInf : 0;
      envelope(line, v, zz, out);
      for (int x = 0; x < nx; ++x) d[g.index(x, y, z)] = static_cast<std::uint32_t>(std::min<std::uint64_t>(out[x], 0xffffffffu));
    }
  });
  // y and z: the envelope of the previous pass's values, 16 neighbouring lines (consecutive x) at a
  // time so that every read and write touches whole cache lines; all-zero lines are skipped.
  constexpr int kBlock = 16;
  const int xBlocks = (nx + kBlock - 1) / kBlock;
  for (int axis = 1; axis < 3; ++axis) {
    const int n = axis == 1 ? ny : nz, other = axis == 1 ? nz : ny;
    tbb::parallel_for(tbb::blocked_range<int>(0, xBlocks * other), [&](const tbb::blocked_range<int>& r) {
      std::vector<std::uint64_t> line(n), out;
      std::vector<std::uint32_t> buf(std::size_t(kBlock) * n);
      std::vector<int> v;
      std::vector<double> zz;
      for (int l = r.begin(); l != r.end(); ++l) {
        const int x0 = (l % xBlocks) * kBlock, b = l / xBlocks, cols = std::min(kBlock, nx - x0);
        const auto at = [&](int i) { return axis == 1 ? g.index(x0, i, b) : g.index(x0, b, i); };
        std::uint32_t anyBits = 0;
        for (int i = 0; i < n; ++i) {
          const std::uint32_t* src = &d[at(i)];
          for (int c = 0; c < cols; ++c) buf[std::size_t(c) * n + i] = src[c], anyBits |= src[c];
        }
        if (!anyBits) continue;
        for (int c = 0; c < cols; ++c) {
          std::uint32_t* col = &buf[std::size_t(c) * n];
          bool any = false;
          for (int i = 0; i < n && !any; ++i) any = col[i] != 0;
          if (!any) continue;
          for (int i = 0; i < n; ++i) line[i] = col[i];  // off voxels are 0 since the x pass
          envelope(line, v, zz, out);
          for (int i = 0; i < n; ++i) col[i] = static_cast<std::uint32_t>(std::min<std::uint64_t>(out[i], 0xffffffffu));
        }
        for (int i = 0; i < n; ++i) {
          std::uint32_t* dst = &d[at(i)];
          for (int c = 0; c < cols; ++c) dst[c] = buf[std::size_t(c) * n + i];
        }
      }
    });
  }
  return d;
}

namespace {
// The squared radius of the largest ball covering each voxel (0 off m).
std::vector<std::uint32_t> coveringSquaredRadius(const BitMask& m, const std::vector<std::uint32_t>& d2);
}  // namespace

std::vector<float> localThickness(const BitMask& m, const std::vector<std::uint32_t>& d2) {
  const std::vector<std::uint32_t> best = coveringSquaredRadius(m, d2);
  std::vector<float> t(best.size(), 0.0f);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, t.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) t[k] = best[k] ? float(2.0 * std::sqrt(double(best[k]))) : 0.0f;
  });
  return t;
}

PoreSizes poreSizesOf(const BitMask& pores, int bins) {
  std::vector<std::uint32_t> best;
  {
    const std::vector<std::uint32_t> d2 = squaredDistance(pores);
    best = coveringSquaredRadius(pores, d2);
  }  // the distance transform is freed before the diameters are made
  std::vector<float> t;
  t.reserve(pores.countOn());
  for (const std::uint32_t b : best)
    if (b) t.push_back(float(2.0 * std::sqrt(double(b))));
  best = {};
  return poreSizes(t, pores.geom.voxel_size, bins);
}

namespace {
std::vector<std::uint32_t> coveringSquaredRadius(const BitMask& m, const std::vector<std::uint32_t>& d2) {
  const GridGeometry& g = m.geom;
  const int nx = m.nx(), ny = m.ny(), nz = m.nz();
  // Centres: on-voxels whose ball no 26-neighbour's ball contains.
  std::vector<std::size_t> centres;
  {
    std::vector<std::vector<std::size_t>> part(static_cast<std::size_t>(nz));
    tbb::parallel_for(0, nz, [&](int z) {
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          const std::uint32_t dc = d2[g.index(x, y, z)];
          if (!dc) continue;
          const double rc = std::sqrt(double(dc));
          bool inside = false;
          for (int dz = -1; dz <= 1 && !inside; ++dz)
            for (int dy = -1; dy <= 1 && !inside; ++dy)
              for (int dx = -1; dx <= 1 && !inside; ++dx) {
                const int X = x + dx, Y = y + dy, Z = z + dz;
                if ((!dx && !dy && !dz) || X < 0 || Y < 0 || Z < 0 || X >= nx || Y >= ny || Z >= nz) continue;
                const std::uint32_t dn = d2[g.index(X, Y, Z)];
                if (dn > dc && std::sqrt(double(dn)) >= rc + std::sqrt(double(dx * dx + dy * dy + dz * dz))) inside = true;
              }
          if (!inside) part[z].push_back(g.index(x, y, z));
        }
    });
    for (auto& p : part) centres.insert(centres.end(), p.begin(), p.end());
  }
  // Paint each centre's ball with its d2 (integer max: order-independent).
  std::vector<std::uint32_t> best(g.count(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, centres.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const std::size_t idx = centres[c];
      const int x = int(idx % nx), y = int((idx / nx) % ny), z = int(idx / (std::size_t(nx) * ny));
      const std::uint32_t dc = d2[idx];
      const int R = int(std::ceil(std::sqrt(double(dc))));
      for (int dz = -R; dz <= R; ++dz) {
        const int Z = z + dz;
        if (Z < 0 || Z >= nz) continue;
        for (int dy = -R; dy <= R; ++dy) {
          const int Y = y + dy;
          if (Y < 0 || Y >= ny) continue;
          const std::int64_t ryz = std::int64_t(dy) * dy + std::int64_t(dz) * dz;
          if (ryz >= dc) continue;
          for (int dx = -R; dx <= R; ++dx) {
            const int X = x + dx;
            if (X < 0 || X >= nx || ryz + std::int64_t(dx) * dx >= dc) continue;
            std::atomic_ref<std::uint32_t> b(best[g.index(X, Y, Z)]);
            std::uint32_t cur = b.load(std::memory_order_relaxed);
            while (cur < dc && !b.compare_exchange_weak(cur, dc, std::memory_order_relaxed)) {
            }
          }
        }
      }
    }
  });
  return best;
}
}  // namespace

PoreSizes poreSizes(const std::vector<float>& thickness, double voxelSize, int bins) {
  PoreSizes p;
  std::vector<float> v;
  for (const float t : thickness)
    if (t > 0) v.push_back(t);
  p.voxels = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (const float t : v) sum += t;
  p.mean = sum / double(v.size()) * voxelSize;
  const auto q = [&](double f) { return double(v[std::min(v.size() - 1, std::size_t(f * double(v.size())))]) * voxelSize; };
  p.d10 = q(0.1), p.d50 = q(0.5), p.d90 = q(0.9);
  const double hi = double(v.back()) * voxelSize * 1.0001;
  p.binEdges.resize(std::size_t(bins) + 1);
  for (int b = 0; b <= bins; ++b) p.binEdges[b] = hi * b / bins;
  p.volumeFraction.assign(std::size_t(bins), 0.0);
  for (const float t : v) p.volumeFraction[std::min(bins - 1, int(double(t) * voxelSize / hi * bins))] += 1.0;
  for (double& f : p.volumeFraction) f /= double(v.size());
  return p;
}

}  // namespace pbpm
