// Tests of the owner/flux VDB grids: values against the brute-force ownership rule and per-voxel
// flux, topology against voxelize(), index space and transform, and a .vdb round trip.
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <unistd.h>

#include "common/error.h"
#include "imaging/flux.h"
#include "imaging/voxelize.h"
#include "imaging/voxelize_vdb.h"
#include "random_structure.h"

using namespace pbpm;

namespace {

using test::Structure;

// Dense overlapping particles (many voxels claimed by several particles, exact distance ties from
// half-voxel positions with an exact voxel size of 1/8) and bonds between near particles.
Structure randomStructure(const GridGeometry& g, int n, int m, unsigned seed) {
  return test::randomStructure(g, n, m, seed, {3.0, 0.3, false, 18.0, 0.8, 3.5});
}

GridGeometry testGrid() {
  GridGeometry g;
  g.dims = {45, 30, 35};
  g.voxel_size = 0.125;
  g.origin = {-1.375, 0.625, 3.0};  // index offsets -11, 5, 24: leaves straddle the grid edges
  return g;
}

}  // namespace

TEST(VoxelizeVdb, OwnerAndFluxMatchBruteForce) {
  const GridGeometry g = testGrid();
  const Structure s = randomStructure(g, 250, 700, 31);
  const VoxelGrids grids = buildVoxelGrids(g, s.P(), s.B());
  auto owner = openvdb::gridPtrCast<openvdb::Int32Grid>(grids.owner);
  auto flux = openvdb::gridPtrCast<openvdb::Vec3SGrid>(grids.flux);
  ASSERT_TRUE(owner && flux);
  const auto off = vdbIndexOffset(g);
  EXPECT_EQ(off, (std::array<int, 3>{-11, 5, 24}));

  std::vector<LatticeSphere> sp;
  for (std::size_t p = 0; p < s.rad.size(); ++p) sp.push_back(latticeSphere(g, &s.pos[3 * p], s.rad[p]));
  std::vector<LatticeBond> bd;
  for (std::size_t b = 0; b < s.brad.size(); ++b)
    bd.push_back(latticeBond(sp[std::size_t(s.pair[2 * b])], sp[std::size_t(s.pair[2 * b + 1])], s.brad[b] / g.voxel_size));

  auto oacc = owner->getConstAccessor();
  auto facc = flux->getConstAccessor();
  std::size_t nPart = 0, nBond = 0, ties = 0;
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i) {
        // brute force of the documented rule
        int expect = -1;
        double best = 0;
        int containing = 0;
        for (std::size_t p = 0; p < sp.size(); ++p) {
          if (!inParticle(sp[p], i, j, k)) continue;
          const double d2 = latticeNorm2(i - sp[p].c[0], j - sp[p].c[1], k - sp[p].c[2]);
          if (containing > 0 && d2 == best) ++ties;
          if (expect < 0 || d2 < best) expect = int(p), best = d2;
          ++containing;
        }
        bool bondVoxel = false;
        double F[3] = {0, 0, 0};
        if (expect < 0)
          for (std::size_t b = 0; b < bd.size(); ++b) {
            if (!inBond(bd[b], i, j, k)) continue;
            const std::int64_t p1 = s.pair[2 * b], p2 = s.pair[2 * b + 1];
            if (!bondVoxel) {
              const double d1 = latticeNorm2(i - bd[b].c1[0], j - bd[b].c1[1], k - bd[b].c1[2]);
              const double d2 = latticeNorm2(i - bd[b].c2[0], j - bd[b].c2[1], k - bd[b].c2[2]);
              expect = int(d1 < d2 ? p1 : d2 < d1 ? p2 : std::min(p1, p2));
              bondVoxel = true;
            }
            const auto u = bondDirection(s.P(), s.B(), b);
            for (int a = 0; a < 3; ++a) F[a] += u[a] * u[a];
          }
        const openvdb::Coord c(off[0] + i, off[1] + j, off[2] + k);
        ASSERT_EQ(oacc.isValueOn(c), expect >= 0) << i << " " << j << " " << k;
        ASSERT_EQ(oacc.getValue(c), expect) << i << " " << j << " " << k;
        ASSERT_EQ(facc.isValueOn(c), bondVoxel) << i << " " << j << " " << k;
        if (bondVoxel) {
          for (int a = 0; a < 3; ++a) ASSERT_NEAR(facc.getValue(c)[a], F[a], 1e-6 * (1 + F[a]));
        }
        nPart += expect >= 0 && !bondVoxel;
        nBond += bondVoxel;
      }
  EXPECT_GT(ties, 100u);  // the tie rule was exercised
  // nothing is active outside the grid, and the topology is voxelize()'s
  const Voxelization v = voxelize(g, s.P(), s.B());
  EXPECT_EQ(v.particleVoxels, nPart);
  EXPECT_EQ(v.bondVoxels, nBond);
  EXPECT_EQ(owner->activeVoxelCount(), nPart + nBond);
  EXPECT_EQ(flux->activeVoxelCount(), nBond);
  EXPECT_EQ(grids.stats.ownerActive, nPart + nBond);
  EXPECT_EQ(grids.stats.fluxActive, nBond);
  EXPECT_EQ(grids.stats.ownerLeaves, owner->tree().leafCount());
}

