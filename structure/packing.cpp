#include "structure/packing.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "common/error.h"
#include "common/progress.h"
#include "structure/cell_grid.h"
#include "structure/interrupted.h"
#include "structure/random.h"

namespace pbpm {
namespace {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// Verlet list of pairs: every pair (i < j) closer than `cutoff` at build time, ordered by i and
// then by CellGrid candidate order (deterministic). Pairs are stored by their first particle (CSR
// `firstStart` over `second`); each particle also lists the pairs where it is `second`
// (`secondPair`, with the partner in `secondPartner`), in pair order. Pass B then sums a
// particle's pairs without atomics in the pair order: its `second` pairs (all with a smaller first
// index, so earlier in the list) and then its own range: the same sums, bit for bit, as one list of
// both roles in pair order, in 20 B per pair instead of 40. Valid while no particle has moved more
// than half the skin since the build.
struct PairList {
  static constexpr std::size_t kBlock = 512;  // fixed work unit: nothing depends on the thread count
  std::vector<std::uint32_t> firstStart, second;
  std::vector<std::uint32_t> secondStart, secondPair, secondPartner;
  std::vector<double> anchor;
  std::size_t size() const { return second.size(); }
  void build(const std::vector<double>& x, std::size_t n, double cutoff) {
    const CellGrid grid(x.data(), n, cutoff);
    const double c2 = cutoff * cutoff;
    const std::size_t nb = (n + kBlock - 1) / kBlock;
    std::vector<std::vector<std::uint32_t>> blk(nb);
    std::vector<std::vector<std::uint32_t>> cnt(nb);
    tbb::parallel_for(std::size_t(0), nb, [&](std::size_t b) {
      auto& out = blk[b];
      auto& c = cnt[b];
      for (std::size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
        const double* xi = x.data() + 3 * i;
        const std::size_t before = out.size();
        grid.forEachCandidate(xi, [&](std::uint32_t j) {
          if (j <= i) return;
          const double* xj = x.data() + 3 * std::size_t(j);
          const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], dz = xi[2] - xj[2];
          if (dx * dx + dy * dy + dz * dz < c2) out.push_back(j);
        });
        c.push_back(std::uint32_t(out.size() - before));
      }
    });
    firstStart.assign(n + 1, 0);
    second.clear();
    for (std::size_t b = 0; b < nb; ++b) {
      second.insert(second.end(), blk[b].begin(), blk[b].end());
      for (std::size_t k = 0; k < cnt[b].size(); ++k) firstStart[b * kBlock + k + 1] = cnt[b][k];
    }
    for (std::size_t i = 0; i < n; ++i) firstStart[i + 1] += firstStart[i];
    secondStart.assign(n + 1, 0);
    for (std::uint32_t j : second) ++secondStart[j + 1];
    for (std::size_t i = 0; i < n; ++i) secondStart[i + 1] += secondStart[i];
    secondPair.resize(second.size());
    secondPartner.resize(second.size());
    std::vector<std::uint32_t> fill(secondStart.begin(), secondStart.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t p = firstStart[i]; p < firstStart[i + 1]; ++p) {
        const std::uint32_t k = fill[second[p]]++;
        secondPair[k] = p;
        secondPartner[k] = std::uint32_t(i);
      }
    anchor = x;
  }
  // Marks the particles that may touch the wall before the next build (distance < limit) and
  // gives each a copy of the hull grid around it (wallSlot: its patch, kFar for the others).
  static constexpr std::uint32_t kFar = ~std::uint32_t(0);
  std::vector<std::uint32_t> wallSlot;
  std::vector<HullPatch> patch;
  void markWall(const Hull& hull, const std::vector<double>& x, std::size_t n, double limit) {
    wallSlot.assign(n, kFar);
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
      const double* xi = x.data() + 3 * i;
      // the bound first: most particles are far from the wall (the same marks, fewer lookups)
      if (hull.lowerBound(xi) < limit && hull.distance(xi) < limit) wallSlot[i] = 0;
    });
    std::uint32_t m = 0;
    for (std::uint32_t& w : wallSlot)
      if (w != kFar) w = m++;
    patch.resize(m);
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
      if (wallSlot[i] != kFar) hull.makePatch(x.data() + 3 * i, patch[wallSlot[i]]);
    });
  }
};

