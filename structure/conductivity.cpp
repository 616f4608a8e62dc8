#include "structure/conductivity.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "common/error.h"

namespace pbpm {
namespace {

constexpr double kPi = 3.14159265358979323846;

double coord(const Structure& s, std::size_t p, int a) { return s.position[3 * p + a]; }

ConductivityBox resolveBox(const Structure& s, ConductivityBox b) {
  bool whole = false;
  for (int a = 0; a < 3; ++a) whole = whole || !(b.lo[a] < b.hi[a]);
  if (whole) {
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = std::numeric_limits<double>::infinity();
      b.hi[a] = -std::numeric_limits<double>::infinity();
    }
    for (std::size_t p = 0; p < s.particleCount(); ++p)
      for (int a = 0; a < 3; ++a) b.lo[a] = std::min(b.lo[a], coord(s, p, a)), b.hi[a] = std::max(b.hi[a], coord(s, p, a));
  }
  if (!(b.layer > 0)) {
    double mean = 0;
    for (double r : s.radius) mean += r;
    b.layer = s.particleCount() ? 3.0 * mean / double(s.particleCount()) : 0.0;
  }
  return b;
}

AxisConductivity solveAxis(const Structure& s, const ConductivityBox& box, int axis) {
  const std::size_t n = s.particleCount();
  std::vector<int> local(n, -1);
  std::vector<std::size_t> nodes;
  for (std::size_t p = 0; p < n; ++p) {
    bool in = true;
    for (int a = 0; a < 3; ++a) in = in && coord(s, p, a) >= box.lo[a] && coord(s, p, a) <= box.hi[a];
    if (in) local[p] = static_cast<int>(nodes.size()), nodes.push_back(p);
  }
  AxisConductivity out;
  out.particles = nodes.size();
  if (nodes.size() < 50)
    throw InputError("conductivity: the box holds " + std::to_string(nodes.size()) + " particles; expected at least 50");
  const double lo = box.lo[axis], hi = box.hi[axis];
  // Affine boundary values T = 1 - (x_axis - lo)/(hi - lo) on every particle within `layer` of any
  // face of the box (a uniform gradient imposed on the whole boundary), the interior solved.
  std::vector<double> T(nodes.size(), 0.5), fixed(nodes.size(), -1);
  for (std::size_t q = 0; q < nodes.size(); ++q) {
    bool shell = false;
    for (int a = 0; a < 3; ++a)
      shell = shell || coord(s, nodes[q], a) <= box.lo[a] + box.layer || coord(s, nodes[q], a) >= box.hi[a] - box.layer;
    if (shell) fixed[q] = T[q] = 1.0 - (coord(s, nodes[q], axis) - lo) / (hi - lo);
  }
  // Graph Laplacian (CSR) of the bonds inside the box.
  struct Edge {
    int i, j;
    double g;
  };
  std::vector<Edge> edges;
  for (std::size_t b = 0; b < s.bondCount(); ++b) {
    const int i = local[s.pair[2 * b]], j = local[s.pair[2 * b + 1]];
    if (i < 0 || j < 0) continue;
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double d = coord(s, nodes[j], a) - coord(s, nodes[i], a);
      d2 += d * d;
    }
    edges.push_back({i, j, kPi * s.bondRadius[b] * s.bondRadius[b] / std::sqrt(d2)});
  }
  out.bonds = edges.size();
  const std::size_t m = nodes.size();
  std::vector<double> diag(m, 0.0);
  for (const Edge& e : edges) diag[e.i] += e.g, diag[e.j] += e.g;
  // A x = b on the free nodes: (L T)_free = 0 with T fixed elsewhere.
  const auto apply = [&](const std::vector<double>& x, std::vector<double>& y) {
    std::fill(y.begin(), y.end(), 0.0);
    for (const Edge& e : edges) {
      const double f = e.g * (x[e.i] - x[e.j]);
      y[e.i] += f;
      y[e.j] -= f;
    }
  };
  std::vector<double> x0(m, 0.0), r(m), z(m), pvec(m, 0.0), Ap(m), tmp(m);
  for (std::size_t q = 0; q < m; ++q) x0[q] = fixed[q] >= 0 ? fixed[q] : 0.0;
  apply(x0, tmp);  // contribution of the fixed values
  double bnorm = 0;
  for (std::size_t q = 0; q < m; ++q) {
    r[q] = fixed[q] >= 0 || diag[q] == 0 ? 0.0 : -tmp[q];
    bnorm += r[q] * r[q];
  }
  bnorm = std::sqrt(bnorm);
  std::vector<double> x(m, 0.0);
  const auto mask = [&](std::vector<double>& v) {
    for (std::size_t q = 0; q < m; ++q)
      if (fixed[q] >= 0 || diag[q] == 0) v[q] = 0;
  };
  for (std::size_t q = 0; q < m; ++q) z[q] = diag[q] > 0 ? r[q] / diag[q] : 0.0;
  mask(z);
  pvec = z;
  double rz = 0;
  for (std::size_t q = 0; q < m; ++q) rz += r[q] * z[q];
  int it = 0;
  double rn = bnorm;
  for (; it < 20000 && bnorm > 0 && rn > 1e-12 * bnorm; ++it) {
    apply(pvec, Ap);
    mask(Ap);
    double pAp = 0;
    for (std::size_t q = 0; q < m; ++q) pAp += pvec[q] * Ap[q];
    if (!(pAp > 0)) break;
    const double alpha = rz / pAp;
    rn = 0;
    for (std::size_t q = 0; q < m; ++q) {
      x[q] += alpha * pvec[q];
      r[q] -= alpha * Ap[q];
      rn += r[q] * r[q];
    }
    rn = std::sqrt(rn);
    for (std::size_t q = 0; q < m; ++q) z[q] = diag[q] > 0 ? r[q] / diag[q] : 0.0;
    mask(z);
    double rzNew = 0;
    for (std::size_t q = 0; q < m; ++q) rzNew += r[q] * z[q];
    const double beta = rzNew / rz;
    rz = rzNew;
    for (std::size_t q = 0; q < m; ++q) pvec[q] = z[q] + beta * pvec[q];
  }
  out.iterations = it;
  out.residual = bnorm > 0 ? rn / bnorm : 0.0;
  for (std::size_t q = 0; q < m; ++q) T[q] = fixed[q] >= 0 ? fixed[q] : (diag[q] > 0 ? x[q] : 0.5);
  out.fixed = 0;
  for (double f : fixed) out.fixed += f >= 0;
  // Flux through cross-sections: planes normal to the axis in the middle of the box, counting the
  // bonds whose segment crosses the plane inside a lateral patch that keeps two particle radii off
  // the fixed shell (its edge cuts bonds at random, without bias).
  double rmax = 0;
  for (std::size_t q = 0; q < m; ++q) rmax = std::max(rmax, s.radius[nodes[q]]);
  const double margin = box.layer + 2 * rmax;
  double patchLo[3], patchHi[3], area = 1;
  for (int a = 0; a < 3; ++a) {
    patchLo[a] = box.lo[a] + margin, patchHi[a] = box.hi[a] - margin;
    if (a != axis) area *= patchHi[a] - patchLo[a];
  }
  if (!(area > 0) || !(patchHi[axis] > patchLo[axis]))
    throw InputError("conductivity: the box is too small for its boundary layer (" + std::to_string(margin) + " m)");
  double Q = 0;
  int planes = 0;
  for (double f : {0.31, 0.41, 0.51, 0.61, 0.71}) {
    const double xp = lo + f * (hi - lo);
    if (xp <= patchLo[axis] || xp >= patchHi[axis]) continue;
    ++planes;
    for (const Edge& e : edges) {
      const double xi = coord(s, nodes[e.i], axis), xj = coord(s, nodes[e.j], axis);
      if (!((xi < xp && xp <= xj) || (xj < xp && xp <= xi))) continue;
      const double t = (xp - xi) / (xj - xi);
      bool inside = true;
      for (int a = 0; a < 3 && inside; ++a) {
        if (a == axis) continue;
        const double c = coord(s, nodes[e.i], a) + t * (coord(s, nodes[e.j], a) - coord(s, nodes[e.i], a));
        inside = c >= patchLo[a] && c < patchHi[a];
      }
      if (inside) Q += e.g * (T[e.i] - T[e.j]) * (xj > xi ? 1.0 : -1.0);  // heat flow towards +axis
    }
  }
  if (planes == 0) throw InputError("conductivity: no measuring plane fits the box along axis " + std::to_string(axis));
  Q /= planes;
  // The gradient of the solved field: least-squares slope of the free particles.
  double sx = 0, sy = 0, sxx = 0, sxy = 0, cnt = 0;
  for (std::size_t q = 0; q < m; ++q) {
    if (fixed[q] >= 0 || diag[q] == 0) continue;
    const double c = coord(s, nodes[q], axis);
    sx += c, sy += T[q], sxx += c * c, sxy += c * T[q], cnt += 1;
  }
  if (cnt < 10 || !(Q > 0))
    throw InputError("conductivity: no conducting path through the box along axis " + std::to_string(axis));
  out.slope = (cnt * sxy - sx * sy) / (cnt * sxx - sx * sx);
  out.area = area;
  out.flux = Q;
  out.ratio = Q / (area * std::fabs(out.slope));
  return out;
}

}  // namespace

