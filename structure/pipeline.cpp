#include "structure/pipeline.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "common/cpu_time.h"
#include "common/error.h"
#include "common/memory.h"
#include "common/progress.h"
#include "imaging/flux.h"
#include "imaging/morphology.h"
#include "structure/interrupted.h"

namespace pbpm {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Number of voxels set in a & b (& c when given); bits past nx are zero in every mask.
std::size_t countAnd(const BitMask& a, const BitMask& b, const BitMask* c = nullptr) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, a.words.size(), 1 << 16), std::size_t(0),
      [&](const auto& r, std::size_t acc) {
        for (std::size_t w = r.begin(); w < r.end(); ++w)
          acc += std::popcount(a.words[w] & b.words[w] & (c ? c->words[w] : ~std::uint64_t(0)));
        return acc;
      },
      [](std::size_t x, std::size_t y) { return x + y; });
}

double porosityIn(std::size_t occupied, std::size_t hullVoxels) {
  return hullVoxels ? 1.0 - double(occupied) / double(hullVoxels) : 0.0;
}

}  // namespace

void validate(const BuildParams& p) {
  validate(p.hull);
  validate(p.packing);
  validate(p.carving);
  validate(p.bonding);
  validate(p.trimming);
  validate(p.normalize);
  require(std::isfinite(p.surface.probeDiameter) && p.surface.probeDiameter > 0, "surface",
          "probe_diameter is not a finite length > 0; expected e.g. 100um");
}