// Reorders the particles along the cells of a grid (z, then y, then x; ties by index): neighbours
// then sit close in memory. The key is a function of the positions only (deterministic): the
// grid's counting sort is that order.
void spatialSort(std::vector<double>& x, double cell) {
  const std::size_t n = x.size() / 3;
  const CellGrid grid(x.data(), n, cell);
  const std::vector<std::uint32_t>& order = grid.order();
  std::vector<double> y(x.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i)
      for (int c = 0; c < 3; ++c) y[3 * i + c] = x[3 * std::size_t(order[i]) + c];
  });
  x.swap(y);
}

// Partial results of one block of pairs (pass A) or particles (pass B), reduced serially in block
// order afterwards (deterministic).
struct PairBlock {
  double minDist2, overlapSum, overlapMax;
  std::size_t contacts;
};
struct ParticleBlock {
  double minWall, wallOverlapMax, disp2;
};

void placeRandomly(const Hull& hull, double r, std::size_t n, std::uint64_t seed, std::vector<double>& x) {
  const auto lo = hull.lower(), hi = hull.upper();
  const std::uint64_t key = rng::streamKey(seed, 1);
  constexpr std::uint64_t kAttempts = 100000;
  std::vector<char> failed(n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& rg) {
    for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
      bool ok = false;
      for (std::uint64_t a = 0; a < kAttempts && !ok; ++a) {
        const std::uint64_t base = (std::uint64_t(i) * kAttempts + a) * 3;
        double p[3];
        for (int c = 0; c < 3; ++c) p[c] = lo[c] + (hi[c] - lo[c]) * rng::unit(rng::draw(key, base + c));
        if (hull.distance(p) >= r) {
          for (int c = 0; c < 3; ++c) x[3 * i + c] = p[c];
          ok = true;
        }
      }
      failed[i] = !ok;
    }
  });
  if (std::find(failed.begin(), failed.end(), 1) != failed.end())
    throw InputError("packing: could not place a particle of radius " + num(r) + " m inside the hull (" +
                     hull.describe() + ") in " + std::to_string(kAttempts) +
                     " random trials; expected a hull much larger than one particle");
}

}  // namespace

void validate(const PackingParams& p) {
  const std::string w = "packing";
  auto pos = [&](double v, const char* name, const char* unit) {
    require(std::isfinite(v) && v > 0, w, std::string(name) + " is " + num(v) + "; expected a finite value > 0" + unit);
  };
  pos(p.radius, "radius", " (m)");
  require(std::isfinite(p.porosity) && p.porosity >= 0 && p.porosity < 1, w,
          "porosity is " + num(p.porosity) + "; expected a value in [0, 1)");
  require(std::isfinite(p.nominalDensityRatio) && p.nominalDensityRatio >= 1 && p.nominalDensityRatio <= 3, w,
          "nominal_density_ratio is " + num(p.nominalDensityRatio) + "; expected a value in [1, 3]");
  require(std::isfinite(p.contractionRate) && p.contractionRate > 0 && p.contractionRate <= 0.1, w,
          "contraction_rate is " + num(p.contractionRate) + "; expected a value in (0, 0.1]");
  require(std::isfinite(p.relaxation) && p.relaxation > 0 && p.relaxation <= 1, w,
          "relaxation is " + num(p.relaxation) + "; expected a value in (0, 1]");
  require(std::isfinite(p.targetMeanOverlap) && p.targetMeanOverlap >= 0, w,
          "target_mean_overlap is " + num(p.targetMeanOverlap) + "; expected a finite value >= 0 (fraction of r)");
  require(std::isfinite(p.targetMaxOverlap) && p.targetMaxOverlap >= 0, w,
          "target_max_overlap is " + num(p.targetMaxOverlap) + "; expected a finite value >= 0 (fraction of r)");
  require(p.maxIterations >= 0, w, "max_iterations is " + std::to_string(p.maxIterations) + "; expected >= 0");
  require(std::isfinite(p.skin) && p.skin > 0 && p.skin <= 2, w,
          "skin is " + num(p.skin) + "; expected a value in (0, 2] (diameters)");
}

