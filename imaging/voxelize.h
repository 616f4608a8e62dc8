#pragma once
// Voxel representation of a bonded-particle structure: the paper's Sect. 2.2.1, Eqs. 6-11.
//
// Eq. 6:  voxel v belongs to particle p iff ||x_v - x_part|| <= r_part, where x_part is the centre
//         of the voxel closest to the particle centre (the particle is "snapped" to the lattice).
// Eqs. 7-11: v belongs to the bond between particles 1 and 2 iff
//         (7) (x_v - x1)·(x2 - x1) >= 0     (8) (x_v - x2)·(x2 - x1) <= 0
//         (9) ||(x_v - x1) x (x2 - x1)|| / ||x2 - x1|| <= r_bond
//         (10) ||x_v - x1|| > r1            (11) ||x_v - x2|| > r2
//
// Decisions where the paper leaves room:
// - x1, x2 in Eqs. 7-11 are the SNAPPED centres x_part[1], x_part[2] (the paper uses the same symbol
//   as in Eq. 6). Then Eqs. 10/11 remove exactly the voxels that Eq. 6 gives the two end particles,
//   so a bond never re-claims a voxel of its own particles, and the voxel picture of a structure
//   depends only on lattice points.
// - Snapping tie rule: per axis t = (p - origin)/voxel_size; an exact half-voxel offset rounds UP
//   (towards +infinity), i.e. n = floor(t) + (t - floor(t) >= 0.5). The snapped voxel may lie
//   outside the grid; its centre is still used, only voxels outside the grid are skipped.
// - A bond whose snapped centres coincide (x2 = x1; Eq. 9 divides by zero) covers no voxel.
//
// All predicates are evaluated in voxel units relative to the lattice: voxel centres and snapped
// centres are lattice points, so every difference is an integer held exactly in a double, and the
// left-hand sides (dot products, squared norms, squared cross products) are exact integers while
// they stay below 2^53 (bond lengths and grid sizes below ~10^4 voxels). Only (r/voxel_size)^2
// carries rounding. The fast row iteration, the brute-force tests, bond trimming and pore carving
// all use the same inline predicates, so they agree exactly (with exact integer terms neither the
// evaluation order nor FMA contraction can change a comparison).
//
// The fast iteration works per (j,k) row: it computes the candidate i-range analytically (sphere:
// the exact integer half-width, corrected by testing; bond: the line/cylinder intersection clipped
// to the slab of Eqs. 7-8), widens it by one voxel and tests every candidate with the predicate,
// so the result is exactly the predicate's set. Voxels are reported as row runs [i0, i1).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "imaging/bitmask.h"
#include "imaging/structure_view.h"
#include "imaging/volume.h"

