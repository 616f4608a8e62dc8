#include "structure/hull.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "common/error.h"
#include "common/progress.h"
#include "imaging/distance_transform.h"
#include "imaging/morphology.h"
#include "imaging/voxelize.h"

namespace pbpm {
namespace {

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// The grid's node values, clamped to the grid (trilinear()'s last cell reads its last node twice).
struct GridNodes {
  const GridGeometry& g;
  const float* sd;
  double operator()(int i, int j, int k) const {
    i = std::min(i, g.dims[0] - 1);
    j = std::min(j, g.dims[1] - 1);
    k = std::min(k, g.dims[2] - 1);
    return double(sd[g.index(i, j, k)]);
  }
};

// Where x falls on a node grid: its cell (x clamped into the grid box first), the weights in it,
// and the way out of the box if x lies beyond it.
struct GridCell {
  int i0[3];
  double w[3];
  double outside2 = 0;
  double dOut[3] = {0, 0, 0};
};
GridCell locate(const GridGeometry& g, const double x[3]) {
  GridCell q;
  for (int a = 0; a < 3; ++a) {
    const double hi = double(g.dims[a] - 1);
    double u = (x[a] - g.origin[a]) / g.voxel_size;
    if (u < 0 || u > hi) {
      const double c = std::clamp(u, 0.0, hi);
      q.dOut[a] = (u - c) * g.voxel_size;
      q.outside2 += q.dOut[a] * q.dOut[a];
      u = c;
    }
    q.i0[a] = std::min(int(std::floor(u)), std::max(g.dims[a] - 2, 0));
    q.w[a] = u - q.i0[a];
  }
  return q;
}

// Trilinear interpolation in cell q; at(i, j, k) gives the node values (the grid's, or a
// HullPatch's copy of them: the same values, so the same bits).
template <class At>
double trilinear(const GridGeometry& g, const GridCell& q, At&& at, double grad[3]) {
  const int* i0 = q.i0;
  double c[2][2][2];
  for (int dk = 0; dk < 2; ++dk)
    for (int dj = 0; dj < 2; ++dj)
      for (int di = 0; di < 2; ++di) c[dk][dj][di] = at(i0[0] + di, i0[1] + dj, i0[2] + dk);
  const double wx = q.w[0], wy = q.w[1], wz = q.w[2];
  double c00 = c[0][0][0] * (1 - wx) + c[0][0][1] * wx, c01 = c[0][1][0] * (1 - wx) + c[0][1][1] * wx;
  double c10 = c[1][0][0] * (1 - wx) + c[1][0][1] * wx, c11 = c[1][1][0] * (1 - wx) + c[1][1][1] * wx;
  const double c0 = c00 * (1 - wy) + c01 * wy, c1 = c10 * (1 - wy) + c11 * wy;
  double val = c0 * (1 - wz) + c1 * wz;
  if (grad) {
    const double h = g.voxel_size;
    const double dx0 = (c[0][0][1] - c[0][0][0]) * (1 - wy) + (c[0][1][1] - c[0][1][0]) * wy;
    const double dx1 = (c[1][0][1] - c[1][0][0]) * (1 - wy) + (c[1][1][1] - c[1][1][0]) * wy;
    grad[0] = (dx0 * (1 - wz) + dx1 * wz) / h;
    grad[1] = ((c01 - c00) * (1 - wz) + (c11 - c10) * wz) / h;
    grad[2] = (c1 - c0) / h;
  }
  if (q.outside2 > 0) {
    // beyond the (padded, all-outside) grid: continue the distance by the way out of the box
    const double o = std::sqrt(q.outside2);
    val = std::min(val, 0.0) - o;
    if (grad)
      for (int a = 0; a < 3; ++a) grad[a] = -q.dOut[a] / o;
  }
  return val;
}

// Majority reduction of a fine mask to cells of f^3 voxels: solid when strictly more than half
// of the voxels that exist are (ties go to pore, which balances the outward bias of the
// closing). Coarse cell centres are the centres of their blocks.
BitMask downsample(const BitMask& fine, int f) {
  GridGeometry g;
  g.voxel_size = fine.geom.voxel_size * f;
  for (int a = 0; a < 3; ++a) {
    g.dims[a] = (fine.geom.dims[a] + f - 1) / f;
    g.origin[a] = fine.geom.origin[a] + 0.5 * (f - 1) * fine.geom.voxel_size;
  }
  BitMask out(g);
  tbb::parallel_for(tbb::blocked_range<int>(0, g.dims[1] * g.dims[2], 64), [&](const auto& r) {
    std::vector<int> count(g.dims[0]);
    for (int row = r.begin(); row < r.end(); ++row) {
      const int J = row % g.dims[1], K = row / g.dims[1];
      std::fill(count.begin(), count.end(), 0);
      int rows = 0;
      for (int k = K * f; k < std::min(fine.nz(), (K + 1) * f); ++k)
        for (int j = J * f; j < std::min(fine.ny(), (J + 1) * f); ++j) {
          ++rows;
          const std::uint64_t* w = fine.row(j, k);
          for (int q = 0; q < fine.wordsPerRow; ++q)
            for (std::uint64_t bits = w[q]; bits; bits &= bits - 1) ++count[(64 * q + std::countr_zero(bits)) / f];
        }
      std::uint64_t* o = out.row(J, K);
      for (int I = 0; I < g.dims[0]; ++I) {
        const int width = std::min(fine.nx(), (I + 1) * f) - I * f;
        if (2 * count[I] > rows * width) o[I >> 6] |= std::uint64_t(1) << (I & 63);
      }
    }
  });
  return out;
}

}  // namespace

void validate(const HullParams& p) {
  const std::string w = "hull";
  if (p.kind == HullParams::Kind::Mask) {
    require(std::isfinite(p.closingDiameter) && p.closingDiameter >= 0, w,
            "closing_diameter is " + fmt("%g", p.closingDiameter) + "; expected a finite length >= 0 (m)");
    require(p.cellFactor >= 1 && p.cellFactor <= 16, w,
            "cell_factor is " + std::to_string(p.cellFactor) + "; expected an integer in [1, 16] (voxels)");
  } else {
    require(std::isfinite(p.diameter) && p.diameter > 0, w,
            "diameter is " + fmt("%g", p.diameter) + "; expected a finite length > 0 (m)");
    require(std::isfinite(p.length) && p.length > 0, w,
            "length is " + fmt("%g", p.length) + "; expected a finite length > 0 (m)");
    for (int a = 0; a < 3; ++a)
      require(std::isfinite(p.centre[a]), w, "centre[" + std::to_string(a) + "] is not finite; expected a coordinate (m)");
  }
}

double Hull::distance(const double x[3], double grad[3]) const {
  if (kind_ == Kind::Grid) return trilinear(grid_, locate(grid_, x), GridNodes{grid_, sd_.data()}, grad);
  const double dx = x[0] - centre_[0], dy = x[1] - centre_[1], dz = x[2] - centre_[2];
  const double rho = std::sqrt(dx * dx + dy * dy);
  const double dr = radius_ - rho, da = halfLength_ - std::abs(dz);
  const double rx = rho > 0 ? dx / rho : 1.0, ry = rho > 0 ? dy / rho : 0.0;  // radial unit vector
  const double sz = dz >= 0 ? 1.0 : -1.0;
  if (dr >= 0 && da >= 0) {
    if (grad) {
      if (dr < da) {
        grad[0] = -rx, grad[1] = -ry, grad[2] = 0;
      } else {
        grad[0] = 0, grad[1] = 0, grad[2] = -sz;
      }
    }
    return std::min(dr, da);
  }
  const double qr = std::max(-dr, 0.0), qa = std::max(-da, 0.0);
  const double q = std::sqrt(qr * qr + qa * qa);
  if (grad) {
    grad[0] = -rx * qr / q, grad[1] = -ry * qr / q, grad[2] = -sz * qa / q;
  }
  return -q;
}

void Hull::makePatch(const double x[3], HullPatch& p) const {
  if (kind_ != Kind::Grid) return;
  const GridCell q = locate(grid_, x);
  const GridNodes at{grid_, sd_.data()};
  for (int a = 0; a < 3; ++a) p.i0[a] = std::max(q.i0[a] - 1, 0);
  for (int k = 0; k < HullPatch::kNodes; ++k)
    for (int j = 0; j < HullPatch::kNodes; ++j)
      for (int i = 0; i < HullPatch::kNodes; ++i)
        p.v[i + HullPatch::kNodes * (j + HullPatch::kNodes * k)] = float(at(p.i0[0] + i, p.i0[1] + j, p.i0[2] + k));
}

double Hull::distance(const HullPatch& p, const double x[3], double grad[3]) const {
  if (kind_ != Kind::Grid) return distance(x, grad);
  const GridCell q = locate(grid_, x);
  for (int a = 0; a < 3; ++a)
    if (q.i0[a] < p.i0[a] || q.i0[a] + 1 >= p.i0[a] + HullPatch::kNodes)
      return trilinear(grid_, q, GridNodes{grid_, sd_.data()}, grad);  // moved beyond the patch
  constexpr int N = HullPatch::kNodes;
  return trilinear(grid_, q, [&](int i, int j, int k) {
    return double(p.v[(i - p.i0[0]) + N * ((j - p.i0[1]) + N * (k - p.i0[2]))]);
  }, grad);
}

double Hull::lowerBound(const double x[3]) const {
  if (kind_ != Kind::Grid) return distance(x);
  if (!(std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2])))
    return -std::numeric_limits<double>::infinity();
  // the cell trilinear() interpolates in, unless x is outside the grid
  const GridCell q = locate(grid_, x);
  if (q.outside2 > 0) return -std::numeric_limits<double>::infinity();
  // The interpolant is a convex combination of its corners; its rounding (~1e-16 of mm-sized
  // values) stays far below the margin.
  const int b[3] = {q.i0[0] / kBlock, q.i0[1] / kBlock, q.i0[2] / kBlock};
  const double m = blockMin_[std::size_t(b[0]) + std::size_t(blocks_[0]) * (b[1] + std::size_t(blocks_[1]) * b[2])];
  return m - 1e-12;
}