OverlapStats overlapStats(const std::vector<double>& x, double r, const Hull& hull) {
  OverlapStats s;
  const std::size_t n = x.size() / 3;
  if (n == 0) return s;
  const double d = 2 * r;
  const CellGrid grid(x.data(), n, d);
  struct Local {
    double wallDist = 0, overlapSum = 0, overlapMax = 0;
    std::size_t contacts = 0;
  };
  std::vector<Local> loc(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 512), [&](const auto& rg) {
    for (std::size_t i = rg.begin(); i < rg.end(); ++i) {
      Local l;
      const double* xi = x.data() + 3 * i;
      grid.forEachCandidate(xi, [&](std::uint32_t j) {
        if (j <= i) return;
        const double* xj = x.data() + 3 * std::size_t(j);
        const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], dz = xi[2] - xj[2];
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < d * d) {
          const double o = d - std::sqrt(r2);
          l.overlapSum += o;
          l.overlapMax = std::max(l.overlapMax, o);
          ++l.contacts;
        }
      });
      l.wallDist = hull.distance(xi);
      loc[i] = l;
    }
  });
  double sum = 0, wsum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    s.contacts += loc[i].contacts;
    sum += loc[i].overlapSum;
    s.maxOverlap = std::max(s.maxOverlap, loc[i].overlapMax);
    if (loc[i].wallDist < r) {
      ++s.wallContacts;
      wsum += r - loc[i].wallDist;
      s.maxWallOverlap = std::max(s.maxWallOverlap, r - loc[i].wallDist);
    }
  }
  s.meanOverlap = s.contacts ? sum / double(s.contacts) / r : 0.0;
  s.meanOverlapAllPairs = sum / double(n) / r;
  s.maxOverlap /= r;
  s.meanWallOverlap = s.wallContacts ? wsum / double(s.wallContacts) / r : 0.0;
  s.maxWallOverlap /= r;
  return s;
}