namespace pbpm {

class Progress;

// ---- lattice form --------------------------------------------------------------------------------

struct LatticeSphere {
  std::array<double, 3> c{0, 0, 0};  // snapped centre x_part, lattice index (integer-valued)
  double r2 = 0.0;                    // (r_part / voxel_size)^2
};

struct LatticeBond {
  std::array<double, 3> c1{0, 0, 0}, c2{0, 0, 0};  // snapped centres x_part[1], x_part[2]
  double r1sq = 0.0, r2sq = 0.0;                   // (r_part / voxel_size)^2 of the end particles
  double rbsq = 0.0;                               // (r_bond / voxel_size)^2
};

// Half-open box of voxel indices [lo, hi): the part of a grid an iteration may visit.
struct VoxelBox {
  std::array<int, 3> lo{0, 0, 0}, hi{0, 0, 0};
};
inline VoxelBox gridBox(const GridGeometry& g) { return {{0, 0, 0}, g.dims}; }

// Lattice index of the voxel whose centre is closest to coordinate p along one axis (tie rule above).
inline double snapIndex(double p, double origin, double voxelSize) {
  const double t = (p - origin) / voxelSize;
  const double f = std::floor(t);
  return (t - f >= 0.5) ? f + 1.0 : f;  // t - f is exact for |t| < 2^52
}

inline LatticeSphere latticeSphere(const GridGeometry& g, const double c[3], double r) {
  LatticeSphere s;
  for (int a = 0; a < 3; ++a) s.c[a] = snapIndex(c[a], g.origin[a], g.voxel_size);
  const double rv = r / g.voxel_size;
  s.r2 = rv * rv;
  return s;
}

inline LatticeBond latticeBond(const LatticeSphere& p1, const LatticeSphere& p2, double rbVoxels) {
  return {p1.c, p2.c, p1.r2, p2.r2, rbVoxels * rbVoxels};
}

// ---- exact predicates (voxel index i,j,k of the same lattice) ------------------------------------

// Squared lattice distance in the one summation order every caller uses (row code relies on it).
inline double latticeNorm2(double dx, double dy, double dz) { return dx * dx + (dy * dy + dz * dz); }

// Eq. 6.
inline bool inParticle(const LatticeSphere& s, double i, double j, double k) {
  return latticeNorm2(i - s.c[0], j - s.c[1], k - s.c[2]) <= s.r2;
}

// Eqs. 7-11. Eq. 9 is used squared and times ||e||^2 in Lagrange's form ||d x e||^2 =
// ||d||^2 ||e||^2 - (d·e)^2 (exact for lattice integers): it reuses d·e and ||d||^2 of Eqs. 7 and 10,
// and the row loop of forEachBondRun evaluates the same expressions.
inline bool inBond(const LatticeBond& b, double i, double j, double k) {
  const double ex = b.c2[0] - b.c1[0], ey = b.c2[1] - b.c1[1], ez = b.c2[2] - b.c1[2];
  const double ee = ex * ex + ey * ey + ez * ez;
  if (ee == 0.0) return false;  // coincident snapped centres: no cylinder
  const double dx = i - b.c1[0], dy = j - b.c1[1], dz = k - b.c1[2];
  const double de = dx * ex + (dy * ey + dz * ez);               // (x_v - x1)·e
  const double n1 = latticeNorm2(dx, dy, dz);                    // ||x_v - x1||^2
  const double n2 = latticeNorm2(i - b.c2[0], j - b.c2[1], k - b.c2[2]);
  return de >= 0.0                        // Eq. 7
         && de <= ee                      // Eq. 8: (x_v - x2)·e = d·e - e·e <= 0
         && n1 * ee - de * de <= b.rbsq * ee  // Eq. 9
         && n1 > b.r1sq                   // Eq. 10
         && n2 > b.r2sq;                  // Eq. 11
}

// ---- row iteration -------------------------------------------------------------------------------

namespace voxdetail {

// Largest integer h in [0, cap] with h*h + rest <= r2 (the Eq. 6 predicate in row form), or -1.
// The sqrt is only a guess; the result is corrected by evaluating the predicate itself.
inline double maxHalfWidth(double rest, double r2, double cap) {
  if (!(rest <= r2) || cap < 0) return -1.0;
  double h = std::min(std::floor(std::sqrt(r2 - rest)), cap);
  while (h >= 0 && !(h * h + rest <= r2)) h -= 1.0;
  while (h < cap && (h + 1) * (h + 1) + rest <= r2) h += 1.0;
  return h;
}

// Distance from lattice coordinate c to the farthest index of [lo, hi): caps loops over a clip box.
inline double capTo(double c, int lo, int hi) { return std::max(std::abs(lo - c), std::abs(hi - 1 - c)); }

inline int clampIndex(double v, int lo, int hi) {  // v clamped into [lo, hi] as int
  return int(std::clamp(v, double(lo), double(hi)));
}

}  // namespace voxdetail

// Calls f(j, k, i0, i1) for every row run [i0, i1) of voxels of the particle inside `clip`.
// Exactly one run per row (a sphere meets a row in an interval).
template <class F>
void forEachParticleRun(const VoxelBox& clip, const LatticeSphere& s, F&& f) {
  using namespace voxdetail;
  const double cx = s.c[0], cy = s.c[1], cz = s.c[2];
  if (clip.lo[0] >= clip.hi[0] || clip.lo[1] >= clip.hi[1] || clip.lo[2] >= clip.hi[2]) return;
  const double K = maxHalfWidth(0.0, s.r2, capTo(cz, clip.lo[2], clip.hi[2]));
  if (K < 0) return;
  const int k0 = clampIndex(cz - K, clip.lo[2], clip.hi[2]), k1 = clampIndex(cz + K + 1, clip.lo[2], clip.hi[2]);
  const double capY = capTo(cy, clip.lo[1], clip.hi[1]), capX = capTo(cx, clip.lo[0], clip.hi[0]);
  for (int k = k0; k < k1; ++k) {
    const double dz = k - cz;
    const double J = maxHalfWidth(dz * dz, s.r2, capY);
    if (J < 0) continue;
    const int j0 = clampIndex(cy - J, clip.lo[1], clip.hi[1]), j1 = clampIndex(cy + J + 1, clip.lo[1], clip.hi[1]);
    for (int j = j0; j < j1; ++j) {
      const double dy = j - cy;
      const double H = maxHalfWidth(dy * dy + dz * dz, s.r2, capX);
      if (H < 0) continue;
      const int i0 = clampIndex(cx - H, clip.lo[0], clip.hi[0]), i1 = clampIndex(cx + H + 1, clip.lo[0], clip.hi[0]);
      if (i0 < i1) f(j, k, i0, i1);
    }
  }
}

// Conservative bounding box (lattice coordinates, inclusive) of the voxels Eqs. 7-11 can accept.
// Only the part of the cylinder outside both end spheres can hold bond voxels: a point at axial
// distance s from x1 and radial distance <= r_b is inside sphere 1 when s <= sqrt(r1^2 - r_b^2), so
// the axial range shrinks to [s1, L - s2]. Returns false when that range (plus slack) is empty.
// sLo/sHi: the range as bounds on d·e (d = x_v - x1, e = x2 - x1), for the row code.
inline bool bondExtent(const LatticeBond& b, double lo[3], double hi[3], double* sLo = nullptr,
                       double* sHi = nullptr) {
  const double e[3] = {b.c2[0] - b.c1[0], b.c2[1] - b.c1[1], b.c2[2] - b.c1[2]};
  const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
  if (ee == 0.0) return false;
  const double L = std::sqrt(ee);
  const double s1 = b.rbsq < b.r1sq ? std::sqrt(b.r1sq - b.rbsq) : 0.0;
  const double s2 = b.rbsq < b.r2sq ? std::sqrt(b.r2sq - b.rbsq) : 0.0;
  // slack: relative 1e-9 absorbs all rounding of these bounds; widening rows costs more than it saves
  const double slack = 1e-9 * ee + 1e-9;
  const double a = std::max(0.0, s1 * L) - slack, z = std::min(ee, ee - s2 * L) + slack;
  if (a > z) return false;
  if (sLo) *sLo = a;
  if (sHi) *sHi = z;
  const double rb = std::sqrt(b.rbsq);
  for (int ax = 0; ax < 3; ++ax) {
    const double p = b.c1[ax] + e[ax] * (a / ee), q = b.c1[ax] + e[ax] * (z / ee);
    const double ext = rb * std::sqrt(std::max(0.0, 1.0 - e[ax] * e[ax] / ee)) + 1e-6;
    lo[ax] = std::ceil(std::min(p, q) - ext);
    hi[ax] = std::floor(std::max(p, q) + ext);
  }
  return true;
}

namespace voxdetail {

// Per bond, the terms every row shares.
struct BondFrame {
  double ex, ee, rbee;
};
// One row (j, k) of a bond: its candidate window [i0, i1) and the row's terms of Eqs. 7-11.
struct BondRow {
  int j, k, i0, i1;
  double g1, q1, q2;  // d·e without the x term; |d|^2 - dx^2 for the two centres
};

// Calls g(frame, row) for every row of `clip` whose candidate window may hold voxels of the bond.
// Per row the window comes from the slab (Eqs. 7-8 narrowed to the part outside the spheres, see
// bondExtent) and the line/cylinder intersection (Eq. 9), widened by one voxel on each side
// (rounding moves these bounds by < 1e-3 voxel), so that exact tests inside it find every voxel.
template <class G>
void forEachBondRow(const VoxelBox& clip, const LatticeBond& b, G&& g) {
  double lo[3], hi[3], sLo, sHi;
  if (!bondExtent(b, lo, hi, &sLo, &sHi)) return;
  const double ex = b.c2[0] - b.c1[0], ey = b.c2[1] - b.c1[1], ez = b.c2[2] - b.c1[2];
  const double ee = ex * ex + ey * ey + ez * ez, rbee = b.rbsq * ee;
  const BondFrame frame{ex, ee, rbee};
  const double A = ey * ey + ez * ez;  // coefficient of tau^2 in ||d(tau) x e||^2 along a row
  const double invEx = ex != 0.0 ? 1.0 / ex : 0.0, invA = A > 0.0 ? 1.0 / A : 0.0;
  const int k0 = clampIndex(lo[2], clip.lo[2], clip.hi[2]), k1 = clampIndex(hi[2] + 1, clip.lo[2], clip.hi[2]);
  const int j0 = clampIndex(lo[1], clip.lo[1], clip.hi[1]), j1 = clampIndex(hi[1] + 1, clip.lo[1], clip.hi[1]);
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = k0; k < k1; ++k) {
    const double dz = k - b.c1[2], dz2 = k - b.c2[2];
    for (int j = j0; j < j1; ++j) {
      const double dy = j - b.c1[1], dy2 = j - b.c2[1];
      const double g1 = dy * ey + dz * ez;
      // Row: d(tau) = (tau, dy, dz), tau = i - c1x. Slab: sLo <= tau*ex + g1 <= sHi.
      double tl = -inf, th = inf;
      if (ex != 0.0) {
        const double a1 = (sLo - g1) * invEx, a2 = (sHi - g1) * invEx;
        tl = std::min(a1, a2);
        th = std::max(a1, a2);
      } else if (g1 < sLo || g1 > sHi) {
        continue;
      }
      // Cylinder: ||d||^2 ee - (d·e)^2 = A tau^2 + 2 B tau + C + rb^2 ee <= rb^2 ee.
      const double q1 = dy * dy + dz * dz;
      const double B = -ex * g1;
      const double C = q1 * ee - g1 * g1 - rbee;
      const double tol = 1e-10 * (B * B + A * (q1 * ee + g1 * g1 + rbee)) + 1e-300;
      if (A > 0.0) {
        const double disc = B * B - A * C;
        if (disc < -tol) continue;
        const double sq = std::sqrt(std::max(disc, 0.0));
        tl = std::max(tl, (-B - sq) * invA);
        th = std::min(th, (-B + sq) * invA);
      } else if (C > 1e-10 * (q1 * ee + rbee) + 1e-300) {
        continue;  // bond along x: the row is entirely outside the cylinder
      }
      if (!(tl <= th + 1.0)) continue;
      const int i0 = clampIndex(std::floor(b.c1[0] + tl) - 1, clip.lo[0], clip.hi[0]);
      const int i1 = clampIndex(std::ceil(b.c1[0] + th) + 2, clip.lo[0], clip.hi[0]);
      g(frame, BondRow{j, k, i0, i1, g1, q1, dy2 * dy2 + dz2 * dz2});
    }
  }
}

}  // namespace voxdetail

