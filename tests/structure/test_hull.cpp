// Hull of the structure generator: exact squared distance transform, analytic cylinder, and the
// hull of a CT mask (closing, signed distance, volume) against the geometry it was made from.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "common/error.h"
#include "imaging/distance_transform.h"
#include "structure/hull.h"

using namespace pbpm;

namespace {

GridGeometry grid(int nx, int ny, int nz, double vs, std::array<double, 3> origin = {0, 0, 0}) {
  GridGeometry g;
  g.dims = {nx, ny, nz};
  g.voxel_size = vs;
  g.origin = origin;
  return g;
}

// Voxels of a z-aligned cylinder centred in the grid.
BitMask cylinderMask(const GridGeometry& g, double R, double L, std::array<double, 3> c) {
  BitMask m(g);
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i) {
        const auto x = g.centre(i, j, k);
        const double dx = x[0] - c[0], dy = x[1] - c[1];
        if (dx * dx + dy * dy <= R * R && std::abs(x[2] - c[2]) <= L / 2) m.set(i, j, k);
      }
  return m;
}

}  // namespace

TEST(SquaredDistanceTransform, MatchesBruteForce) {
  const GridGeometry g = grid(37, 23, 29, 1.0);
  BitMask f(g);
  std::mt19937 rng(3);
  for (int n = 0; n < 40; ++n) f.set(int(rng() % 37), int(rng() % 23), int(rng() % 29));
  std::vector<float> d;
  squaredDistanceTransform(f, d);
  std::vector<std::array<int, 3>> feat;
  for (int k = 0; k < 29; ++k)
    for (int j = 0; j < 23; ++j)
      for (int i = 0; i < 37; ++i)
        if (f.get(i, j, k)) feat.push_back({i, j, k});
  for (int k = 0; k < 29; ++k)
    for (int j = 0; j < 23; ++j)
      for (int i = 0; i < 37; ++i) {
        long best = 1L << 40;
        for (const auto& q : feat) {
          const long dx = i - q[0], dy = j - q[1], dz = k - q[2];
          best = std::min(best, dx * dx + dy * dy + dz * dz);
        }
        ASSERT_EQ(long(d[g.index(i, j, k)]), best) << i << " " << j << " " << k;
      }
}

TEST(SquaredDistanceTransform, NoFeatureMeansFar) {
  const GridGeometry g = grid(5, 4, 3, 1.0);
  std::vector<float> d;
  squaredDistanceTransform(BitMask(g), d);
  for (float v : d) EXPECT_GE(v, 1e18f);
}

TEST(Hull, CylinderIsAnalytic) {
  const Hull h = Hull::cylinder(2e-3, 3e-3, {1e-3, -2e-3, 0.5e-3});
  EXPECT_NEAR(h.volume(), std::numbers::pi * 1e-6 * 3e-3, 1e-15);
  EXPECT_DOUBLE_EQ(h.maxDistance(), 1e-3);
  double g[3];
  const double centre[3] = {1e-3, -2e-3, 0.5e-3};
  EXPECT_NEAR(h.distance(centre), 1e-3, 1e-15);
  const double side[3] = {1e-3 + 0.9e-3, -2e-3, 0.5e-3};
  EXPECT_NEAR(h.distance(side, g), 0.1e-3, 1e-15);
  EXPECT_NEAR(g[0], -1.0, 1e-12);  // gradient points inwards
  const double cap[3] = {1e-3, -2e-3, 0.5e-3 + 1.6e-3};
  EXPECT_NEAR(h.distance(cap, g), -0.1e-3, 1e-15);
  EXPECT_NEAR(g[2], -1.0, 1e-12);
  const double corner[3] = {1e-3 + 1.3e-3, -2e-3, 0.5e-3 + 1.9e-3};
  EXPECT_NEAR(h.distance(corner), -std::hypot(0.3e-3, 0.4e-3), 1e-15);
}

TEST(Hull, CylinderMaskMatchesDistance) {
  const GridGeometry g = grid(40, 40, 50, 12e-6, {-240e-6, -240e-6, -300e-6});
  const Hull h = Hull::cylinder(0.4e-3, 0.5e-3, {3e-6, -5e-6, 0});
  const BitMask m = h.mask(g);
  std::size_t n = 0;
  for (int k = 0; k < 50; ++k)
    for (int j = 0; j < 40; ++j)
      for (int i = 0; i < 40; ++i) {
        const auto c = g.centre(i, j, k);
        const double x[3] = {c[0], c[1], c[2]};
        ASSERT_EQ(m.get(i, j, k), h.distance(x) > 0) << i << " " << j << " " << k;
        n += m.get(i, j, k);
      }
  EXPECT_NEAR(double(n) * std::pow(12e-6, 3) / h.volume(), 1.0, 0.03);
}

