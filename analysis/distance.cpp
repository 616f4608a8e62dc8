#include "analysis/distance.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "imaging/distance_transform.h"
#include "imaging/morphology.h"

namespace pbpm {

std::vector<float> squaredDistance(const BitMask& m) {
  std::vector<float> d;
  squaredDistanceTransform(complement(m), d, true);  // to the nearest off voxel, outside the grid off too
  return d;
}

namespace {
// The squared radius of the largest ball covering each voxel (0 off m).
std::vector<std::uint32_t> coveringSquaredRadius(const BitMask& m, const std::vector<float>& d2);
}  // namespace

std::vector<float> localThickness(const BitMask& m, const std::vector<float>& d2) {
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
    const std::vector<float> d2 = squaredDistance(pores);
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
std::vector<std::uint32_t> coveringSquaredRadius(const BitMask& m, const std::vector<float>& d2) {
  const GridGeometry& g = m.geom;
  const int nx = m.nx(), ny = m.ny(), nz = m.nz();
  // Centres: on-voxels whose ball no 26-neighbour's ball contains.
  std::vector<std::size_t> centres;
  {
    std::vector<std::vector<std::size_t>> part(static_cast<std::size_t>(nz));
    tbb::parallel_for(0, nz, [&](int z) {
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          const auto dc = static_cast<std::uint32_t>(d2[g.index(x, y, z)]);
          if (!dc) continue;
          const double rc = std::sqrt(double(dc));
          bool inside = false;
          for (int dz = -1; dz <= 1 && !inside; ++dz)
            for (int dy = -1; dy <= 1 && !inside; ++dy)
              for (int dx = -1; dx <= 1 && !inside; ++dx) {
                const int X = x + dx, Y = y + dy, Z = z + dz;
                if ((!dx && !dy && !dz) || X < 0 || Y < 0 || Z < 0 || X >= nx || Y >= ny || Z >= nz) continue;
                const auto dn = static_cast<std::uint32_t>(d2[g.index(X, Y, Z)]);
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
      const auto dc = static_cast<std::uint32_t>(d2[idx]);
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
