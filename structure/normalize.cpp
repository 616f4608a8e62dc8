#include "structure/normalize.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "common/error.h"
#include "common/progress.h"
#include "imaging/flux.h"
#include "structure/interrupted.h"

namespace pbpm {
namespace {
// Factor range. Above 1 a factor only lets oblique bonds reach their caps (every radius stays
// <= min(r0, R_b)); at 64 even a bond with u_a^2 = 1/64 of its direction on that axis is capped.
constexpr double kMinLambda = 1e-3, kMaxLambda = 64.0;
}  // namespace

void validate(const NormalizeParams& p) {
  char b[64];
  std::snprintf(b, sizeof b, "%g", p.tolerance);
  require(std::isfinite(p.tolerance) && p.tolerance > 0 && p.tolerance < 1, "normalize",
          std::string("tolerance is ") + b + "; expected a value in (0, 1)");
  require(p.maxIterations >= 0 && p.maxIterations <= 1000, "normalize",
          "max_iterations is " + std::to_string(p.maxIterations) + "; expected an integer in [0, 1000]");
}

NormalizeResult normalizeFlux(ParticlesView P, BondsView B, const std::vector<double>& r0, const BitMask& region,
                              const BitMask& particleMask, const NormalizeParams& p, Progress* progress) {
  validate(p);
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t m = B.count;
  if (r0.size() != m) throw std::invalid_argument("normalizeFlux: one initial radius per bond expected");
  const GridGeometry& g = region.geom;
  NormalizeResult res;
  // u_a^2 per bond: the direction weights of both the flux measure and the radius law
  std::vector<std::array<double, 3>> w(m);
  for (std::size_t b = 0; b < m; ++b) {
    const auto u = bondDirection(P, B, b);
    w[b] = {u[0] * u[0], u[1] * u[1], u[2] * u[2]};
  }
  res.regionVoxels = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, region.words.size(), 1 << 16), std::size_t(0),
      [&](const auto& r, std::size_t acc) {
        for (std::size_t q = r.begin(); q < r.end(); ++q) acc += std::popcount(region.words[q] & ~particleMask.words[q]);
        return acc;
      },
      [](std::size_t a, std::size_t b) { return a + b; });

  auto radii = [&](const std::array<double, 3>& lam, std::size_t* capped) {
    std::vector<double> r(m);
    std::size_t c = 0;
    for (std::size_t b = 0; b < m; ++b) {
      const double s = lam[0] * w[b][0] + lam[1] * w[b][1] + lam[2] * w[b][2];
      const double want = r0[b] * s;
      r[b] = std::min(want, B.radius[b]);
      c += want >= B.radius[b];
    }
    if (capped) *capped = c;
    return r;
  };
  // Counts of the previous evaluation are kept: only bonds whose radius changed are recounted
  // (those at their caps stay put from one iteration to the next).
  std::vector<std::uint32_t> counts;
  std::vector<double> counted;  // the radii `counts` belong to
  auto evaluate = [&](const std::vector<double>& rad) {
    throwIfCancelled("flux normalization");
    std::vector<std::int64_t> subPair;
    std::vector<double> subRad;
    std::vector<std::size_t> which;
    for (std::size_t b = 0; b < m; ++b)
      if (counted.empty() || rad[b] != counted[b]) {
        which.push_back(b);
        subPair.push_back(B.pair[2 * b]);
        subPair.push_back(B.pair[2 * b + 1]);
        subRad.push_back(rad[b]);
      }
    const std::vector<std::uint32_t> sub =
        bondVoxelCounts(g, P, BondsView{subPair.data(), subRad.data(), subRad.size()}, region, &particleMask);
    counts.resize(m);
    for (std::size_t q = 0; q < which.size(); ++q) counts[which[q]] = sub[q];
    counted = rad;
    ++res.evaluations;
    if (progress) progress->advance();
    return meanFluxFromCounts(P, BondsView{B.pair, rad.data(), m}, counts, res.regionVoxels);
  };

  if (progress) progress->stage("flux normalization", std::uint64_t(p.maxIterations) + 1);
  std::vector<double> rad(B.radius, B.radius + m);
  std::array<double, 3> F = evaluate(rad);
  res.fluxBefore = F;
  std::array<double, 3> lam{1, 1, 1};
  const bool global = p.mode == NormalizeParams::Mode::Global;
  auto meanOf = [](const std::array<double, 3>& f) { return (f[0] + f[1] + f[2]) / 3.0; };
  auto within = [&](double f) { return std::abs(f - 1.0) <= p.tolerance; };
  auto converged = [&](const std::array<double, 3>& f) {
    return global ? within(meanOf(f)) : within(f[0]) && within(f[1]) && within(f[2]);
  };
  // An axis whose factor is at its upper bound with F below 1 cannot rise any more (the bonds it
  // needs are at their caps): the others are still brought to 1, then the iteration stops.
  auto settled = [&](const std::array<double, 3>& f, const std::array<double, 3>& l) {
    if (global) return within(meanOf(f)) || (l[0] >= kMaxLambda && meanOf(f) < 1.0);
    for (int a = 0; a < 3; ++a)
      if (!within(f[a]) && !(l[a] >= kMaxLambda && f[a] < 1.0)) return false;
    return true;
  };
  res.capped = m;
  if (p.mode != NormalizeParams::Mode::Off && res.regionVoxels > 0) {
    // d log F / d log lambda: ~2 (cross-section) to ~3 (the segment outside the spheres grows too)
    std::array<double, 3> expo{2.5, 2.5, 2.5};
    for (int k = 0; k < p.maxIterations && !settled(F, lam); ++k) {
      std::array<double, 3> next = lam;
      if (global) {
        const double f = meanOf(F);
        if (f > 0) next.fill(std::clamp(lam[0] * std::pow(f, -1.0 / expo[0]), kMinLambda, kMaxLambda));
      } else {
        for (int a = 0; a < 3; ++a)
          if (F[a] > 0) next[a] = std::clamp(lam[a] * std::pow(F[a], -1.0 / expo[a]), kMinLambda, kMaxLambda);
      }
      if (next == lam) break;  // at the bounds
      std::vector<double> r = radii(next, nullptr);
      if (r == rad) break;  // no radius changes: every bond that could grow is at its cap
      const std::array<double, 3> Fn = evaluate(r);
      for (int a = 0; a < 3; ++a) {
        const double fa = global ? meanOf(F) : F[a], fn = global ? meanOf(Fn) : Fn[a];
        const double dl = std::log(next[a] / lam[a]);
        if (std::abs(dl) > 1e-9 && fa > 0 && fn > 0) {
          const double e = std::log(fn / fa) / dl;
          if (std::isfinite(e)) expo[a] = std::clamp(e, 0.5, 6.0);
        }
      }
      lam = next;
      F = Fn;
      rad = std::move(r);
    }
    res.converged = converged(F);
  } else if (p.mode == NormalizeParams::Mode::Off) {
    res.converged = true;
  }
  radii(lam, &res.capped);
  if (progress) progress->done();
  res.lambda = lam;
  res.fluxAfter = F;
  res.radius = std::move(rad);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace pbpm
