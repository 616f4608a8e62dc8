#include "analysis/distance.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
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

PoreSizes poreSizesOf(const BitMask& full, int bins) {
  // On the pores' bounding box: every voxel outside it is off, as the grid's outside counts, so the
  // distances and the balls are the same (the phantom's pellet: 25-35 % fewer voxels to transform).
  const GridGeometry box = boundingGrid(full);
  const BitMask cropped = box.dims == full.geom.dims ? BitMask() : crop(full, box);
  const BitMask& pores = box.dims == full.geom.dims ? full : cropped;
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
  // Centres: on-voxels whose ball no 26-neighbour's ball contains, containment taken on the voxel
  // sets themselves (discrete balls B(c, a) = {v : |v - c|^2 < a}), which removes far more centres
  // than the continuous test r_n >= r_c + |n - c| (a 1-Lipschitz distance almost never meets that
  // off the axes). B(c, a) lies in B(c + o, b) iff b > max over |u|^2 < a of |u - o|^2; the table
  // holds that bound per a and per neighbour kind (face, edge, corner). A contained ball has the
  // larger ball of more voxels beside it, so removing it never lowers a maximum: exact.
  std::uint32_t d2top = 0;
  for (const float v : d2) d2top = std::max(d2top, static_cast<std::uint32_t>(v));
  std::array<std::vector<std::uint32_t>, 4> containing;  // [kind 1..3][a]: the smallest b that contains
  {
    const int R = int(std::ceil(std::sqrt(double(d2top))));
    for (int kind = 1; kind <= 3; ++kind) containing[kind].assign(std::size_t(d2top) + 1, 0);
    // Per |u|^2 = k < d2top: the largest |u - o|^2 (u in the octant facing away from o attains it).
    for (int kind = 1; kind <= 3; ++kind) {
      std::vector<std::int64_t> far(std::size_t(d2top) + 1, -1);
      for (int ux = 0; ux <= R; ++ux)
        for (int uy = 0; uy <= R; ++uy)
          for (int uz = 0; uz <= R; ++uz) {
            const std::int64_t k = std::int64_t(ux) * ux + std::int64_t(uy) * uy + std::int64_t(uz) * uz;
            if (k >= d2top) break;
            const std::int64_t a = ux + 1, b = kind >= 2 ? uy + 1 : uy, c = kind == 3 ? uz + 1 : uz;
            far[k] = std::max(far[k], a * a + b * b + c * c);
          }
      std::int64_t run = -1;
      for (std::uint32_t a = 1; a <= d2top; ++a) {  // balls |u|^2 < a hold |u|^2 <= a - 1
        run = std::max(run, far[a - 1]);
        containing[kind][a] = std::uint32_t(run + 1);
      }
    }
  }
  std::vector<std::size_t> centres;
  {
    std::vector<std::vector<std::size_t>> part(static_cast<std::size_t>(nz));
    tbb::parallel_for(0, nz, [&](int z) {
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          const auto dc = static_cast<std::uint32_t>(d2[g.index(x, y, z)]);
          if (!dc) continue;
          bool inside = false;
          for (int dz = -1; dz <= 1 && !inside; ++dz)
            for (int dy = -1; dy <= 1 && !inside; ++dy)
              for (int dx = -1; dx <= 1 && !inside; ++dx) {
                const int X = x + dx, Y = y + dy, Z = z + dz;
                const int kind = (dx != 0) + (dy != 0) + (dz != 0);
                if (!kind || X < 0 || Y < 0 || Z < 0 || X >= nx || Y >= ny || Z >= nz) continue;
                if (static_cast<std::uint32_t>(d2[g.index(X, Y, Z)]) >= containing[kind][dc]) inside = true;
              }
          if (!inside) part[z].push_back(g.index(x, y, z));
        }
    });
    for (auto& p : part) centres.insert(centres.end(), p.begin(), p.end());
  }
  // Paint the balls row by row. A ball cuts each grid row (y, z) it reaches in one interval
  // [x - w, x + w]; per row the intervals are resolved largest value first, each voxel written
  // once through a skip list of the voxels still unpainted. Cost ~ sum of r^2 (intervals) plus the
  // grid, where painting voxel by voxel costs ~ sum of r^3 (a devolatilized pellet's cracks and
  // shrink gap have a large medial surface of large radii). Each z slice is one task that writes
  // only its own voxels: no atomics, and the result does not depend on the thread count.
  std::vector<std::size_t> sliceStart(static_cast<std::size_t>(nz) + 1, 0);
  std::uint32_t d2max = 0;
  for (const std::size_t idx : centres) {
    ++sliceStart[idx / (std::size_t(nx) * ny) + 1];
    d2max = std::max(d2max, static_cast<std::uint32_t>(d2[idx]));
  }
  for (int z = 0; z < nz; ++z) sliceStart[z + 1] += sliceStart[z];
  // Within a slice, the largest balls first: a scan from another slice stops at the first ball
  // that does not reach it.
  tbb::parallel_for(0, nz, [&](int z) {
    std::sort(centres.begin() + std::ptrdiff_t(sliceStart[z]), centres.begin() + std::ptrdiff_t(sliceStart[z + 1]),
              [&](std::size_t a, std::size_t b) { return d2[a] > d2[b] || (d2[a] == d2[b] && a < b); });
  });
  const int Rmax = int(std::ceil(std::sqrt(double(d2max))));
  std::vector<std::uint32_t> best(g.count(), 0);
  struct Interval {
    std::uint32_t value;
    std::int32_t y, x0, x1;
  };
  struct Scratch {
    std::vector<Interval> intervals, sorted;
    std::vector<std::uint32_t> rowStart;
    std::vector<std::int32_t> next;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  tbb::parallel_for(tbb::blocked_range<int>(0, nz, 1), [&](const tbb::blocked_range<int>& zr) {
    Scratch& s = scratch.local();
    for (int z = zr.begin(); z != zr.end(); ++z) {
      s.intervals.clear();
      for (int zc = std::max(0, z - Rmax); zc <= std::min(nz - 1, z + Rmax); ++zc) {
        const std::int64_t dz2 = std::int64_t(z - zc) * (z - zc);
        for (std::size_t c = sliceStart[zc]; c != sliceStart[zc + 1]; ++c) {
          const std::size_t idx = centres[c];
          const auto dc = static_cast<std::uint32_t>(d2[idx]);
          if (dz2 >= dc) break;  // sorted by radius: no later ball of this slice reaches z
          const int x = int(idx % nx), y = int((idx / nx) % ny);
          const int R = int(std::ceil(std::sqrt(double(dc))));
          for (int dy = -R; dy <= R; ++dy) {
            const int Y = y + dy;
            const std::int64_t rest = std::int64_t(dc) - dz2 - std::int64_t(dy) * dy;  // dx^2 < rest
            if (Y < 0 || Y >= ny || rest <= 0) continue;
            std::int64_t w = std::int64_t(std::sqrt(double(rest - 1)));
            while (w * w > rest - 1) --w;
            while ((w + 1) * (w + 1) <= rest - 1) ++w;
            const int x0 = std::max(0, x - int(w)), x1 = std::min(nx - 1, x + int(w));
            s.intervals.push_back({dc, Y, x0, x1});
          }
        }
      }
      if (s.intervals.empty()) continue;
      // Group by row (counting sort keeps each slice's largest-first order), then paint.
      s.rowStart.assign(static_cast<std::size_t>(ny) + 1, 0);
      for (const Interval& iv : s.intervals) ++s.rowStart[iv.y + 1];
      for (int y = 0; y < ny; ++y) s.rowStart[y + 1] += s.rowStart[y];
      s.sorted.resize(s.intervals.size());
      {
        std::vector<std::uint32_t> fill(s.rowStart.begin(), s.rowStart.end() - 1);
        for (const Interval& iv : s.intervals) s.sorted[fill[iv.y]++] = iv;
      }
      s.next.resize(static_cast<std::size_t>(nx) + 1);
      for (int y = 0; y < ny; ++y) {
        const auto b = s.sorted.begin() + s.rowStart[y], e = s.sorted.begin() + s.rowStart[y + 1];
        if (b == e) continue;
        std::sort(b, e, [](const Interval& p, const Interval& q) { return p.value > q.value; });
        for (int x = 0; x <= nx; ++x) s.next[x] = x;  // next[x]: first unpainted voxel >= x (nx: none)
        const auto find = [&](std::int32_t x) {
          while (s.next[x] != x) x = s.next[x] = s.next[s.next[x]];
          return x;
        };
        std::uint32_t* row = &best[g.index(0, y, z)];
        for (auto it = b; it != e; ++it)
          for (std::int32_t x = find(it->x0); x <= it->x1; x = find(x + 1)) {
            row[x] = it->value;
            s.next[x] = x + 1;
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