Structure buildStructure(const BitMask& solid, const BuildParams& p, BuildReport* report, BuildVoxels* voxels,
                         Progress* progress) {
  validate(p);
  const GridGeometry& g = solid.geom;
  validateGrid(g, "structure generator: CT mask");
  if (g.count() == 0 || solid.countOn() == 0)
    throw InputError("structure generator: the CT solid mask is empty; expected solid voxels");
  BuildReport rep;
  double cpu = pbpm::cpuSeconds();
  auto step = [&](const char* name, Clock::time_point t) {
    const double c = pbpm::cpuSeconds();
    rep.steps.push_back({name, since(t), c - cpu});
    cpu = c;
  };

  // 1. hull and packing
  auto t = Clock::now();
  const Hull hull = Hull::make(solid, p.hull, progress);
  const BitMask hullMask = hull.mask(g, progress);
  rep.hull = hull.describe();
  rep.hullVolume = hull.volume();
  rep.hullVoxels = hullMask.countOn();
  if (rep.hullVoxels == 0)
    throw InputError("structure generator: the hull (" + rep.hull + ") contains no voxel of the CT volume; " +
                     "expected a hull that overlaps the scan");
  rep.ctPorosity = porosityIn(countAnd(solid, hullMask), rep.hullVoxels);
  step("hull", t);
  // The particles the packing will make, and what they cost (~2 kB each with their bonds and the
  // packing's neighbour lists; measured: 126 k particles / 1.26 M bonds build in ~1 GB), before
  // any is made: a radius far below the voxel size asks for more than the machine has.
  {
    const double r0 = p.packing.radius, kPi = 3.14159265358979323846;
    char b[200];
    if (r0 < g.voxel_size) {
      std::snprintf(b, sizeof b, "packing.radius %g um is below the voxel size %g um", r0 * 1e6, g.voxel_size * 1e6);
      throw InputError(std::string("structure generator: ") + b +
                       "; expected particles of at least one voxel (Eqs. 6-11 voxelize them; the paper: 130 um at 12 um)");
    }
    const double n = rep.hullVolume * (1 - p.packing.porosity) / (4.0 / 3.0 * kPi * r0 * r0 * r0);
    std::snprintf(b, sizeof b, "packing.radius %g um in a hull of %g mm^3 gives ~%.3g particles, which", r0 * 1e6,
                  rep.hullVolume * 1e9, n);
    requireFitsInMemory(2048.0 * n, std::string("structure generator: ") + b);
  }
  t = Clock::now();
  PackingResult pack = packSpheres(hull, p.packing, p.seed, progress);
  step("packing", t);

  // 2. pore carving
  t = Clock::now();
  const double r = p.packing.radius;
  std::vector<double> radius(pack.count, r);
  ParticlesView packed{pack.position.data(), radius.data(), pack.count};
  {
    const Voxelization v = voxelize(g, packed, BondsView{}, progress);
    rep.packingVoxelPorosity = porosityIn(countAnd(v.particle, hullMask), rep.hullVoxels);
  }
  const CarvingResult carve = carvePores(solid, packed, p.carving, progress);
  Structure s;
  s.voxelSize = g.voxel_size;
  for (std::size_t i = 0; i < pack.count; ++i)
    if (carve.keep[i]) s.position.insert(s.position.end(), pack.position.begin() + 3 * i, pack.position.begin() + 3 * i + 3);
  s.radius.assign(s.position.size() / 3, r);
  rep.carvedParticles = carve.deleted;
  rep.particles = s.particleCount();
  if (s.particleCount() == 0)
    throw InputError("structure generator: pore carving deleted all " + std::to_string(pack.count) +
                     " particles (more than " + std::to_string(p.carving.maxPoreFraction * 100) +
                     " % of their voxels in pores); expected solid inside the hull");
  pack.position.clear();
  pack.position.shrink_to_fit();
  rep.packing = pack;
  BitMask particleMask = voxelize(g, s.particles(), BondsView{}, progress).particle;
  step("carving", t);

  // 3. bonding
  t = Clock::now();
  BondList bl = findBonds(s.particles(), p.bonding);
  rep.bondsFound = bl.length0.size();
  rep.bondRatioFound = double(rep.bondsFound) / double(s.particleCount());
  rep.bondMaxGap = bl.maxGap;
  step("bonding", t);

  // 4. trimming
  t = Clock::now();
  const BondsView initial{bl.pair.data(), bl.radius.data(), bl.radius.size()};
  const TrimmingResult trim = trimBonds(solid, particleMask, s.particles(), initial, p.trimming, progress);
  std::vector<double> r0;
  for (std::size_t b = 0; b < bl.radius.size(); ++b) {
    if (!trim.keep[b]) continue;
    s.pair.push_back(bl.pair[2 * b]);
    s.pair.push_back(bl.pair[2 * b + 1]);
    s.bondLength0.push_back(bl.length0[b]);
    s.bondRadius.push_back(trim.radius[b]);
    r0.push_back(bl.radius[b]);
  }
  bl = BondList();
  rep.bondsReduced = trim.reduced;
  rep.bondsDeleted = trim.deleted;
  rep.bondsEmpty = trim.empty;
  step("trimming", t);

  // 5. flux normalization over the solid voxels inside the hull
  t = Clock::now();
  {
    BitMask region = solid;
    andInPlace(region, hullMask);
    NormalizeResult nr = normalizeFlux(s.particles(), s.bonds(), r0, region, particleMask, p.normalize, progress);
    s.bondRadius = std::move(nr.radius);
    nr.radius.clear();
    rep.normalize = nr;
  }
  rep.bonds = s.bondCount();
  rep.bondRatio = double(rep.bonds) / double(s.particleCount());
  if (rep.bonds > 0) {
    double sum = 0, sumAx[3] = {0, 0, 0};
    std::size_t nAx[3] = {0, 0, 0};
    rep.bondRadiusMin = s.bondRadius[0];
    for (std::size_t b = 0; b < rep.bonds; ++b) {
      const double rb = s.bondRadius[b];
      sum += rb;
      rep.bondRadiusMin = std::min(rep.bondRadiusMin, rb);
      rep.bondRadiusMax = std::max(rep.bondRadiusMax, rb);
      const auto u = bondDirection(s.particles(), s.bonds(), b);
      const int a = int(std::max_element(u.begin(), u.end(), [](double x, double y) { return std::abs(x) < std::abs(y); }) - u.begin());
      sumAx[a] += rb;
      ++nAx[a];
    }
    rep.bondRadiusMean = sum / double(rep.bonds);
    for (int a = 0; a < 3; ++a) rep.bondRadiusMeanByAxis[a] = nAx[a] ? sumAx[a] / double(nAx[a]) : 0.0;
  }
  step("normalization", t);

  // 6. external areas on the voxelized structure (particle | bond voxels)
  t = Clock::now();
  throwIfCancelled("surface detection");
  {
    Voxelization v = voxelize(g, s.particles(), s.bonds(), progress);
    rep.structureParticlePorosity = porosityIn(countAnd(v.particle, hullMask), rep.hullVoxels);
    BitMask occupied = v.particle;
    orInPlace(occupied, v.bond);
    rep.structurePorosity = porosityIn(countAnd(occupied, hullMask), rep.hullVoxels);
    if (voxels) {
      voxels->particle = std::move(v.particle);
      voxels->bond = std::move(v.bond);
    }
    v = Voxelization();
    const Surface surf = detectSurface(occupied, p.surface, progress);
    occupied = BitMask();
    throwIfCancelled("surface detection");
    s.externalArea = externalAreas(surf, s.particles());
    rep.boundaryVoxels = surf.boundaryVoxels;
    for (double a : s.externalArea) {
      rep.externalArea += a;
      rep.surfaceParticles += a > 0;
    }
  }
  step("surface", t);
  if (report) *report = std::move(rep);
  return s;
}

}  // namespace pbpm
