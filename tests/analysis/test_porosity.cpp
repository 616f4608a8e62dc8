// Porosity, open porosity, profiles and Dice (analysis/porosity.h) on synthetic volumes whose
// answers are counted by construction.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/porosity.h"


namespace pbpm {
namespace {

constexpr double h = 1e-5;  // voxel size, m

BitMask grid(int nx, int ny, int nz) {
  GridGeometry g;
  g.dims = {nx, ny, nz};
  g.voxel_size = h;
  return BitMask(g);
}

// A hollow sphere: solid shell between radii 8 and 16 voxels around the centre of a 41^3 grid;
// with `hole`, a drilled channel of half-width 4 along +x through the shell.
BitMask shell(bool hole, std::size_t* cavity, std::size_t* channel) {
  BitMask m = grid(41, 41, 41);
  *cavity = *channel = 0;
  for (int z = 0; z < 41; ++z)
    for (int y = 0; y < 41; ++y)
      for (int x = 0; x < 41; ++x) {
        const int dx = x - 20, dy = y - 20, dz = z - 20, r2 = dx * dx + dy * dy + dz * dz;
        const bool drilled = hole && dx > 0 && std::abs(dy) <= 4 && std::abs(dz) <= 4;
        if (r2 <= 64) ++*cavity;
        else if (r2 <= 256 && drilled) ++*channel;
        else if (r2 <= 256) m.set(x, y, z);
      }
  return m;
}

TEST(Porosity, ClosedShellHasNoOpenPores) {
  std::size_t cavity = 0, channel = 0;
  const BitMask solid = shell(false, &cavity, &channel);
  const BitMask hull = closedObject(solid, 30 * h);  // the ball cannot enter: the hull is the sphere
  const BitMask probe = closedObject(solid, 4 * h);
  const PorosityResult r = porosity(solid, hull, probe, 8, 8);
  EXPECT_EQ(r.poreVoxels, cavity);
  EXPECT_EQ(r.hullVoxels, cavity + solid.countOn());
  EXPECT_DOUBLE_EQ(r.porosity, double(cavity) / double(r.hullVoxels));
  EXPECT_EQ(r.openPoreVoxels, 0u);
  // Radial shells are cylindrical around z: the innermost column (z = -16..16) crosses the cavity
  // for |z| <= 8, 17 of 33 voxels; the rim is solid.
  EXPECT_NEAR(r.radial.porosity.front(), 17.0 / 33.0, 0.05);
  EXPECT_DOUBLE_EQ(r.radial.porosity.back(), 0.0);
  EXPECT_NEAR(r.axisX, 20 * h, 1e-12);
}

TEST(Porosity, DrilledShellOpensItsCavity) {
  std::size_t cavity = 0, channel = 0;
  const BitMask solid = shell(true, &cavity, &channel);
  const BitMask hull = closedObject(solid, 30 * h);
  const BitMask probe = closedObject(solid, 4 * h);  // a 4-voxel probe passes the 9-voxel channel
  const PorosityResult r = porosity(solid, hull, probe, 8, 8);
  // The hull's ball enters the channel's mouth a little: those voxels are outside the pellet.
  EXPECT_LE(r.poreVoxels, cavity + channel);
  EXPECT_GT(r.poreVoxels, 0.95 * double(cavity + channel));
  // Every cavity and channel voxel that a 4-voxel ball can reach is open: all but the corners the
  // ball cannot fill (at most 10 % here).
  EXPECT_GT(r.openPoreVoxels, 0.9 * double(cavity + channel));
  EXPECT_LE(r.openPoreVoxels, r.poreVoxels);
  EXPECT_GT(r.openPorosity, 0.9 * r.porosity);
}

TEST(Dice, IdenticalDisjointAndHalf) {
  BitMask a = grid(70, 4, 4), b = grid(70, 4, 4), all = grid(70, 4, 4);
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 70; ++x) {
        all.set(x, y, z);
        if (x < 35) a.set(x, y, z);
        if (x >= 35) b.set(x, y, z);
      }
  EXPECT_DOUBLE_EQ(dice(a, a, all), 1.0);
  EXPECT_DOUBLE_EQ(dice(a, b, all), 0.0);
  BitMask c = a;
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 70; ++x) c.set(x, y, z, x < 35 && y < 2);  // half of a
  EXPECT_DOUBLE_EQ(dice(a, c, all), 2.0 * 0.5 / 1.5);
  EXPECT_DOUBLE_EQ(dice(grid(70, 4, 4), grid(70, 4, 4), all), 1.0);  // both empty
}

TEST(Porosity, MismatchedMasksAreRefused) {
  EXPECT_THROW(porosity(grid(8, 8, 8), grid(8, 8, 9), grid(8, 8, 8)), std::invalid_argument);
  EXPECT_THROW(porosity(grid(8, 8, 8), grid(8, 8, 8), grid(8, 8, 8)), std::invalid_argument);  // empty hull
}

}  // namespace
}  // namespace pbpm