TEST(Hull, FromMaskOfACylinder) {
  // a 1.2 mm x 1.5 mm cylinder at 12 um with a few pores inside and one open to the outside
  const double vs = 12e-6, R = 0.6e-3, L = 1.5e-3;
  const GridGeometry g = grid(120, 120, 150, vs, {-59.5 * vs, -59.5 * vs, -74.5 * vs});
  BitMask solid = cylinderMask(g, R, L, {0, 0, 0});
  for (int k = 60; k < 70; ++k)
    for (int j = 55; j < 65; ++j)
      for (int i = 10; i < 30; ++i) solid.set(i, j, k, false);  // internal pore
  for (int k = 40; k < 44; ++k)
    for (int j = 0; j < 120; ++j)
      for (int i = 100; i < 120; ++i) solid.set(i, j, k, false);  // narrow slot from the surface
  HullParams p;
  const Hull h = Hull::fromMask(solid, p);
  const double V = std::numbers::pi * R * R * L;
  // the digital cylinder's own volume is the reference (the mask is what the hull closes)
  const double Vmask = double(cylinderMask(g, R, L, {0, 0, 0}).countOn()) * vs * vs * vs;
  EXPECT_NEAR(h.volume() / Vmask, 1.0, 0.02) << V;
  // the largest inscribed radius sits on the axis, between coarse nodes: the interpolated cone
  // apex is up to ~1.5 coarse cells low
  EXPECT_NEAR(h.maxDistance(), R, 3 * vs);
  // the surface lies within a voxel of the cylinder's, along the axis and the mantle
  for (double ang = 0; ang < 6.28; ang += 0.7) {
    const double out[3] = {(R + 1.5 * vs) * std::cos(ang), (R + 1.5 * vs) * std::sin(ang), 0.1e-3};
    const double in[3] = {(R - 1.5 * vs) * std::cos(ang), (R - 1.5 * vs) * std::sin(ang), 0.1e-3};
    EXPECT_LT(h.distance(out), 0) << ang;
    EXPECT_GT(h.distance(in), 0) << ang;
  }
  const double top[3] = {0, 0, L / 2 + 1.5 * vs}, below[3] = {0, 0, L / 2 - 1.5 * vs};
  EXPECT_LT(h.distance(top), 0);
  EXPECT_GT(h.distance(below), 0);
  // pores inside and the narrow surface slot are part of the hull
  const double pore[3] = {g.centre(20, 60, 65)[0], 0, g.centre(20, 60, 65)[2]};
  EXPECT_GT(h.distance(pore), 0);
  const double slot[3] = {g.centre(105, 60, 42)[0], 0, g.centre(105, 60, 42)[2]};
  EXPECT_GT(h.distance(slot), 0);
  // far outside the grid the distance keeps decreasing
  const double far[3] = {5e-3, 0, 0};
  EXPECT_LT(h.distance(far), -4e-3);
}

TEST(Hull, RejectsBadInput) {
  const GridGeometry g = grid(8, 8, 8, 12e-6);
  EXPECT_THROW(Hull::fromMask(BitMask(g), HullParams{}), InputError);
  HullParams p;
  p.closingDiameter = std::nan("");
  BitMask one(g);
  one.set(4, 4, 4);
  EXPECT_THROW(Hull::fromMask(one, p), InputError);
  EXPECT_THROW(Hull::cylinder(-1, 1, {0, 0, 0}), InputError);
  EXPECT_THROW(Hull::cylinder(1, std::nan(""), {0, 0, 0}), InputError);
}

// The packing's shortcuts on a grid hull: lowerBound never exceeds the distance, and a patch
// gives the grid's distance and gradient bit for bit, near its point, after a move out of its
// cells (the grid then answers) and beyond the grid.
TEST(Hull, LowerBoundAndPatchAgreeWithTheGrid) {
  const double vs = 12e-6, R = 0.6e-3, L = 1.5e-3;
  const GridGeometry g = grid(120, 120, 150, vs, {-59.5 * vs, -59.5 * vs, -74.5 * vs});
  const Hull h = Hull::fromMask(cylinderMask(g, R, L, {0, 0, 0}), HullParams{});
  const Hull cyl = Hull::cylinder(2 * R, L, {0, 0, 0});
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.1e-3, 1.1e-3), step(-30e-6, 30e-6);
  int bounded = 0, far = 0;
  for (int t = 0; t < 20000; ++t) {
    const double x[3] = {0.7 * u(rng), 0.7 * u(rng), u(rng)};
    const double dist = h.distance(x);
    const double lb = h.lowerBound(x);
    ASSERT_LE(lb, dist) << t;
    bounded += std::isfinite(lb);
    far += lb > 100e-6;  // the bound is useful: it clears points well inside
    EXPECT_EQ(cyl.lowerBound(x), cyl.distance(x));
    HullPatch p;
    h.makePatch(x, p);
    for (int m = 0; m < 4; ++m) {  // the point itself, then moves of up to 2.5 coarse cells
      double y[3] = {x[0], x[1], x[2]};
      if (m > 0)
        for (double& c : y) c += step(rng);
      double g1[3], g2[3];
      const double a = h.distance(y, g1), b = h.distance(p, y, g2);
      ASSERT_EQ(a, b) << t << " " << m;
      for (int c = 0; c < 3; ++c) ASSERT_EQ(g1[c], g2[c]) << t << " " << m << " " << c;
    }
  }
  EXPECT_GT(bounded, 15000);
  EXPECT_GT(far, 1000);
  // beyond the grid: no bound, and the patch still answers as the grid does
  const double out[3] = {2e-3, 0, 0};
  EXPECT_EQ(h.lowerBound(out), -std::numeric_limits<double>::infinity());
  HullPatch p;
  h.makePatch(out, p);
  EXPECT_EQ(h.distance(p, out), h.distance(out));
}
