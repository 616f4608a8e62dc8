#include "imaging/distance_transform.h"

#include <algorithm>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace pbpm {
namespace {

constexpr double kNone = kNoFeature;

// One line: g[i] (squared distances so far, >= kNone: no site) -> min_j g[j] + (i - j)^2, with
// sites of value 0 one step beyond each end when outside is set.
struct Envelope {
  std::vector<int> v;
  std::vector<double> z;
  void run(const std::vector<double>& g, int n, bool outside, std::vector<double>& out) {
    const auto f = [&](int i) -> double { return (i < 0 || i >= n) ? 0.0 : g[i]; };
    v.clear();
    z.clear();
    const auto push = [&](int q) {
      while (!v.empty()) {
        const int p = v.back();
        const double s = ((f(q) + double(q) * q) - (f(p) + double(p) * p)) / (2.0 * (q - p));
        if (s > z.back()) {
          v.push_back(q);
          z.push_back(s);
          return;
        }
        v.pop_back();
        z.pop_back();
      }
      v.push_back(q);
      z.push_back(-std::numeric_limits<double>::infinity());
    };
    if (outside) push(-1);
    for (int i = 0; i < n; ++i)
      if (g[i] < kNone) push(i);
    if (outside) push(n);
    out.resize(n);
    if (v.empty()) {
      std::fill(out.begin(), out.begin() + n, kNone);
      return;
    }
    std::size_t k = 0;
    for (int i = 0; i < n; ++i) {
      while (k + 1 < v.size() && z[k + 1] < i) ++k;
      const double di = i - v[k];
      out[i] = f(v[k]) + di * di;
    }
  }
};

float clampF(double v) { return float(std::min(v, kNone)); }

}  // namespace

void squaredDistanceTransform(const BitMask& feature, std::vector<float>& d, bool outsideIsFeature) {
  const GridGeometry& g = feature.geom;
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  d.assign(g.count(), 0.0f);
  if (g.count() == 0) return;
  // x: along each row, from the feature bits.
  tbb::parallel_for(tbb::blocked_range<int>(0, ny * nz, 64), [&](const tbb::blocked_range<int>& r) {
    std::vector<double> line(nx), out;
    Envelope e;
    for (int row = r.begin(); row != r.end(); ++row) {
      const int y = row % ny, z = row / ny;
      const std::uint64_t* w = feature.row(y, z);
      for (int x = 0; x < nx; ++x) line[x] = (w[x >> 6] >> (x & 63)) & 1u ? 0.0 : kNone;
      e.run(line, nx, outsideIsFeature, out);
      float* dst = d.data() + g.index(0, y, z);
      for (int x = 0; x < nx; ++x) dst[x] = clampF(out[x]);
    }
  });
  // y and z: the envelope of the previous pass's values, 16 neighbouring lines (consecutive x) at a
  // time so that every read and write touches whole cache lines; lines that are all 0 (all
  // features) or, without outside features, all kNoFeature stay as they are.
  constexpr int kBlock = 16;
  const int xBlocks = (nx + kBlock - 1) / kBlock;
  for (int axis = 1; axis < 3; ++axis) {
    const int n = axis == 1 ? ny : nz, other = axis == 1 ? nz : ny;
    tbb::parallel_for(tbb::blocked_range<int>(0, xBlocks * other), [&](const tbb::blocked_range<int>& r) {
      std::vector<double> line(n), out;
      std::vector<float> buf(std::size_t(kBlock) * n);
      Envelope e;
      for (int l = r.begin(); l != r.end(); ++l) {
        const int x0 = (l % xBlocks) * kBlock, b = l / xBlocks, cols = std::min(kBlock, nx - x0);
        const auto at = [&](int i) { return axis == 1 ? g.index(x0, i, b) : g.index(x0, b, i); };
        for (int i = 0; i < n; ++i) {
          const float* src = &d[at(i)];
          for (int c = 0; c < cols; ++c) buf[std::size_t(c) * n + i] = src[c];
        }
        bool changed = false;
        for (int c = 0; c < cols; ++c) {
          float* col = &buf[std::size_t(c) * n];
          bool allZero = true, allNone = true;
          for (int i = 0; i < n; ++i) allZero = allZero && col[i] == 0.0f, allNone = allNone && col[i] >= kNoFeature;
          if (allZero || (allNone && !outsideIsFeature)) continue;
          for (int i = 0; i < n; ++i) line[i] = col[i];
          e.run(line, n, outsideIsFeature, out);
          for (int i = 0; i < n; ++i) col[i] = clampF(out[i]);
          changed = true;
        }
        if (!changed) continue;
        for (int i = 0; i < n; ++i) {
          float* dst = &d[at(i)];
          for (int c = 0; c < cols; ++c) dst[c] = buf[std::size_t(c) * n + i];
        }
      }
    });
  }
}

}  // namespace pbpm
