#include "structure/trimming.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/error.h"
#include "common/progress.h"
#include "imaging/voxelize.h"
#include "structure/interrupted.h"

namespace pbpm {
namespace {

constexpr int kBig = std::numeric_limits<int>::max() / 4;
const VoxelBox kAll{{-kBig, -kBig, -kBig}, {kBig, kBig, kBig}};

// Calls f(key, pore) for every voxel of bond b that counts (not a particle voxel; inside the
// volume unless outside voxels count as pore), where key = ||d||^2 |e|^2 - (d.e)^2 is the
// left-hand side of Eq. 9 in Lagrange's form (rho^2 |e|^2, an exact integer for lattice points).
// Along a row the key is a quadratic in x, so it is updated with two exact additions per voxel.
template <class F>
void forEachCountedKey(const BitMask& solid, const BitMask& particles, const LatticeBond& b, bool outsideIsPore, F&& f) {
  const GridGeometry& g = solid.geom;
  const double ex = b.c2[0] - b.c1[0], ey = b.c2[1] - b.c1[1], ez = b.c2[2] - b.c1[2];
  const double ee = ex * ex + ey * ey + ez * ez;
  const double A = ee - ex * ex;
  forEachBondRun(kAll, b, [&](int j, int k, int i0, int i1) {
    const double dy = j - b.c1[1], dz = k - b.c1[2];
    const double g1 = dy * ey + dz * ez, q1 = dy * dy + dz * dz;
    const double dx0 = i0 - b.c1[0];
    double key = (dx0 * dx0 + q1) * ee - (dx0 * ex + g1) * (dx0 * ex + g1);
    double inc = (2 * dx0 + 1) * A - 2 * ex * g1;
    const bool rowInside = j >= 0 && j < g.dims[1] && k >= 0 && k < g.dims[2];
    const std::uint64_t* sr = rowInside ? solid.row(j, k) : nullptr;
    const std::uint64_t* pr = rowInside ? particles.row(j, k) : nullptr;
    for (int i = i0; i < i1; ++i, key += inc, inc += 2 * A) {
      if (rowInside && i >= 0 && i < g.dims[0]) {
        if ((pr[i >> 6] >> (i & 63)) & 1u) continue;
        f(std::max(key, 0.0), !((sr[i >> 6] >> (i & 63)) & 1u));
      } else if (outsideIsPore) {
        f(std::max(key, 0.0), true);
      }
    }
  });
}

struct Scratch {
  static constexpr int kBuckets = 512;
  std::vector<std::uint64_t> keys;         // (key << 1) | pore, in enumeration order
  std::vector<std::uint32_t> count, pore;  // per bucket
  std::vector<std::uint64_t> minKey;       // per bucket
  std::vector<std::uint64_t> inBucket;     // keys of one bucket
};

// The exact search for the largest qualifying voxel set of a bond whose full set failed. The
// keys are histogrammed into buckets by value (cumulative counts at bucket edges are exact);
// buckets are examined from the outside in, and only a bucket that can hold a qualifying group
// (pores below it < maxFrac * voxels up to its end) is sorted and swept group by group.
// Returns in *next the smallest key above the largest qualifying group; false if none qualifies.
bool largestQualifying(Scratch& s, double keyBound, double maxFrac, std::uint64_t* next) {
  constexpr int kB = Scratch::kBuckets;
  // monotone in the key (a positive scale), so buckets are ordered like their keys
  const double scale = kB / (std::floor(keyBound) + 1.0);
  auto bucketOf = [&](std::uint64_t key) { return std::min(int(double(key) * scale), kB - 1); };
  s.count.assign(kB, 0);
  s.pore.assign(kB, 0);
  s.minKey.assign(kB, std::numeric_limits<std::uint64_t>::max());
  for (std::uint64_t v : s.keys) {
    const int q = bucketOf(v >> 1);
    ++s.count[q];
    s.pore[q] += std::uint32_t(v & 1u);
    s.minKey[q] = std::min(s.minKey[q], v >> 1);
  }
  std::uint64_t total = s.keys.size(), pores = 0;  // up to the end of bucket q
  for (int q = 0; q < kB; ++q) pores += s.pore[q];
  std::uint64_t above = std::numeric_limits<std::uint64_t>::max();  // smallest key above bucket q
  for (int q = kB - 1; q >= 0; total -= s.count[q], pores -= s.pore[q], --q) {
    if (s.count[q] == 0) continue;
    const std::uint64_t totalBelow = total - s.count[q], poresBelow = pores - s.pore[q];
    if (double(pores) < maxFrac * double(total)) {  // the bucket's last group qualifies
      *next = above;
      return true;
    }
    if (double(poresBelow) < maxFrac * double(total)) {  // a group inside the bucket may qualify
      s.inBucket.clear();
      for (std::uint64_t v : s.keys)
        if (bucketOf(v >> 1) == q) s.inBucket.push_back(v);
      std::sort(s.inBucket.begin(), s.inBucket.end());
      std::uint64_t t = totalBelow, pc = poresBelow;
      bool found = false;
      std::uint64_t bestNext = above;
      for (std::size_t e = 0; e < s.inBucket.size();) {
        const std::uint64_t key = s.inBucket[e] >> 1;
        while (e < s.inBucket.size() && (s.inBucket[e] >> 1) == key) {
          pc += s.inBucket[e] & 1u;
          ++t;
          ++e;
        }
        if (double(pc) < maxFrac * double(t)) {
          found = true;
          bestNext = e < s.inBucket.size() ? (s.inBucket[e] >> 1) : above;
        }
      }
      if (found) {
        *next = bestNext;
        return true;
      }
    }
    above = s.minKey[q];
  }
  return false;
}

}  // namespace

void validate(const TrimmingParams& p) {
  char b[64];
  std::snprintf(b, sizeof b, "%g", p.maxPoreFraction);
  require(std::isfinite(p.maxPoreFraction) && p.maxPoreFraction > 0 && p.maxPoreFraction <= 1, "trimming",
          std::string("max_pore_fraction is ") + b + "; expected a fraction in (0, 1]");
  std::snprintf(b, sizeof b, "%g", p.minDiameterVoxels);
  require(std::isfinite(p.minDiameterVoxels) && p.minDiameterVoxels >= 0, "trimming",
          std::string("min_diameter_voxels is ") + b + "; expected a finite value >= 0 (voxels)");
}

BondTally bondTally(const BitMask& solid, const BitMask& particleMask, const LatticeBond& b, bool outsideIsPore) {
  BondTally t;
  forEachCountedKey(solid, particleMask, b, outsideIsPore, [&](double, bool pore) {
    ++t.total;
    t.pore += pore;
  });
  return t;
}

TrimmingResult trimBonds(const BitMask& solid, const BitMask& particleMask, ParticlesView particles, BondsView bonds,
                         const TrimmingParams& p, Progress* progress) {
  validate(p);
  const auto t0 = std::chrono::steady_clock::now();
  const GridGeometry& g = solid.geom;
  if (particleMask.geom.dims != g.dims || particleMask.geom.voxel_size != g.voxel_size ||
      particleMask.geom.origin != g.origin)
    throw std::invalid_argument("trimBonds: the particle mask must have the grid of the solid mask");
  const LatticeStructure ls = toLattice(g, particles, bonds, "bond trimming");
  const std::size_t m = bonds.count;
  TrimmingResult res;
  res.radius.assign(m, 0.0);
  res.keep.assign(m, 0);
  std::vector<std::uint8_t> state(m, 0);  // 0 unchanged, 1 reduced, 2 deleted, 3 empty
  const double vs = g.voxel_size;
  if (progress) progress->stage("bond trimming", m);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, m, 256), [&](const auto& r) {
    throwIfCancelled("bond trimming");
    Scratch s;
    for (std::size_t bi = r.begin(); bi < r.end(); ++bi) {
      const LatticeBond b = ls.bond(bi);
      const double r0 = bonds.radius[bi];
      double rb = r0;
      // one enumeration: the keys of all counted voxels at R0
      s.keys.clear();
      std::size_t pores = 0;
      forEachCountedKey(solid, particleMask, b, p.outsideIsPore, [&](double key, bool pore) {
        s.keys.push_back((std::uint64_t(key) << 1) | std::uint64_t(pore));
        pores += pore;
      });
      if (s.keys.empty()) {
        state[bi] = 3;
      } else if (double(pores) < p.maxPoreFraction * double(s.keys.size())) {
        state[bi] = 0;
      } else {
        std::uint64_t next = 0;
        const double ee = (b.c2[0] - b.c1[0]) * (b.c2[0] - b.c1[0]) + (b.c2[1] - b.c1[1]) * (b.c2[1] - b.c1[1]) +
                          (b.c2[2] - b.c1[2]) * (b.c2[2] - b.c1[2]);
        if (largestQualifying(s, b.rbsq * ee, p.maxPoreFraction, &next)) {
          // "reduced until": just below the first removed group (keys are integers, so a quarter
          // of a key unit below it still admits exactly the kept groups despite rounding)
          rb = std::min(r0, vs * std::sqrt((double(next) - 0.25) / ee));
        } else {
          rb = 0;
        }
        state[bi] = 1;
      }
      if (2 * rb <= p.minDiameterVoxels * vs) {
        state[bi] = 2;
        rb = 0;
      }
      res.radius[bi] = rb;
      res.keep[bi] = state[bi] != 2;
    }
    if (progress) progress->advance(r.size());
  });
  if (progress) progress->done();
  for (std::size_t bi = 0; bi < m; ++bi) {
    res.reduced += state[bi] == 1;
    res.deleted += state[bi] == 2;
    res.empty += state[bi] == 3;
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace pbpm
