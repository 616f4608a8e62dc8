// Exact EDT and local thickness (analysis/distance.h) against brute force and shapes of known size.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/distance.h"

namespace pbpm {
namespace {

BitMask grid(int nx, int ny, int nz) {
  GridGeometry g;
  g.dims = {nx, ny, nz};
  g.voxel_size = 1e-5;
  return BitMask(g);
}

TEST(Distance, MatchesBruteForceOnRandomVolume) {
  BitMask m = grid(23, 17, 11);
  std::mt19937 rng(3);
  for (int z = 0; z < 11; ++z)
    for (int y = 0; y < 17; ++y)
      for (int x = 0; x < 23; ++x) m.set(x, y, z, rng() % 10 != 0);  // 90 % on
  const auto d = squaredDistance(m);
  for (int z = 0; z < 11; ++z)
    for (int y = 0; y < 17; ++y)
      for (int x = 0; x < 23; ++x) {
        std::int64_t best = 0;
        if (m.get(x, y, z)) {
          // Nearest off voxel, the ring of voxels just outside the grid included.
          best = std::int64_t(1) << 40;
          for (int Z = -1; Z <= 11; ++Z)
            for (int Y = -1; Y <= 17; ++Y)
              for (int X = -1; X <= 23; ++X) {
                const bool off = X < 0 || Y < 0 || Z < 0 || X >= 23 || Y >= 17 || Z >= 11 || !m.get(X, Y, Z);
                if (off) best = std::min<std::int64_t>(best, (X - x) * (X - x) + (Y - y) * (Y - y) + (Z - z) * (Z - z));
              }
        }
        ASSERT_EQ(d[m.geom.index(x, y, z)], best) << x << " " << y << " " << z;
      }
}

// A pore sphere of radius 10 voxels in solid: every pore voxel's local thickness is the sphere's
// diameter within one voxel (the largest inscribed ball is the sphere itself).
TEST(LocalThickness, SphereOfKnownDiameter) {
  const int n = 31, c = 15;
  const double r = 10;
  BitMask m = grid(n, n, n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        if ((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c) <= r * r) m.set(x, y, z);
  const auto t = localThickness(m, squaredDistance(m));
  std::size_t pore = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const bool on = m.get(int(k % n), int(k / n % n), int(k / (n * n)));
    if (!on) {
      ASSERT_EQ(t[k], 0.0f);
      continue;
    }
    ++pore;
    ASSERT_NEAR(t[k], 2 * r, 1.0) << k;
  }
  const PoreSizes p = poreSizes(t, 1e-5);
  EXPECT_EQ(p.voxels, pore);
  EXPECT_NEAR(p.d50, 2 * r * 1e-5, 1e-5);
  // The memory-lean route gives the same distribution.
  const PoreSizes q = poreSizesOf(m);
  EXPECT_EQ(q.voxels, p.voxels);
  EXPECT_EQ(q.d10, p.d10);
  EXPECT_EQ(q.d90, p.d90);
  EXPECT_EQ(q.volumeFraction, p.volumeFraction);
}

// A cylinder of radius 6 along z (closed by the grid's ends) joined to a sphere of radius 12: the
// cylinder's voxels away from the sphere have thickness 12 +- 1, the sphere's 24 +- 1.
TEST(LocalThickness, CylinderAndSphereKeepTheirOwnDiameters) {
  const int nx = 40, ny = 40, nz = 90;
  BitMask m = grid(nx, ny, nz);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const int dx = x - 20, dy = y - 20, dz = z - 65;
        if ((dx * dx + dy * dy <= 36 && z >= 2 && z <= 70) || dx * dx + dy * dy + dz * dz <= 144) m.set(x, y, z);
      }
  const auto t = localThickness(m, squaredDistance(m));
  for (int z = 10; z < 45; ++z)  // the cylinder, more than one sphere radius from the sphere
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
        if (m.get(x, y, z)) {
          ASSERT_NEAR(t[m.geom.index(x, y, z)], 12.0, 1.0) << x << " " << y << " " << z;
        }
  for (int z = 60; z < 71; ++z)
    for (int y = 16; y < 25; ++y)
      for (int x = 16; x < 25; ++x) ASSERT_NEAR(t[m.geom.index(x, y, z)], 24.0, 1.0);
}

// The definition itself, by brute force over every on-voxel as a centre (not only the ridge that
// localThickness paints), on overlapping random balls and slabs clipped by the grid: equal exactly.
TEST(LocalThickness, MatchesTheDefinitionByBruteForce) {
  const int nx = 29, ny = 23, nz = 26;
  BitMask m = grid(nx, ny, nz);
  std::mt19937 rng(11);
  for (int b = 0; b < 9; ++b) {
    const int cx = int(rng() % nx), cy = int(rng() % ny), cz = int(rng() % nz), r = 2 + int(rng() % 8);
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x)
          if ((x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz) <= r * r) m.set(x, y, z);
  }
  for (int z = 3; z < 6; ++z)  // a thin slab through everything
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) m.set(x, y, z);
  const auto d2 = squaredDistance(m);
  const auto t = localThickness(m, d2);
  std::vector<float> ref(t.size(), 0.0f);
  for (std::size_t c = 0; c < d2.size(); ++c) {
    if (!d2[c]) continue;
    const int x = int(c % nx), y = int(c / nx % ny), z = int(c / (std::size_t(nx) * ny));
    const float dia = float(2.0 * std::sqrt(double(d2[c])));
    for (std::size_t k = 0; k < d2.size(); ++k) {
      const int X = int(k % nx), Y = int(k / nx % ny), Z = int(k / (std::size_t(nx) * ny));
      if ((X - x) * (X - x) + (Y - y) * (Y - y) + (Z - z) * (Z - z) < d2[c]) ref[k] = std::max(ref[k], dia);
    }
  }
  for (std::size_t k = 0; k < t.size(); ++k) ASSERT_EQ(t[k], ref[k]) << k;
}

TEST(LocalThickness, EmptyAndFullVolumes) {
  BitMask m = grid(8, 8, 8);
  EXPECT_EQ(poreSizes(localThickness(m, squaredDistance(m)), 1e-5).voxels, 0u);
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) m.set(x, y, z);
  const auto t = localThickness(m, squaredDistance(m));
  // The grid's outside is off: the cube is one pore; its central ball (r = 4) gives 8 at the centre,
  // the corners only smaller balls reach; nothing is 0 or above 8.
  EXPECT_FLOAT_EQ(t[m.geom.index(4, 4, 4)], 8.0f);
  for (const float v : t) {
    EXPECT_GT(v, 0.0f);
    EXPECT_LE(v, 8.0f);
  }
}

}  // namespace
}  // namespace pbpm