// Calls f(j, k, i0, i1) for every maximal row run [i0, i1) of voxels of the bond inside `clip`.
// A row may hold up to three runs (the cylinder's interval minus the two sphere intervals).
// Reference form: every candidate voxel of the row window (voxdetail::forEachBondRow) is tested
// with the expressions of inBond; O(voxels) per bond. The library uses forEachBondRun below;
// tests compare the two.
template <class F>
void forEachBondRunScan(const VoxelBox& clip, const LatticeBond& b, F&& f) {
  voxdetail::forEachBondRow(clip, b, [&](const voxdetail::BondFrame& fr, const voxdetail::BondRow& r) {
    int run = -1;
    for (int i = r.i0; i < r.i1; ++i) {
      const double dx = i - b.c1[0], dx2 = i - b.c2[0];
      const double de = dx * fr.ex + r.g1, n1 = dx * dx + r.q1, n2 = dx2 * dx2 + r.q2;
      const bool in =
          (de >= 0.0) & (de <= fr.ee) & (n1 * fr.ee - de * de <= fr.rbee) & (n1 > b.r1sq) & (n2 > b.r2sq);
      if (in) {
        if (run < 0) run = i;
      } else if (run >= 0) {
        f(r.j, r.k, run, i);
        run = -1;
      }
    }
    if (run >= 0) f(r.j, r.k, run, r.i1);
  });
}

