#include "analysis/porosity.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "imaging/morphology.h"
#include "imaging/surface.h"

#include <tbb/parallel_for.h>

namespace pbpm {

BitMask closedObject(const BitMask& solid, double diameter) {
  SurfaceOptions o;
  o.probeDiameter = diameter;
  o.keepMasks = true;
  const Surface s = detectSurface(solid, o, nullptr);
  return crop(s.closed, solid.geom);
}

namespace {
void requireSame(const BitMask& a, const BitMask& b, const char* what) {
  if (a.geom.dims != b.geom.dims) throw std::invalid_argument(std::string(what) + ": masks of different dimensions");
}
}  // namespace

namespace {
// Bits set in [x0, x1) of a row, from its per-word prefix counts (prefix[w] = bits in words < w).
inline std::size_t rangeCount(const std::uint64_t* row, const std::uint32_t* prefix, int x0, int x1) {
  const auto upto = [&](int x) -> std::size_t {
    const int w = x >> 6, b = x & 63;
    return prefix[w] + (b ? std::size_t(std::popcount(row[w] & ((std::uint64_t(1) << b) - 1))) : 0);
  };
  return x1 > x0 ? upto(x1) - upto(x0) : 0;
}
// Sum of the x of the bits set in a word whose first bit is x = base.
inline double bitPositionSum(std::uint64_t w, double base) {
  static constexpr std::uint64_t kMask[6] = {0xAAAAAAAAAAAAAAAAull, 0xCCCCCCCCCCCCCCCCull, 0xF0F0F0F0F0F0F0F0ull,
                                             0xFF00FF00FF00FF00ull, 0xFFFF0000FFFF0000ull, 0xFFFFFFFF00000000ull};
  double s = base * std::popcount(w);
  for (int k = 0; k < 6; ++k) s += double(1u << k) * std::popcount(w & kMask[k]);
  return s;
}
}  // namespace

// Row by row on the bit words (64 voxels each): counts by popcount, the centroid from per-word bit
// position sums, the radial extent from each row's first and last hull voxel, and the radial bins
// as nested x-intervals around the axis (bin < k where |x - cx| < sqrt(R_k^2 - dy^2)), counted from
// prefix popcounts: no per-voxel work.
PorosityResult porosity(const BitMask& solid, const BitMask& hull, const BitMask& probeClosed, int radialBins,
                        int axialBins) {
  requireSame(solid, hull, "porosity");
  requireSame(solid, probeClosed, "porosity");
  const GridGeometry& g = solid.geom;
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2], W = hull.wordsPerRow;
  PorosityResult r;
  // Per slice (TBB over z, summed in z order: deterministic): hull voxels and their x, y sums.
  std::vector<double> sx(nz, 0), sy(nz, 0), rmaxZ(nz, 0);
  std::vector<std::size_t> cnt(nz, 0);
  tbb::parallel_for(0, nz, [&](int z) {
    for (int y = 0; y < ny; ++y) {
      const std::uint64_t* h = hull.row(y, z);
      std::size_t n = 0;
      for (int w = 0; w < W; ++w)
        if (h[w]) n += std::popcount(h[w]), sx[z] += bitPositionSum(h[w], 64.0 * w);
      cnt[z] += n, sy[z] += double(n) * y;
    }
  });
  double SX = 0, SY = 0;
  int zlo = nz, zhi = -1;
  for (int z = 0; z < nz; ++z) {
    SX += sx[z], SY += sy[z], r.hullVoxels += cnt[z];
    if (cnt[z]) zlo = std::min(zlo, z), zhi = std::max(zhi, z);
  }
  if (!r.hullVoxels) throw std::invalid_argument("porosity: the hull is empty");
  const double cx = SX / double(r.hullVoxels), cy = SY / double(r.hullVoxels);
  r.axisX = g.origin[0] + cx * g.voxel_size, r.axisY = g.origin[1] + cy * g.voxel_size;
  tbb::parallel_for(0, nz, [&](int z) {  // the farthest hull voxel of a row is its first or its last
    for (int y = 0; y < ny; ++y) {
      const auto [first, last] = hull.rowSpan(y, z);
      if (first >= 0) rmaxZ[z] = std::max({rmaxZ[z], std::hypot(first - cx, y - cy), std::hypot(last - cx, y - cy)});
    }
  });
  const double rmax = *std::max_element(rmaxZ.begin(), rmaxZ.end()) + 0.5;
  const int span = zhi - zlo + 1;
  // Radial bins per slice; axial bins from the slices.
  std::vector<std::size_t> rhZ(std::size_t(nz) * radialBins, 0), rpZ(std::size_t(nz) * radialBins, 0), poreZ(nz, 0),
      openZ(nz, 0);
  tbb::parallel_for(0, nz, [&](int z) {
    std::size_t* rh = &rhZ[std::size_t(z) * radialBins];
    std::size_t* rp = &rpZ[std::size_t(z) * radialBins];
    std::vector<std::uint64_t> pore(W);
    std::vector<std::uint32_t> ph(W + 1), pp(W + 1);
    for (int y = 0; y < ny; ++y) {
      const std::uint64_t *h = hull.row(y, z), *s = solid.row(y, z), *c = probeClosed.row(y, z);
      ph[0] = pp[0] = 0;
      for (int w = 0; w < W; ++w) {
        pore[w] = h[w] & ~s[w];
        poreZ[z] += std::popcount(pore[w]);
        openZ[z] += std::popcount(pore[w] & ~c[w]);
        ph[w + 1] = ph[w] + std::popcount(h[w]);
        pp[w + 1] = pp[w] + std::popcount(pore[w]);
      }
      if (!ph[W]) continue;
      // Voxels with bin < k: |x - cx| < a_k, a_k = sqrt(R_k^2 - dy^2), R_k = k rmax / bins.
      const double dy2 = (y - cy) * (y - cy);
      std::size_t belowH = 0, belowP = 0;
      for (int k = 1; k <= radialBins; ++k) {
        std::size_t inH = ph[W], inP = pp[W];  // k = bins: every voxel (the last bin takes the rest)
        if (k < radialBins) {
          const double R = k * rmax / radialBins, a2 = R * R - dy2;
          inH = inP = 0;
          if (a2 > 0) {
            const double a = std::sqrt(a2);
            // Integers x with |x - cx| < a, clipped to the row.
            const int x0 = std::max(0, int(std::floor(cx - a)) + 1), x1 = std::min(nx, int(std::ceil(cx + a)));
            if (x1 > x0) inH = rangeCount(h, ph.data(), x0, x1), inP = rangeCount(pore.data(), pp.data(), x0, x1);
          }
        }
        rh[k - 1] += inH - belowH, rp[k - 1] += inP - belowP;
        belowH = inH, belowP = inP;
      }
    }
  });
  std::vector<std::size_t> rh(radialBins, 0), rp(radialBins, 0), ah(axialBins, 0), ap(axialBins, 0);
  for (int z = 0; z < nz; ++z) {
    r.poreVoxels += poreZ[z], r.openPoreVoxels += openZ[z];
    for (int b = 0; b < radialBins; ++b) rh[b] += rhZ[std::size_t(z) * radialBins + b], rp[b] += rpZ[std::size_t(z) * radialBins + b];
    if (!cnt[z]) continue;
    const int ab = std::min(axialBins - 1, int(double(z - zlo) / span * axialBins));
    ah[ab] += cnt[z], ap[ab] += poreZ[z];
  }
  r.porosity = double(r.poreVoxels) / double(r.hullVoxels);
  r.openPorosity = double(r.openPoreVoxels) / double(r.hullVoxels);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int b = 0; b < radialBins; ++b) {
    r.radial.centre.push_back((b + 0.5) * rmax / radialBins * g.voxel_size);
    r.radial.porosity.push_back(rh[b] ? double(rp[b]) / double(rh[b]) : nan);
    r.radial.hullVoxels.push_back(rh[b]);
  }
  for (int b = 0; b < axialBins; ++b) {
    r.axial.centre.push_back(g.origin[2] + (zlo + (b + 0.5) * span / axialBins - 0.5) * g.voxel_size);
    r.axial.porosity.push_back(ah[b] ? double(ap[b]) / double(ah[b]) : nan);
    r.axial.hullVoxels.push_back(ah[b]);
  }
  return r;
}

double dice(const BitMask& a, const BitMask& b, const BitMask& within) {
  requireSame(a, b, "dice");
  requireSame(a, within, "dice");
  std::size_t na = 0, nb = 0, both = 0;
  for (std::size_t w = 0; w < a.words.size(); ++w) {
    const std::uint64_t A = a.words[w] & within.words[w], B = b.words[w] & within.words[w];
    na += std::popcount(A), nb += std::popcount(B), both += std::popcount(A & B);
  }
  return na + nb ? 2.0 * double(both) / double(na + nb) : 1.0;
}

}  // namespace pbpm