std::string Hull::describe() const {
  if (kind_ == Kind::Cylinder)
    return "cylinder d=" + fmt("%.6g", 2e3 * radius_) + " mm l=" + fmt("%.6g", 2e3 * halfLength_) + " mm";
  return "mask closed with a " + fmt("%.4g", closing_ * 1e6) + " um ball, " + std::to_string(factor_) +
         "-voxel cells";
}

Hull Hull::cylinder(double diameter, double length, const std::array<double, 3>& centre) {
  HullParams p;
  p.kind = HullParams::Kind::Cylinder;
  p.diameter = diameter;
  p.length = length;
  p.centre = centre;
  validate(p);
  Hull h;
  h.kind_ = Kind::Cylinder;
  h.radius_ = diameter / 2;
  h.halfLength_ = length / 2;
  h.centre_ = centre;
  h.volume_ = std::numbers::pi * h.radius_ * h.radius_ * length;
  h.maxInside_ = std::min(h.radius_, h.halfLength_);
  for (int a = 0; a < 3; ++a) {
    const double e = a == 2 ? h.halfLength_ : h.radius_;
    h.lo_[a] = centre[a] - e;
    h.hi_[a] = centre[a] + e;
  }
  return h;
}

Hull Hull::fromMask(const BitMask& solid, const HullParams& p, Progress* progress) {
  validate(p);
  if (solid.countOn() == 0) throw InputError("hull: the solid mask is empty; expected solid voxels");
  if (progress) progress->stage("hull", 4);
  Hull h;
  h.kind_ = Kind::Grid;
  h.closing_ = p.closingDiameter;
  h.factor_ = p.cellFactor;
  BitMask coarse = downsample(solid, p.cellFactor);
  if (progress) progress->advance();
  const double cell = coarse.geom.voxel_size;
  const Ball ball = makeBall(0.5 * p.closingDiameter / cell);
  // closed object: dilate, flood the outside from the padded domain boundary, erode
  BitMask work = pad(coarse, ball.reach + 2);
  coarse = BitMask();
  if (ball.reach > 0) work = dilate(work, ball);
  BitMask object = complement(floodFillFromBoundary(complement(work)));
  if (ball.reach > 0) object = erode(object, ball);
  work = BitMask();
  if (object.countOn() == 0)
    throw InputError("hull: closing the solid mask left no object; expected a pellet larger than the " +
                     fmt("%g", p.closingDiameter * 1e6) + " um closing ball");
  if (progress) progress->advance();
  std::vector<float> din, dout;
  squaredDistanceTransform(complement(object), din);  // inside: distance to the nearest outside cell
  if (progress) progress->advance();
  squaredDistanceTransform(object, dout);
  h.grid_ = object.geom;
  h.sd_.resize(din.size());
  // voxel-centre distances to the nearest voxel of the other phase, shifted by half a cell so that
  // the zero level set runs through the faces between inside and outside cells
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, din.size(), 1 << 16), [&](const auto& r) {
    for (std::size_t v = r.begin(); v < r.end(); ++v) {
      const double s = din[v] > 0 ? std::sqrt(double(din[v])) - 0.5 : -(std::sqrt(double(dout[v])) - 0.5);
      h.sd_[v] = float(s * cell);
    }
  });
  h.finishGrid();
  if (progress) {
    progress->advance();
    progress->done();
  }
  return h;
}