// Row runs of a bond's voxels in O(1) predicate tests per row (the one the library uses): the
// same candidate window as forEachBondRunScan, but only the run ends are searched. Along a row,
// Eqs. 7 and 8 are linear and Eq. 9 is a convex quadratic in x, so together they accept one
// interval, found by testing inwards from the window's ends; Eqs. 10 and 11 remove the two sphere
// intervals, whose ends are exact integer half-widths (voxdetail::maxHalfWidth). All terms are the
// same exact expressions as inBond's, so the runs equal forEachBondRunScan's run for run
// (tests/imaging/test_bond_runs.cpp checks this, and against inBond, on random bonds). Valid at
// negative lattice indices too.
template <class F>
void forEachBondRun(const VoxelBox& clip, const LatticeBond& b, F&& f) {
  using namespace voxdetail;
  const double bigCap = 1e15;
  forEachBondRow(clip, b, [&](const BondFrame& fr, const BondRow& r) {
    const int j = r.j, k = r.k, i0 = r.i0, i1 = r.i1;
    const double ex = fr.ex, ee = fr.ee, rbee = fr.rbee, g1 = r.g1, q1 = r.q1, q2 = r.q2;
    // Eqs. 7-9 accept an interval of the window: search its ends
    auto cyl = [&](int i) {
      const double dx = i - b.c1[0];
      const double de = dx * ex + g1, n1 = dx * dx + q1;
      return (de >= 0.0) & (de <= ee) & (n1 * ee - de * de <= rbee);
    };
    int a = i0;
    while (a < i1 && !cyl(a)) ++a;
    if (a >= i1) return;
    int z = i1 - 1;
    while (z > a && !cyl(z)) --z;
    // Eqs. 10-11: remove the sphere intervals [c - h, c + h] (|dx| <= h  <=>  n <= r^2)
    const double h1 = maxHalfWidth(q1, b.r1sq, bigCap), h2 = maxHalfWidth(q2, b.r2sq, bigCap);
    double s[2][2];
    int ns = 0;
    if (h1 >= 0) s[ns][0] = b.c1[0] - h1, s[ns][1] = b.c1[0] + h1, ++ns;
    if (h2 >= 0) s[ns][0] = b.c2[0] - h2, s[ns][1] = b.c2[0] + h2, ++ns;
    if (ns == 2) {
      if (s[1][0] < s[0][0]) std::swap(s[0], s[1]);
      if (s[1][0] <= s[0][1] + 1) {  // overlapping or touching: one excluded interval
        s[0][1] = std::max(s[0][1], s[1][1]);
        ns = 1;
      }
    }
    double from = a;
    for (int q = 0; q < ns && from <= z; ++q) {
      if (s[q][1] < from) continue;
      if (s[q][0] > from) f(j, k, int(from), int(std::min(s[q][0] - 1, double(z))) + 1);
      from = std::max(from, s[q][1] + 1);
    }
    if (from <= z) f(j, k, int(from), z + 1);
  });
}

