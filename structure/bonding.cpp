#include "structure/bonding.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/error.h"
#include "imaging/voxelize.h"
#include "structure/cell_grid.h"

namespace pbpm {

void validate(const BondingParams& p) {
  char b[64];
  std::snprintf(b, sizeof b, "%g", p.maxGap);
  require(std::isfinite(p.maxGap) && p.maxGap >= 0, "bonding",
          std::string("max_gap is ") + b + "; expected a finite length >= 0 (m)");
  std::snprintf(b, sizeof b, "%g", p.initialRadiusFactor);
  require(std::isfinite(p.initialRadiusFactor) && p.initialRadiusFactor > 0 && p.initialRadiusFactor <= 1, "bonding",
          std::string("initial_radius_factor is ") + b + "; expected a value in (0, 1] (fraction of the particle radius)");
  std::snprintf(b, sizeof b, "%g", p.targetRatio);
  require(std::isfinite(p.targetRatio) && p.targetRatio >= 0 && p.targetRatio <= 100, "bonding",
          std::string("target_ratio is ") + b + "; expected bonds per particle in [0, 100] (0: use max_gap)");
}

namespace {

// The surface gaps of all pairs closer than `cap` (each pair once).
std::vector<double> pairGaps(ParticlesView P, double rmax, double cap) {
  const std::size_t n = P.count;
  const CellGrid grid(P.position, n, std::max(2 * rmax + cap, 1e-12));
  std::vector<double> gaps;
  for (std::size_t i = 0; i < n; ++i) {
    const double* xi = P.position + 3 * i;
    grid.forEachCandidate(xi, [&](std::uint32_t j) {
      if (j <= i) return;
      const double* xj = P.position + 3 * std::size_t(j);
      const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], dz = xi[2] - xj[2];
      const double gap = std::sqrt(dx * dx + dy * dy + dz * dz) - P.radius[i] - P.radius[j];
      if (gap < cap) gaps.push_back(gap);
    });
  }
  return gaps;
}

}  // namespace

BondList findBonds(ParticlesView P, const BondingParams& given) {
  validate(given);
  validateStructure(P, BondsView{}, "bonding");
  BondList out;
  const std::size_t n = P.count;
  if (n < 2) return out;
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) rmax = std::max(rmax, P.radius[i]);
  BondingParams p = given;
  if (p.targetRatio > 0) {
    std::vector<double> gaps = pairGaps(P, rmax, 2 * rmax);
    const auto want = static_cast<std::size_t>(std::llround(p.targetRatio * double(n)));
    if (want == 0 || want > gaps.size()) {
      char b[200];
      std::snprintf(b, sizeof b, "target_ratio %g asks for %zu bonds; the pairs closer than 2 r_max give %zu", p.targetRatio,
                    want, gaps.size());
      throw InputError(std::string("bonding: ") + b + "; expected a smaller ratio");
    }
    std::nth_element(gaps.begin(), gaps.begin() + (want - 1), gaps.end());
    // Strictly below the next gap: exactly `want` bonds unless gaps tie.
    const double g = gaps[want - 1];
    p.maxGap = std::nextafter(g, std::numeric_limits<double>::infinity());
  }
  out.maxGap = p.maxGap;
  const double cell = std::max(2 * rmax + p.maxGap, 1e-12);
  const CellGrid grid(P.position, n, cell);
  constexpr std::size_t kBlock = 1024;
  const std::size_t nb = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<std::int64_t>> blockPairs(nb);
  tbb::parallel_for(std::size_t(0), nb, [&](std::size_t b) {
    std::vector<std::int64_t>& out2 = blockPairs[b];
    std::vector<std::uint32_t> mine;
    for (std::size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
      const double* xi = P.position + 3 * i;
      mine.clear();
      grid.forEachCandidate(xi, [&](std::uint32_t j) {
        if (j <= i) return;
        const double* xj = P.position + 3 * std::size_t(j);
        const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], dz = xi[2] - xj[2];
        const double gap = std::sqrt(dx * dx + dy * dy + dz * dz) - P.radius[i] - P.radius[j];
        if (gap < p.maxGap) mine.push_back(j);
      });
      std::sort(mine.begin(), mine.end());
      for (std::uint32_t j : mine) {
        out2.push_back(std::int64_t(i));
        out2.push_back(std::int64_t(j));
      }
    }
  });
  std::size_t m = 0;
  for (const auto& v : blockPairs) m += v.size() / 2;
  out.pair.reserve(2 * m);
  for (const auto& v : blockPairs) out.pair.insert(out.pair.end(), v.begin(), v.end());
  out.length0.resize(m);
  out.radius.resize(m);
  tbb::parallel_for(std::size_t(0), m, [&](std::size_t k) {
    const std::size_t i = std::size_t(out.pair[2 * k]), j = std::size_t(out.pair[2 * k + 1]);
    const double* xi = P.position + 3 * i;
    const double* xj = P.position + 3 * j;
    const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], dz = xi[2] - xj[2];
    out.length0[k] = std::sqrt(dx * dx + dy * dy + dz * dz);
    out.radius[k] = p.initialRadiusFactor * std::min(P.radius[i], P.radius[j]);
  });
  return out;
}

}  // namespace pbpm