std::string NetworkConductivity::describe() const {
  char b[200];
  std::snprintf(b, sizeof b, "k_eff/k = %.4f (x) %.4f (y) %.4f (z) in a box of %.3g x %.3g x %.3g mm", axis[0].ratio,
                axis[1].ratio, axis[2].ratio, 1e3 * (box.hi[0] - box.lo[0]), 1e3 * (box.hi[1] - box.lo[1]),
                1e3 * (box.hi[2] - box.lo[2]));
  return b;
}

NetworkConductivity networkConductivity(const Structure& s, const ConductivityBox& box) {
  NetworkConductivity out;
  out.box = resolveBox(s, box);
  for (int a = 0; a < 3; ++a) out.axis[a] = solveAxis(s, out.box, a);
  return out;
}

ConductivityBox innerBox(const Structure& s, double margin) {
  const std::size_t n = s.particleCount();
  double cx = 0, cy = 0, zlo = std::numeric_limits<double>::infinity(), zhi = -zlo;
  for (std::size_t p = 0; p < n; ++p) cx += coord(s, p, 0), cy += coord(s, p, 1);
  cx /= double(std::max<std::size_t>(n, 1));
  cy /= double(std::max<std::size_t>(n, 1));
  double R = 0;
  for (std::size_t p = 0; p < n; ++p) {
    R = std::max(R, std::hypot(coord(s, p, 0) - cx, coord(s, p, 1) - cy));
    zlo = std::min(zlo, coord(s, p, 2)), zhi = std::max(zhi, coord(s, p, 2));
  }
  const double half = (R - margin) / std::sqrt(2.0);
  ConductivityBox b;
  b.lo = {cx - half, cy - half, zlo + margin};
  b.hi = {cx + half, cy + half, zhi - margin};
  return b;
}