// Per-voxel forms in metric input (centres and radii in metres). f(i, j, k) for each voxel of the
// particle / bond inside the grid.
template <class F>
void forEachParticleVoxel(const GridGeometry& g, const double c[3], double r, F&& f) {
  forEachParticleRun(gridBox(g), latticeSphere(g, c, r), [&](int j, int k, int i0, int i1) {
    for (int i = i0; i < i1; ++i) f(i, j, k);
  });
}

template <class F>
void forEachBondVoxel(const GridGeometry& g, const double c1[3], double r1, const double c2[3],
                      double r2, double rb, F&& f) {
  const LatticeBond b = latticeBond(latticeSphere(g, c1, r1), latticeSphere(g, c2, r2), rb / g.voxel_size);
  forEachBondRun(gridBox(g), b, [&](int j, int k, int i0, int i1) {
    for (int i = i0; i < i1; ++i) f(i, j, k);
  });
}

// ---- bit-row helpers (BitMask rows, runs [i0, i1)) ---------------------------------------------

namespace voxdetail {
inline std::uint64_t runBits(int w, int i0, int i1) {  // bits of word w inside [i0, i1)
  const int a = std::max(i0 - 64 * w, 0), z = std::min(i1 - 64 * w, 64);
  if (a >= z) return 0;
  const std::uint64_t hiMask = z == 64 ? ~std::uint64_t(0) : ((std::uint64_t(1) << z) - 1);
  return hiMask & (~std::uint64_t(0) << a);
}
}  // namespace voxdetail

