// .vdb round trip of masks, the 8x8 transpose, and bad files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "common/error.h"
#include "imaging/dense_reference.h"
#include "imaging/vdb_io.h"
#include "scratch_dir.h"

using namespace pbpm;
namespace fs = std::filesystem;

namespace {
fs::path tmpDir() { return test::scratchDir("pbpm_vdb_"); }
}  // namespace

TEST(Vdb, Transpose8x8MatchesNaive) {
  std::mt19937_64 rng(3);
  for (int t = 0; t < 1000; ++t) {
    const std::uint64_t x = rng();
    std::uint64_t naive = 0;
    for (int r = 0; r < 8; ++r)
      for (int c = 0; c < 8; ++c)
        if ((x >> (8 * r + c)) & 1) naive |= std::uint64_t(1) << (8 * c + r);
    EXPECT_EQ(transpose8x8(x), naive);
  }
}

TEST(Vdb, MaskRoundTripKeepsGeometryAndBits) {
  GridGeometry g;
  g.dims = {77, 45, 39};  // not multiples of 8
  g.voxel_size = 12e-6;
  g.origin = {-3e-4, 1.2e-4, 5e-5};
  BitMask m = testref::randomBlobs(g, 15, 2.0, 9.0, 17);
  // a fully solid block so that pruning to tiles is exercised
  for (int z = 8; z < 32; ++z)
    for (int y = 8; y < 32; ++y)
      for (int x = 8; x < 40; ++x) m.set(x, y, z);
  const auto path = (tmpDir() / "mask.vdb").string();
  VdbWriteOptions opt;
  opt.meta["source"] = "unit test";
  writeMasksVdb(path, {{"solid", &m}}, opt);
  const BitMask r = readMaskVdb(path, "solid");
  EXPECT_EQ(r.geom.dims, g.dims);
  EXPECT_NEAR(r.geom.voxel_size, g.voxel_size, 1e-18);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(r.geom.origin[a], g.origin[a], 1e-15);
  EXPECT_EQ(r.words, m.words);
  const BitMask d = readMaskVdb(path, "density");  // the Blender grid has the same voxels
  EXPECT_EQ(d.countOn(), m.countOn());
  EXPECT_EQ(readVdbMetadata(path).at("source"), "unit test");
  const auto names = vdbGridNames(path);
  EXPECT_EQ(names.size(), 2u);
}

TEST(Vdb, BadFilesAreInputErrors) {
  const auto dir = tmpDir();
  EXPECT_THROW(readMaskVdb((dir / "missing.vdb").string()), InputError);
  const auto junk = (dir / "junk.vdb").string();
  std::ofstream(junk) << "this is not a vdb file";
  try {
    readMaskVdb(junk);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("junk.vdb"), std::string::npos);
  }
  GridGeometry g;
  g.dims = {10, 10, 10};
  g.voxel_size = 1e-5;
  BitMask m(g);
  m.set(1, 2, 3);
  const auto p = (dir / "one.vdb").string();
  writeMasksVdb(p, {{"solid", &m}});
  EXPECT_THROW(readMaskVdb(p, "nonexistent"), InputError);
  BitMask e(g);
  const auto pe = (dir / "empty.vdb").string();
  writeMasksVdb(pe, {{"solid", &e}}, {false, {}});
  EXPECT_THROW(readMaskVdb(pe, "solid"), InputError);
  // no temporary files left behind
  for (const auto& f : fs::directory_iterator(dir))
    EXPECT_EQ(f.path().string().find(".tmp-"), std::string::npos) << f.path();
}