PackingResult packSpheres(const Hull& hull, const PackingParams& p, std::uint64_t seed, Progress* progress) {
  validate(p);
  const auto t0 = std::chrono::steady_clock::now();
  const double r = p.radius, d = 2 * r;
  if (!(hull.maxDistance() > r))
    throw InputError("packing: the particle radius " + num(r * 1e6) + " um is larger than the hull's largest " +
                     "inscribed sphere (radius " + num(hull.maxDistance() * 1e6) + " um, " + hull.describe() +
                     "); expected a smaller radius or a larger volume");
  const double vp = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double V = hull.volume();
  const double nReal = std::round((1.0 - p.porosity) * V / vp);
  if (!(nReal >= 1))
    throw InputError("packing: porosity " + num(p.porosity) + " leaves no particle of radius " + num(r) +
                     " m in a hull of " + num(V * 1e9) + " mm^3; expected a smaller porosity or radius");
  if (nReal >= 4e9) throw InputError("packing: " + num(nReal) + " particles; expected fewer than 2^32");
  const std::size_t n = std::size_t(nReal);

  PackingResult res;
  res.count = n;
  res.hullVolume = V;
  res.porosity = 1.0 - double(n) * vp / V;
  std::vector<double> x(3 * n), xn(3 * n);
  placeRandomly(hull, r, n, seed, x);

  auto eta = [&](double dia) { return double(n) * std::numbers::pi / 6.0 * dia * dia * dia / V; };
  const double dOut0 = d * std::cbrt(p.nominalDensityRatio);
  double dOut = dOut0, dIn = 0;
  const double skin = p.skin * d;
  const double eps = p.relaxation;
  PairList pl;
  // Per pair: the displacement of `first` is coef * (x_first - x_second), `second` gets minus it;
  // NaN marks coincident centres (separated along x by a fixed displacement).
  std::vector<double> coef;
  constexpr std::size_t kPB = 2048, kQB = 512;
  std::vector<PairBlock> pb;
  std::vector<ParticleBlock> qb((n + kQB - 1) / kQB);
  bool rebuild = true;
  constexpr int kStall = 500;
  double stallRef = -1;
  int stallIt = 0;
  // expected iterations: the contraction at j = 1 (0.5 * rate * d_out0 per step) plus a little
  const double expected = std::min(double(p.maxIterations), (dOut0 - d) / (0.5 * p.contractionRate * dOut0) + kStall);
  if (progress) progress->stage("packing (force-biased)", std::uint64_t(expected) + 1);
  int it = 0;
  for (;; ++it) {
    throwIfCancelled("packing");
    if (rebuild) {
      spatialSort(x, d);
      pl.build(x, n, dOut + skin);
      pl.markWall(hull, x, n, 0.5 * dOut + 2 * skin);
      coef.resize(pl.size());
      pb.resize((pl.size() + kPB - 1) / kPB);
      rebuild = false;
    }
    const double o2 = dOut * dOut;
    // pass A: pair "forces" (displacements) for the nominal diameter, overlap statistics at d
    const double coincident = -0.5 * eps * dOut;  // the displacement of `first` along x
    tbb::parallel_for(std::size_t(0), pb.size(), [&](std::size_t b) {
      PairBlock s{std::numeric_limits<double>::infinity(), 0, 0, 0};
      const std::size_t q0 = b * kPB, q1 = std::min(pl.size(), (b + 1) * kPB);
      // the first particle of pair q0: the last whose range starts at or before it
      std::size_t i = std::size_t(std::upper_bound(pl.firstStart.begin(), pl.firstStart.end(), q0) -
                                  pl.firstStart.begin()) - 1;
      for (std::size_t q = q0; q < q1; ++q) {
        while (q >= pl.firstStart[i + 1]) ++i;
        const double* xi = x.data() + 3 * i;
        const double* xj = x.data() + 3 * std::size_t(pl.second[q]);
        const double u[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
        const double r2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        s.minDist2 = std::min(s.minDist2, r2);
        if (r2 >= o2) {
          coef[q] = 0;
          continue;
        }
        const double dist = std::sqrt(r2);
        // each particle of the pair takes half of the overlap with the nominal diameter
        coef[q] = dist > 1e-12 * d ? 0.5 * eps * (dOut - dist) / dist : std::numeric_limits<double>::quiet_NaN();
        if (dist < d) {
          s.overlapSum += d - dist;
          s.overlapMax = std::max(s.overlapMax, d - dist);
          ++s.contacts;
        }
      }
      pb[b] = s;
    });
    // pass B: sum each particle's pair displacements in pair order (its `second` pairs, then its
    // own), add the wall, move
    tbb::parallel_for(std::size_t(0), qb.size(), [&](std::size_t b) {
      ParticleBlock s{std::numeric_limits<double>::infinity(), 0, 0};
      for (std::size_t i = b * kQB; i < std::min(n, (b + 1) * kQB); ++i) {
        const double* xi = x.data() + 3 * i;
        double mx = 0, my = 0, mz = 0;
        for (std::uint32_t k = pl.secondStart[i]; k < pl.secondStart[i + 1]; ++k) {
          const double c = coef[pl.secondPair[k]];
          const double* xf = x.data() + 3 * std::size_t(pl.secondPartner[k]);
          if (c == c) {
            mx -= c * (xf[0] - xi[0]), my -= c * (xf[1] - xi[1]), mz -= c * (xf[2] - xi[2]);
          } else {
            mx -= coincident;
          }
        }
        for (std::uint32_t q = pl.firstStart[i]; q < pl.firstStart[i + 1]; ++q) {
          const double c = coef[q];
          const double* xj = x.data() + 3 * std::size_t(pl.second[q]);
          if (c == c) {
            mx += c * (xi[0] - xj[0]), my += c * (xi[1] - xj[1]), mz += c * (xi[2] - xj[2]);
          } else {
            mx += coincident;
          }
        }
        // particles farther from the wall than d_out/2 + 2 skin at the list build cannot reach it
        // before the next build: their wall term is zero and their distance is not needed
        if (pl.wallSlot[i] != PairList::kFar) {
          double g[3];
          const double w = hull.distance(pl.patch[pl.wallSlot[i]], xi, g);
          s.minWall = std::min(s.minWall, w);
          s.wallOverlapMax = std::max(s.wallOverlapMax, r - w);
          if (w < 0.5 * dOut) {
            const double gl = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
            if (gl > 0) {
              // the wall does not move: the particle takes the whole overlap
              const double c = eps * (0.5 * dOut - w) / gl;
              mx += c * g[0], my += c * g[1], mz += c * g[2];
            }
          }
        }
        double* xo = xn.data() + 3 * i;
        xo[0] = xi[0] + mx, xo[1] = xi[1] + my, xo[2] = xi[2] + mz;
        const double* an = pl.anchor.data() + 3 * i;
        const double ex = xo[0] - an[0], ey = xo[1] - an[1], ez = xo[2] - an[2];
        s.disp2 = std::max(s.disp2, ex * ex + ey * ey + ez * ez);
      }
      qb[b] = s;
    });
    double minPair2 = std::numeric_limits<double>::infinity(), minWall = std::numeric_limits<double>::infinity();
    double sum = 0, mx = 0, wmx = 0, disp2 = 0;
    std::size_t contacts = 0;
    for (const PairBlock& s : pb) {
      minPair2 = std::min(minPair2, s.minDist2);
      sum += s.overlapSum;
      mx = std::max(mx, s.overlapMax);
      contacts += s.contacts;
    }
    for (const ParticleBlock& s : qb) {
      minWall = std::min(minWall, s.minWall);
      wmx = std::max(wmx, s.wallOverlapMax);
      disp2 = std::max(disp2, s.disp2);
    }
    // pairs beyond the list cutoff are farther than dOut + skin/... : they cannot set d_in below it
    dIn = std::min({std::sqrt(minPair2), dOut + skin, 2 * minWall});
    const double meanOv = contacts ? sum / double(contacts) / r : 0.0;
    const double maxOv = std::max(mx, wmx) / r;
    if (dIn >= d || (dOut <= d && meanOv <= p.targetMeanOverlap && maxOv <= p.targetMaxOverlap)) {
      res.converged = true;
      break;
    }
    if (it >= p.maxIterations) break;
    // At d_out = d the packing is jammed: the overlaps left are set by the density the contraction
    // reached and shrink only slowly. Stop once the mean overlap gains less than 1 % in kStall
    // iterations.
    if (dOut <= d) {
      if (stallRef < 0 || it - stallIt >= kStall) {
        if (stallRef >= 0 && meanOv > 0.99 * stallRef) {
          res.stalled = true;
          break;
        }
        stallRef = meanOv;
        stallIt = it;
      }
    }
    x.swap(xn);
    if (4 * disp2 > skin * skin) rebuild = true;
    if (dOut > d) {
      const double dEta = eta(dOut) - eta(dIn);
      const double j = dEta > 0 ? std::max(0.0, std::ceil(-std::log10(dEta))) : 0.0;
      dOut = std::max(d, dOut - std::pow(0.5, j) * p.contractionRate * dOut0);
    }
    if (progress && it < int(expected)) progress->advance();
  }
  if (progress) progress->done();
  res.iterations = it;
  res.finalOuterDiameter = dOut;
  res.finalInnerDiameter = dIn;
  res.position = std::move(x);
  const OverlapStats s = overlapStats(res.position, r, hull);
  res.contacts = s.contacts;
  res.meanOverlap = s.meanOverlap;
  res.meanOverlapAllPairs = s.meanOverlapAllPairs;
  res.maxOverlap = s.maxOverlap;
  res.wallContacts = s.wallContacts;
  res.meanWallOverlap = s.meanWallOverlap;
  res.maxWallOverlap = s.maxWallOverlap;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace pbpm