inline void setRun(std::uint64_t* row, int i0, int i1) {
  for (int w = i0 >> 6; w <= (i1 - 1) >> 6; ++w) row[w] |= voxdetail::runBits(w, i0, i1);
}
// Number of set bits of (a & ~b) in [i0, i1); b may be null.
inline std::size_t countRun(const std::uint64_t* a, const std::uint64_t* b, int i0, int i1) {
  std::size_t n = 0;
  for (int w = i0 >> 6; w <= (i1 - 1) >> 6; ++w)
    n += std::popcount(a[w] & (b ? ~b[w] : ~std::uint64_t(0)) & voxdetail::runBits(w, i0, i1));
  return n;
}

// ---- whole structures ----------------------------------------------------------------------------

// Throws InputError "<where>: particles.position[7] is nan; expected ..." for null arrays, non-finite
// positions, NaN/infinite or negative radii, bond indices out of range, self-bonds and non-finite or
// negative bond radii.
void validateStructure(ParticlesView particles, BondsView bonds, const std::string& where);
// Throws InputError unless voxel_size is finite and > 0 and dims are >= 0.
void validateGrid(const GridGeometry& g, const std::string& where);

// The structure on the lattice of g (validates it first; throws InputError also for particles more
// than 2^50 voxels from the grid, where snapping would no longer be exact).
struct LatticeStructure {
  std::vector<LatticeSphere> spheres;
  BondsView bonds;
  double voxelSize = 0.0;
  LatticeBond bond(std::size_t b) const {
    return latticeBond(spheres[std::size_t(bonds.pair[2 * b])], spheres[std::size_t(bonds.pair[2 * b + 1])],
                       bonds.radius[b] / voxelSize);
  }
};
LatticeStructure toLattice(const GridGeometry& g, ParticlesView particles, BondsView bonds,
                           const std::string& where);

// Particles and bonds binned into blocks of rows (by x bz rows, every x), so that a task that owns a
// block writes only that block's rows: tasks fill shared masks without locks or per-thread copies.
// Block boundaries lie at rows j with (j + phaseY) % by == 0 (same for k), so callers can align
// blocks with VDB leaves. Objects are listed in ascending index order within a block.
struct RowBlocks {
  int by = 16, bz = 16, phaseY = 0, phaseZ = 0, nby = 0, nbz = 0;
  std::vector<std::uint32_t> particleStart, particles;  // CSR per block
  std::vector<std::uint32_t> bondStart, bonds;
  std::size_t count() const { return std::size_t(nby) * nbz; }
  VoxelBox box(const GridGeometry& g, std::size_t block) const;
};
RowBlocks binRowBlocks(const GridGeometry& g, const LatticeStructure& s, int by, int bz,
                       int phaseY = 0, int phaseZ = 0);

struct Voxelization {
  BitMask particle;  // Eq. 6 voxels of any particle
  BitMask bond;      // Eqs. 7-11 voxels of any bond that are not particle voxels
  std::size_t particleVoxels = 0, bondVoxels = 0;
};

// Voxelizes the whole structure on g (TBB, one task per block of 16 x 16 rows).
Voxelization voxelize(const GridGeometry& g, ParticlesView particles, BondsView bonds,
                      Progress* progress = nullptr);

// A grid that covers every particle voxel with at least marginVoxels empty voxels on each side
// (plus one for rounding). Its origin lies on the lattice anchored at 0 (origin = n * voxelSize, n
// integer), so grids of the same voxel size align voxel for voxel. Bonds are covered when r_bond <=
// the radii of their particles (the cylinder then lies inside the two spheres' bounding box).
GridGeometry gridFor(ParticlesView particles, double voxelSize, int marginVoxels);

}  // namespace pbpm