TEST(VoxelizeVdb, TransformMapsIndexToVoxelCentre) {
  struct Case { std::array<double, 3> origin; double vs; };
  for (const Case cs : {Case{{-1.375, 0.625, 3.0}, 0.125},  // on the lattice
                        Case{{0.01, -0.3, 7.77}, 0.125},    // off the lattice
                        Case{{-3.06e-3, -3.06e-3, -1.2e-5}, 12e-6}}) {  // the paper's 12 um voxels
    GridGeometry g = testGrid();
    g.origin = cs.origin;
    g.voxel_size = cs.vs;
    Structure s;
    s.pos = {g.origin[0] + 5 * g.voxel_size, g.origin[1] + 5 * g.voxel_size, g.origin[2] + 5 * g.voxel_size};
    s.rad = {2 * g.voxel_size};
    const VoxelGrids grids = buildVoxelGrids(g, s.P(), s.B(), {true, false});
    EXPECT_FALSE(grids.flux);
    const auto off = vdbIndexOffset(g);
    const auto& xf = grids.owner->transform();
    EXPECT_NEAR(xf.voxelSize()[0], 1e3 * g.voxel_size, 1e-12);  // transform in mm
    for (auto [i, j, k] : {std::array<int, 3>{0, 0, 0}, std::array<int, 3>{44, 29, 34}, std::array<int, 3>{5, 5, 5}}) {
      const openvdb::Vec3d w = xf.indexToWorld(openvdb::Coord(off[0] + i, off[1] + j, off[2] + k));
      const auto c = g.centre(i, j, k);
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(w[a], 1e3 * c[a], 1e-9);
    }
    auto owner = openvdb::gridPtrCast<openvdb::Int32Grid>(grids.owner);
    EXPECT_EQ(owner->tree().getValue(openvdb::Coord(off[0] + 5, off[1] + 5, off[2] + 5)), 0);
    EXPECT_EQ(owner->activeVoxelCount(), 33u);  // lattice points within radius 2
  }
}

TEST(VoxelizeVdb, WriteAndReadBack) {
  const GridGeometry g = testGrid();
  const Structure s = randomStructure(g, 80, 200, 5);
  const VoxelGrids grids = buildVoxelGrids(g, s.P(), s.B());
  const auto dir = std::filesystem::temp_directory_path() / ("pbpm_vox_vdb_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "structure_voxels.vdb";
  writeVoxelGrids(path, grids);
  openvdb::io::File f(path.string());
  f.open();
  auto owner = openvdb::gridPtrCast<openvdb::Int32Grid>(f.readGrid("owner"));
  auto flux = openvdb::gridPtrCast<openvdb::Vec3SGrid>(f.readGrid("flux"));
  f.close();
  ASSERT_TRUE(owner && flux);
  EXPECT_EQ(owner->activeVoxelCount(), grids.stats.ownerActive);
  EXPECT_EQ(flux->activeVoxelCount(), grids.stats.fluxActive);
  EXPECT_EQ(owner->metaValue<std::string>("units"), "mm");
  EXPECT_DOUBLE_EQ(owner->metaValue<double>("voxel_size_m"), g.voxel_size);
  EXPECT_DOUBLE_EQ(flux->voxelSize()[0], 1e3 * g.voxel_size);
  auto orig = openvdb::gridPtrCast<openvdb::Int32Grid>(grids.owner);
  for (auto it = orig->cbeginValueOn(); it; ++it) ASSERT_EQ(owner->tree().getValue(it.getCoord()), *it);
  std::filesystem::remove_all(dir);
  EXPECT_THROW(writeVoxelGrids(dir / "missing" / "x.vdb", grids), InputError);
}

TEST(VoxelizeVdb, BadInputThrows) {
  const GridGeometry g = testGrid();
  Structure s = randomStructure(g, 10, 5, 2);
  s.rad[3] = -1;
  EXPECT_THROW(buildVoxelGrids(g, s.P(), s.B()), InputError);
  GridGeometry far = g;
  far.origin[0] = 1e12 * g.voxel_size;
  EXPECT_THROW(vdbIndexOffset(far), InputError);
}