ConductanceNormalization conductanceNormalize(Structure& s, const ConductivityBox& box, double tolerance,
                                              int maxIterations) {
  ConductanceNormalization out;
  NetworkConductivity k = networkConductivity(s, box);
  for (int a = 0; a < 3; ++a) out.before[a] = k.axis[a].ratio;
  for (; out.iterations < maxIterations; ++out.iterations) {
    bool ok = true;
    for (int a = 0; a < 3; ++a) ok = ok && std::fabs(k.axis[a].ratio - 1) <= tolerance;
    if (ok) break;
    for (std::size_t b = 0; b < s.bondCount(); ++b) {
      const std::size_t i = s.pair[2 * b], j = s.pair[2 * b + 1];
      double n[3], len2 = 0;
      for (int a = 0; a < 3; ++a) n[a] = coord(s, j, a) - coord(s, i, a), len2 += n[a] * n[a];
      double f = 0;
      for (int a = 0; a < 3; ++a) f += n[a] * n[a] / len2 / k.axis[a].ratio;
      // Never wider than the smaller end particle.
      s.bondRadius[b] = std::min(s.bondRadius[b] * std::sqrt(f), std::min(s.radius[i], s.radius[j]));
    }
    k = networkConductivity(s, box);
  }
  for (int a = 0; a < 3; ++a) out.after[a] = k.axis[a].ratio;
  return out;
}

}  // namespace pbpm