Hull Hull::make(const BitMask& solid, const HullParams& p, Progress* progress) {
  validate(p);
  if (p.kind == HullParams::Kind::Mask) return fromMask(solid, p, progress);
  std::array<double, 3> c = p.centre;
  if (!p.centreGiven)
    for (int a = 0; a < 3; ++a) c[a] = solid.geom.origin[a] + 0.5 * (solid.geom.dims[a] - 1) * solid.geom.voxel_size;
  return cylinder(p.diameter, p.length, c);
}

void Hull::finishGrid() {
  const GridGeometry& g = grid_;
  const double h = g.voxel_size;
  // lowerBound's table: block (I, J, K) holds cells kBlock * (I, J, K) ..., whose corners are the
  // nodes up to kBlock * (I, J, K) + kBlock (clamped to the grid, as trilinear() clamps them)
  for (int a = 0; a < 3; ++a) blocks_[a] = std::max(g.dims[a] - 2, 0) / kBlock + 1;
  blockMin_.assign(std::size_t(blocks_[0]) * blocks_[1] * blocks_[2], std::numeric_limits<float>::infinity());
  tbb::parallel_for(0, blocks_[2], [&](int K) {
    for (int J = 0; J < blocks_[1]; ++J)
      for (int I = 0; I < blocks_[0]; ++I) {
        float m = std::numeric_limits<float>::infinity();
        for (int k = K * kBlock; k <= std::min(K * kBlock + kBlock, g.dims[2] - 1); ++k)
          for (int j = J * kBlock; j <= std::min(J * kBlock + kBlock, g.dims[1] - 1); ++j)
            for (int i = I * kBlock; i <= std::min(I * kBlock + kBlock, g.dims[0] - 1); ++i)
              m = std::min(m, sd_[g.index(i, j, k)]);
        blockMin_[std::size_t(I) + std::size_t(blocks_[0]) * (J + std::size_t(blocks_[1]) * K)] = m;
      }
  });
  // volume of {sd > 0}: whole cells where the 8 nodes agree, 4^3 trilinear samples where they differ
  const int nc[3] = {g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1};
  std::vector<double> planeVol(std::max(nc[2], 0), 0.0);
  std::vector<float> planeMax(std::max(g.dims[2], 1), -1e30f);
  tbb::parallel_for(0, std::max(nc[2], 0), [&](int k) {
    double vol = 0;
    for (int j = 0; j < nc[1]; ++j)
      for (int i = 0; i < nc[0]; ++i) {
        float c[8];
        int pos = 0, n = 0;
        for (int dk = 0; dk < 2; ++dk)
          for (int dj = 0; dj < 2; ++dj)
            for (int di = 0; di < 2; ++di) {
              c[n] = sd_[g.index(i + di, j + dj, k + dk)];
              pos += c[n++] > 0;
            }
        if (pos == 0) continue;
        if (pos == 8) {
          vol += 1.0;
          continue;
        }
        int in = 0;
        for (int sz = 0; sz < 4; ++sz)
          for (int sy = 0; sy < 4; ++sy)
            for (int sx = 0; sx < 4; ++sx) {
              const double wx = (sx + 0.5) / 4, wy = (sy + 0.5) / 4, wz = (sz + 0.5) / 4;
              const double v = ((c[0] * (1 - wx) + c[1] * wx) * (1 - wy) + (c[2] * (1 - wx) + c[3] * wx) * wy) * (1 - wz) +
                               ((c[4] * (1 - wx) + c[5] * wx) * (1 - wy) + (c[6] * (1 - wx) + c[7] * wx) * wy) * wz;
              in += v > 0;
            }
        vol += in / 64.0;
      }
    planeVol[k] = vol;
  });
  tbb::parallel_for(0, g.dims[2], [&](int k) {
    float m = -1e30f;
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i) m = std::max(m, sd_[g.index(i, j, k)]);
    planeMax[k] = m;
  });
  double vol = 0;
  for (double v : planeVol) vol += v;  // fixed order: deterministic
  volume_ = vol * h * h * h;
  maxInside_ = std::max(0.0, double(*std::max_element(planeMax.begin(), planeMax.end())));
  int lo[3] = {g.dims[0], g.dims[1], g.dims[2]}, hi[3] = {-1, -1, -1};
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i)
        if (sd_[g.index(i, j, k)] > 0) {
          const int c[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], c[a]);
            hi[a] = std::max(hi[a], c[a]);
          }
        }
  for (int a = 0; a < 3; ++a) {
    lo_[a] = g.origin[a] + (lo[a] - 1) * h;
    hi_[a] = g.origin[a] + (hi[a] + 1) * h;
  }
}

