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

PorosityResult porosity(const BitMask& solid, const BitMask& hull, const BitMask& probeClosed, int radialBins,
                        int axialBins) {
  requireSame(solid, hull, "porosity");
  requireSame(solid, probeClosed, "porosity");
  const GridGeometry& g = solid.geom;
  const int nz = g.dims[2];
  PorosityResult r;
  // Per slice (TBB over z, summed in z order: deterministic): hull voxels and their x, y sums.
  std::vector<double> sx(nz, 0), sy(nz, 0), rmaxZ(nz, 0);
  std::vector<std::size_t> cnt(nz, 0);
  tbb::parallel_for(0, nz, [&](int z) {
    for (int y = 0; y < g.dims[1]; ++y)
      for (int x = 0; x < g.dims[0]; ++x)
        if (hull.get(x, y, z)) sx[z] += x, sy[z] += y, ++cnt[z];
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
  tbb::parallel_for(0, nz, [&](int z) {
    for (int y = 0; y < g.dims[1]; ++y)
      for (int x = 0; x < g.dims[0]; ++x)
        if (hull.get(x, y, z)) rmaxZ[z] = std::max(rmaxZ[z], std::hypot(x - cx, y - cy));
  });
  const double rmax = *std::max_element(rmaxZ.begin(), rmaxZ.end()) + 0.5;
  const int span = zhi - zlo + 1;
  // Radial bins per slice; axial bins from the slices.
  std::vector<std::size_t> rhZ(std::size_t(nz) * radialBins, 0), rpZ(std::size_t(nz) * radialBins, 0), poreZ(nz, 0),
      openZ(nz, 0);
  tbb::parallel_for(0, nz, [&](int z) {
    std::size_t* rh = &rhZ[std::size_t(z) * radialBins];
    std::size_t* rp = &rpZ[std::size_t(z) * radialBins];
    for (int y = 0; y < g.dims[1]; ++y)
      for (int x = 0; x < g.dims[0]; ++x) {
        if (!hull.get(x, y, z)) continue;
        const bool pore = !solid.get(x, y, z);
        poreZ[z] += pore;
        openZ[z] += pore && !probeClosed.get(x, y, z);
        const int rb = std::min(radialBins - 1, int(std::hypot(x - cx, y - cy) / rmax * radialBins));
        ++rh[rb];
        rp[rb] += pore;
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
