#include "imaging/voxelize_vdb.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/progress.h"
#include "imaging/flux.h"
#include "imaging/vdb_write.h"
#include "imaging/voxelize.h"

namespace pbpm {
namespace {

using OwnerLeaf = openvdb::Int32Grid::TreeType::LeafNodeType;
using FluxLeaf = openvdb::Vec3SGrid::TreeType::LeafNodeType;
static_assert(OwnerLeaf::DIM == 8 && FluxLeaf::DIM == 8, "blocks of 8 x 8 rows assume 8^3 leaves");

int floor8(int v) { return v & ~7; }  // two's complement: rounds towards -infinity
int mod8(int v) { return v & 7; }

// Per-thread buffers for one block of rows: W x 8 x 8 voxels laid out as consecutive 8^3 leaves
// (x-major inside a leaf, as OpenVDB's LeafNode offset), so leaf c is [512 c, 512 c + 512).
struct Scratch {
  std::vector<std::uint8_t> kind;  // 0 empty, 1 particle voxel, 2 bond voxel
  std::vector<double> best;        // squared lattice distance to the current owner (particle voxels)
  std::vector<std::int32_t> owner;
  std::vector<double> flux;  // 3 per voxel
  void reset(std::size_t n, bool withFlux) {
    kind.assign(n, 0);
    best.resize(n);
    owner.assign(n, -1);  // the background, so a leaf's values are copied as one block
    if (withFlux) flux.assign(3 * n, 0.0);
  }
};

struct BlockLeaves {
  std::vector<std::unique_ptr<OwnerLeaf>> owner;
  std::vector<std::unique_ptr<FluxLeaf>> flux;
};

// Millimetres, as in vdb_io: OpenVDB refuses a scale whose determinant is below 3e-15, i.e. voxels
// under ~14 um given in metres (the paper's 12 um would throw), and mm is what CT software and
// Blender users expect.
constexpr double kMmPerM = 1e3;

openvdb::math::Transform::Ptr transformFor(const GridGeometry& g, const std::array<int, 3>& off) {
  auto xf = openvdb::math::Transform::createLinearTransform(g.voxel_size * kMmPerM);
  const openvdb::Vec3d residual(g.origin[0] - off[0] * g.voxel_size, g.origin[1] - off[1] * g.voxel_size,
                                g.origin[2] - off[2] * g.voxel_size);
  if (residual != openvdb::Vec3d(0.0)) xf->postTranslate(residual * kMmPerM);
  return xf;
}

}  // namespace

std::array<int, 3> vdbIndexOffset(const GridGeometry& g) {
  validateGrid(g, "vdbIndexOffset");
  std::array<int, 3> off{};
  // keep every leaf coordinate (origin rounded down to 8, end rounded up) inside int32
  constexpr double lim = double(std::numeric_limits<int>::max()) - 64;
  for (int a = 0; a < 3; ++a) {
    const double n = std::round(g.origin[a] / g.voxel_size);
    if (!(std::abs(n) + g.dims[a] < lim))
      throw InputError("vdbIndexOffset: grid.origin[" + std::to_string(a) + "] / voxel_size = " +
                       std::to_string(n) + " with " + std::to_string(g.dims[a]) +
                       " voxels; expected the grid to fit OpenVDB's 32-bit index space");
    off[a] = int(n);
  }
  return off;
}

VoxelGrids buildVoxelGrids(const GridGeometry& g, ParticlesView particles, BondsView bonds,
                           const VoxelGridOptions& opt, Progress* progress) {
  openvdb::initialize();
  const LatticeStructure s = toLattice(g, particles, bonds, "buildVoxelGrids");
  const std::array<int, 3> off = vdbIndexOffset(g);
  // blocks of 8 x 8 rows that start on leaf boundaries of the VDB index space
  const RowBlocks rb = binRowBlocks(g, s, 8, 8, mod8(off[1]), mod8(off[2]));
  const int xStart = floor8(off[0]) - off[0];  // local i of the first leaf column (<= 0)
  const int nLeafX = g.dims[0] > 0 ? (g.dims[0] - xStart + 7) / 8 : 0;
  const std::size_t nScratch = std::size_t(nLeafX) * 512;

  std::vector<BlockLeaves> leaves(rb.count());
  tbb::enumerable_thread_specific<Scratch> scratch;
  if (progress) progress->stage("owner/flux grids", rb.count());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rb.count(), 1), [&](const auto& r) {
    Scratch& sc = scratch.local();
    for (std::size_t blk = r.begin(); blk < r.end(); ++blk) {
      const VoxelBox box = rb.box(g, blk);
      const int leafY = floor8(off[1] + box.lo[1]), leafZ = floor8(off[2] + box.lo[2]);
      auto at = [&](int i, int j, int k) {
        return std::size_t(i - xStart) * 64 + std::size_t(off[1] + j - leafY) * 8 + std::size_t(off[2] + k - leafZ);
      };
      sc.reset(nScratch, opt.flux);
      // particles in ascending index order: a strictly smaller distance is needed to take a voxel
      // over, so equal distances keep the lower index
      for (std::uint32_t q = rb.particleStart[blk]; q < rb.particleStart[blk + 1]; ++q) {
        const std::uint32_t p = rb.particles[q];
        const LatticeSphere& sp = s.spheres[p];
        forEachParticleRun(box, sp, [&](int j, int k, int i0, int i1) {
          const double dy = j - sp.c[1], dz = k - sp.c[2];
          for (int i = i0; i < i1; ++i) {
            const std::size_t v = at(i, j, k);
            const double d2 = latticeNorm2(i - sp.c[0], dy, dz);
            if (sc.kind[v] != 1 || d2 < sc.best[v]) {
              sc.kind[v] = 1;
              sc.best[v] = d2;
              sc.owner[v] = std::int32_t(p);
            }
          }
        });
      }
      // bonds in ascending index order: the first bond to reach an empty voxel owns it
      for (std::uint32_t q = rb.bondStart[blk]; q < rb.bondStart[blk + 1]; ++q) {
        const std::uint32_t b = rb.bonds[q];
        const LatticeBond lb = s.bond(b);
        const std::int64_t p1 = bonds.pair[2 * b], p2 = bonds.pair[2 * b + 1];
        const auto u = bondDirection(particles, bonds, b);
        const double u2[3] = {u[0] * u[0], u[1] * u[1], u[2] * u[2]};
        forEachBondRun(box, lb, [&](int j, int k, int i0, int i1) {
          for (int i = i0; i < i1; ++i) {
            const std::size_t v = at(i, j, k);
            if (sc.kind[v] == 1) continue;
            if (sc.kind[v] == 0) {
              const double d1 = latticeNorm2(i - lb.c1[0], j - lb.c1[1], k - lb.c1[2]);
              const double d2 = latticeNorm2(i - lb.c2[0], j - lb.c2[1], k - lb.c2[2]);
              sc.kind[v] = 2;
              sc.owner[v] = std::int32_t(d1 < d2 ? p1 : d2 < d1 ? p2 : std::min(p1, p2));
            }
            if (opt.flux)
              for (int a = 0; a < 3; ++a) sc.flux[3 * v + a] += u2[a];
          }
        });
      }
      BlockLeaves& out = leaves[blk];
      for (int c = 0; c < nLeafX; ++c) {
        const std::size_t base = std::size_t(c) * 512;
        // value masks from the kinds, 64 voxels per word (leaf offset n -> word n/64, bit n%64)
        openvdb::util::NodeMask<3> any, bond;
        for (openvdb::Index w = 0; w < 8; ++w) {
          std::uint64_t a = 0, bd = 0;
          for (int n = 0; n < 64; ++n) {
            const std::uint8_t kd = sc.kind[base + 64 * w + n];
            a |= std::uint64_t(kd != 0) << n;
            bd |= std::uint64_t(kd == 2) << n;
          }
          any.template getWord<openvdb::Index64>(w) = a;
          bond.template getWord<openvdb::Index64>(w) = bd;
        }
        const openvdb::Coord origin(off[0] + xStart + 8 * c, leafY, leafZ);
        if (opt.owner && !any.isOff()) {
          auto leaf = std::make_unique<OwnerLeaf>(origin, -1, false);
          std::copy_n(sc.owner.data() + base, 512, leaf->buffer().data());
          leaf->setValueMask(any);
          out.owner.push_back(std::move(leaf));
        }
        if (opt.flux && !bond.isOff()) {
          auto leaf = std::make_unique<FluxLeaf>(origin, openvdb::Vec3s(0.0f), false);
          openvdb::Vec3s* dst = leaf->buffer().data();
          for (openvdb::Index n = 0; n < 512; ++n)
            if (sc.kind[base + n] == 2) {
              const double* f = &sc.flux[3 * (base + n)];
              dst[n] = openvdb::Vec3s(float(f[0]), float(f[1]), float(f[2]));
            }
          leaf->setValueMask(bond);
          out.flux.push_back(std::move(leaf));
        }
      }
      if (progress) progress->advance(1);
    }
  });
  if (progress) progress->done();

  // Adding whole leaves is cheap (a few hash/child lookups each); done serially in block order so
  // the tree does not depend on scheduling.
  const auto xf = transformFor(g, off);
  auto describe = [&](openvdb::GridBase& grid, const char* name, const char* what) {
    grid.setName(name);
    grid.setTransform(xf->copy());
    grid.setGridClass(openvdb::GRID_UNKNOWN);
    grid.insertMeta("units", openvdb::StringMetadata("mm"));  // of the transform
    grid.insertMeta("voxel_size_m", openvdb::DoubleMetadata(g.voxel_size));
    grid.insertMeta("description", openvdb::StringMetadata(what));
  };
  VoxelGrids out;
  if (opt.owner) {
    auto grid = openvdb::Int32Grid::create(-1);
    for (auto& bl : leaves)
      for (auto& leaf : bl.owner) grid->tree().addLeaf(leaf.release());
    describe(*grid, "owner",
             "particle index per voxel of the Eqs. 6-11 voxelization (particle voxels: nearest snapped "
             "centre, ties to the lower index; bond voxels: nearer end particle of the lowest-index bond); "
             "-1 = empty");
    out.stats.ownerLeaves = grid->tree().leafCount();
    out.stats.ownerActive = grid->tree().activeVoxelCount();
    out.stats.ownerBytes = grid->tree().memUsage();
    out.owner = grid;
  }
  if (opt.flux) {
    auto grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    for (auto& bl : leaves)
      for (auto& leaf : bl.flux) grid->tree().addLeaf(leaf.release());
    describe(*grid, "flux",
             "F_a = sum over bonds covering the voxel of u_a^2 (u = unit bond direction), per axis x,y,z; "
             "dimensionless; active on bond voxels");
    grid->setVectorType(openvdb::VEC_INVARIANT);
    out.stats.fluxLeaves = grid->tree().leafCount();
    out.stats.fluxActive = grid->tree().activeVoxelCount();
    out.stats.fluxBytes = grid->tree().memUsage();
    out.flux = grid;
  }
  return out;
}

void writeVoxelGrids(const std::filesystem::path& path, const VoxelGrids& grids) {
  openvdb::initialize();
  requireWritableParent(path, "VDB output");
  openvdb::GridCPtrVec v;
  if (grids.owner) v.push_back(grids.owner);
  if (grids.flux) v.push_back(grids.flux);
  if (v.empty()) throw InputError("writeVoxelGrids '" + path.string() + "': no grids were built");
  AtomicOutput out(path);
  writeVdbChecked(out.tmp().string(), v, openvdb::MetaMap(), path.string(),
                  openvdb::io::Archive::DEFAULT_COMPRESSION_FLAGS);
  out.commit();
}

}  // namespace pbpm