BitMask Hull::mask(const GridGeometry& g, Progress* progress) const {
  BitMask m(g);
  const int ny = g.dims[1], nz = g.dims[2], nx = g.dims[0];
  if (progress) progress->stage("hull mask", std::uint64_t(nz));
  // grid hull: coarse interval and weight of every fine column, the same for all rows
  std::vector<int> colI(nx > 0 ? nx : 1, 0);
  std::vector<double> colW(nx > 0 ? nx : 1, 0.0);
  int xa = 0, xb = -1;  // fine columns inside the box of the inside
  if (kind_ == Kind::Grid) {
    for (int i = 0; i < nx; ++i) {
      const double x = g.origin[0] + i * g.voxel_size;
      const double u = (x - grid_.origin[0]) / grid_.voxel_size;
      colI[i] = std::clamp(int(std::floor(u)), 0, grid_.dims[0] - 2);
      colW[i] = std::clamp(u - colI[i], 0.0, 1.0);
    }
    xa = std::max(0, int(std::floor((lo_[0] - g.origin[0]) / g.voxel_size)));
    xb = std::min(nx - 1, int(std::ceil((hi_[0] - g.origin[0]) / g.voxel_size)));
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, nz, 1), [&](const auto& r) {
    std::vector<double> line(kind_ == Kind::Grid ? std::size_t(grid_.dims[0]) : 0);
    for (int k = r.begin(); k < r.end(); ++k) {
      for (int j = 0; j < ny; ++j) {
        const auto c = g.centre(0, j, k);
        if (c[1] < lo_[1] || c[1] > hi_[1] || c[2] < lo_[2] || c[2] > hi_[2]) continue;
        if (kind_ == Kind::Grid && xa > xb) continue;
        std::uint64_t* row = m.row(j, k);
        if (kind_ == Kind::Cylinder) {
          // inside iff |z - cz| < L/2 and (x - cx)^2 < R^2 - (y - cy)^2; the analytic x-interval
          // (widened by a voxel) bounds the candidates, distance() decides each one
          const double dy = c[1] - centre_[1];
          const double half2 = radius_ * radius_ - dy * dy;
          if (!(std::abs(c[2] - centre_[2]) < halfLength_) || !(half2 > 0)) continue;
          const double half = std::sqrt(half2);
          const int i0 = std::max(0, int(std::floor((centre_[0] - half - g.origin[0]) / g.voxel_size)) - 1);
          const int i1 = std::min(nx - 1, int(std::ceil((centre_[0] + half - g.origin[0]) / g.voxel_size)) + 1);
          for (int i = i0; i <= i1; ++i) {
            const double x[3] = {g.origin[0] + i * g.voxel_size, c[1], c[2]};
            if (distance(x) > 0) row[i >> 6] |= std::uint64_t(1) << (i & 63);
          }
          continue;
        }
        // grid: bilinear in (y, z) once per row from the four node rows around it, then linear
        // along x with per-column weights shared by all rows (exactly the trilinear interpolant)
        const GridGeometry& n = grid_;
        const double uy = (c[1] - n.origin[1]) / n.voxel_size, uz = (c[2] - n.origin[2]) / n.voxel_size;
        const int J = std::clamp(int(std::floor(uy)), 0, n.dims[1] - 2), K = std::clamp(int(std::floor(uz)), 0, n.dims[2] - 2);
        const double wy = std::clamp(uy - J, 0.0, 1.0), wz = std::clamp(uz - K, 0.0, 1.0);
        const float* r00 = sd_.data() + n.index(0, J, K);
        const float* r10 = sd_.data() + n.index(0, J + 1, K);
        const float* r01 = sd_.data() + n.index(0, J, K + 1);
        const float* r11 = sd_.data() + n.index(0, J + 1, K + 1);
        for (int q = colI[xa]; q <= colI[xb] + 1; ++q)
          line[q] = (double(r00[q]) * (1 - wy) + double(r10[q]) * wy) * (1 - wz) +
                    (double(r01[q]) * (1 - wy) + double(r11[q]) * wy) * wz;
        for (int w = xa >> 6; w <= xb >> 6; ++w) {
          std::uint64_t bits = 0;
          for (int i = std::max(xa, 64 * w); i <= std::min(xb, 64 * w + 63); ++i) {
            const int I = colI[i];
            bits |= std::uint64_t(line[I] * (1 - colW[i]) + line[I + 1] * colW[i] > 0) << (i & 63);
          }
          row[w] |= bits;
        }
      }
      if (progress) progress->advance();
    }
  });
  if (progress) progress->done();
  return m;
}

}  // namespace pbpm
