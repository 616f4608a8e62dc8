#include "imaging/vdb_io.h"
#include "imaging/vdb_write.h"

#include <openvdb/io/Archive.h>
#include <openvdb/openvdb.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <cmath>
#include <tuple>
#include <filesystem>
#include <mutex>

#include "common/atomic_file.h"
#include "common/error.h"
#include "imaging/bitrow.h"

namespace pbpm {
namespace {

using BoolLeaf = openvdb::BoolTree::LeafNodeType;

void initVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

// VDB transforms are in millimetres: OpenVDB refuses a scale whose determinant is below 3e-15
// (voxels under 14 um in metres), and mm is what CT software and Blender users expect.
constexpr double kMmPerM = 1e3;

double unitToMetres(const std::string& u) {
  if (u == "m") return 1.0;
  if (u == "mm" || u.empty()) return 1e-3;
  if (u == "um" || u == "µm") return 1e-6;
  throw InputError("units '" + u + "': expected m, mm or um");
}

openvdb::math::Transform::Ptr transformFor(const GridGeometry& g) {
  auto xf = openvdb::math::Transform::createLinearTransform(g.voxel_size * kMmPerM);
  xf->postTranslate(openvdb::Vec3d(g.origin[0], g.origin[1], g.origin[2]) * kMmPerM);
  return xf;
}

// BitMask -> BoolGrid, one 8^3 block at a time: bytes of 8 x-bits per (y, z) are transposed into
// the leaf layout (word = local x, bit = 8 y + z).
openvdb::BoolGrid::Ptr toBoolGrid(const BitMask& m, const std::string& name) {
  const int nbx = (m.nx() + 7) / 8, nby = (m.ny() + 7) / 8, nbz = (m.nz() + 7) / 8;
  std::vector<std::vector<BoolLeaf*>> slabs(nbz);
  tbb::parallel_for(0, nbz, [&](int bz) {
    for (int by = 0; by < nby; ++by)
      for (int bx = 0; bx < nbx; ++bx) {
        std::uint64_t words[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        bool any = false;
        for (int y = 0; y < 8; ++y) {
          const int yy = 8 * by + y;
          if (yy >= m.ny()) break;
          std::uint64_t w = 0;  // byte z = x-bits of row (yy, 8bz+z)
          for (int z = 0; z < 8; ++z) {
            const int zz = 8 * bz + z;
            if (zz >= m.nz()) break;
            w |= (bitrow::read64(m.row(yy, zz), m.wordsPerRow, 8 * bx) & 0xFF) << (8 * z);
          }
          if (!w) continue;
          any = true;
          const std::uint64_t t = transpose8x8(w);  // byte x = z-bits
          for (int x = 0; x < 8; ++x) words[x] |= ((t >> (8 * x)) & 0xFF) << (8 * y);
        }
        if (!any) continue;
        auto* leaf = new BoolLeaf(openvdb::Coord(8 * bx, 8 * by, 8 * bz), false, false);
        BoolLeaf::NodeMaskType mask;
        for (int x = 0; x < 8; ++x) mask.template getWord<std::uint64_t>(x) = words[x];
        leaf->setValueMask(mask);
        leaf->buffer() = BoolLeaf::Buffer(mask);
        slabs[bz].push_back(leaf);
      }
  });
  auto grid = openvdb::BoolGrid::create(false);
  for (auto& s : slabs)
    for (auto* leaf : s) grid->tree().addLeaf(leaf);
  grid->tree().prune();
  grid->setName(name);
  grid->setTransform(transformFor(m.geom));
  grid->setGridClass(openvdb::GRID_UNKNOWN);
  grid->insertMeta("pbpm_dims", openvdb::Vec3IMetadata(openvdb::Vec3i(m.nx(), m.ny(), m.nz())));
  grid->insertMeta("units", openvdb::StringMetadata("mm"));
  return grid;
}

// Sets the bits of a dense box (VDB index space = mask index space) clipped to the mask.
void fillBox(BitMask& m, const openvdb::CoordBBox& b) {
  const int x0 = std::max(0, b.min().x()), x1 = std::min(m.nx() - 1, b.max().x());
  if (x0 > x1) return;
  for (int z = std::max(0, b.min().z()); z <= std::min(m.nz() - 1, b.max().z()); ++z)
    for (int y = std::max(0, b.min().y()); y <= std::min(m.ny() - 1, b.max().y()); ++y)
      for (long x = x0; x <= x1; x += 64)
        bitrow::or64(m.row(y, z), m.wordsPerRow, x, ~std::uint64_t(0), int(std::min<long>(64, x1 - x + 1)));
}

template <class TreeT>
void fromTree(const TreeT& tree, BitMask& m) {
  // leaves: active-state words transposed back into rows (the inverse of toBoolGrid)
  std::vector<const typename TreeT::LeafNodeType*> leaves;
  for (auto it = tree.cbeginLeaf(); it; ++it) leaves.push_back(it.getLeaf());
  // leaves of one z-slab of 8 write disjoint rows only when grouped by origin z; sort by (z, y)
  std::sort(leaves.begin(), leaves.end(), [](auto* a, auto* b) {
    const auto &oa = a->origin(), &ob = b->origin();
    return std::make_tuple(oa[2], oa[1], oa[0]) < std::make_tuple(ob[2], ob[1], ob[0]);
  });
  std::vector<std::size_t> slabStart{0};
  for (std::size_t i = 1; i < leaves.size(); ++i)
    if (leaves[i]->origin()[2] != leaves[i - 1]->origin()[2] || leaves[i]->origin()[1] != leaves[i - 1]->origin()[1])
      slabStart.push_back(i);
  slabStart.push_back(leaves.size());
  tbb::parallel_for(std::size_t(0), slabStart.size() - 1, [&](std::size_t s) {
    for (std::size_t li = slabStart[s]; li < slabStart[s + 1]; ++li) {
      const auto* leaf = leaves[li];
      const auto o = leaf->origin();
      const auto& vm = leaf->getValueMask();
      for (int y = 0; y < 8; ++y) {
        const int yy = o[1] + y;
        if (yy < 0 || yy >= m.ny()) continue;
        std::uint64_t w = 0;  // byte x = z-bits of (x, y)
        for (int x = 0; x < 8; ++x)
          w |= ((vm.template getWord<std::uint64_t>(x) >> (8 * y)) & 0xFF) << (8 * x);
        if (!w) continue;
        const std::uint64_t t = transpose8x8(w);  // byte z = x-bits
        for (int z = 0; z < 8; ++z) {
          const int zz = o[2] + z;
          const std::uint64_t bits = (t >> (8 * z)) & 0xFF;
          if (!bits || zz < 0 || zz >= m.nz()) continue;
          for (int x = 0; x < 8; ++x)
            if ((bits >> x) & 1) {
              const int xx = o[0] + x;
              if (xx >= 0 && xx < m.nx()) m.row(yy, zz)[xx >> 6] |= std::uint64_t(1) << (xx & 63);
            }
        }
      }
    }
  });
  // tiles (uniform blocks above leaf level)
  auto it = tree.cbeginValueOn();
  it.setMaxDepth(TreeT::ValueOnCIter::LEAF_DEPTH - 1);
  for (; it; ++it) {
    if (it.isVoxelValue()) continue;
    openvdb::CoordBBox b;
    it.getBoundingBox(b);
    fillBox(m, b);
  }
}

openvdb::GridBase::Ptr openGrid(const std::string& path, const std::string& name, openvdb::io::File& f) {
  if (!std::filesystem::exists(path)) throw InputError(path + ": file not found");
  try {
    f.open();
  } catch (const std::exception& e) {
    throw InputError(path + ": not a readable OpenVDB file (" + e.what() + ")");
  }
  std::string gname = name;
  if (gname.empty()) {
    auto it = f.beginName();
    if (it == f.endName()) throw InputError(path + ": the file holds no grids");
    gname = *it;
  }
  if (!f.hasGrid(gname)) throw InputError(path + ": no grid named '" + gname + "'");
  try {
    return f.readGrid(gname);
  } catch (const std::exception& e) {
    throw InputError(path + ": grid '" + gname + "' is corrupt (" + e.what() + ")");
  }
}

}  // namespace

void writeMasksVdb(const std::string& path, const std::vector<NamedMask>& masks, const VdbWriteOptions& opt) {
  initVdb();
  if (masks.empty()) throw std::logic_error("writeMasksVdb: no masks");
  requireWritableParent(path, "VDB output");
  openvdb::GridPtrVec grids;
  for (const auto& nm : masks) {
    if (std::abs(nm.mask->geom.voxel_size - masks[0].mask->geom.voxel_size) > 1e-12)
      throw std::logic_error("writeMasksVdb: masks with different voxel sizes");
    grids.push_back(toBoolGrid(*nm.mask, nm.name));
  }
  if (opt.density) {
    const auto& src = static_cast<const openvdb::BoolGrid&>(*grids[0]);
    auto d = openvdb::FloatGrid::create(0.0f);
    d->setTree(std::make_shared<openvdb::FloatTree>(src.tree(), 0.0f, 1.0f, openvdb::TopologyCopy()));
    d->tree().prune();
    d->setName("density");
    d->setTransform(src.transform().copy());
    d->setGridClass(openvdb::GRID_FOG_VOLUME);
    grids.push_back(d);
  }
  openvdb::MetaMap meta;
  meta.insertMeta("units", openvdb::StringMetadata("mm"));
  meta.insertMeta("creator", openvdb::StringMetadata("PelletBPM"));
  for (const auto& [k, v] : opt.meta) meta.insertMeta(k, openvdb::StringMetadata(v));
  AtomicOutput out(path);
  writeVdbChecked(out.tmp().string(), openvdb::GridCPtrVec(grids.begin(), grids.end()), meta, path,
                  openvdb::io::COMPRESS_BLOSC);
  out.commit();
}

namespace {
// io::File's own layout (grid offsets for random access and delayed loading) written into a stream
// owned here: Archive's seekable write is protected, io::Stream's public one is not seekable.
class SeekableArchive : public openvdb::io::Archive {
public:
  openvdb::io::Archive::Ptr copy() const override { return std::make_shared<SeekableArchive>(*this); }
  void writeTo(std::ostream& os, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta) const {
    Archive::write(os, grids, /*seekable=*/true, meta);
  }
};
}  // namespace

void writeVdbChecked(const std::string& written, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta,
                     const std::string& target, std::uint32_t compression) {
  initVdb();
  errno = 0;
  std::ofstream os(written, std::ios::binary | std::ios::trunc);
  if (!os) throw OutputError(target + ": cannot create '" + written + "' (" + std::strerror(errno) + ")");
  SeekableArchive archive;
  archive.setCompression(compression);
  archive.writeTo(os, grids, meta);
  os.flush();
  const int err = errno;
  os.close();
  if (!os)
    throw OutputError(target + ": cannot write the grids (" + std::string(err ? std::strerror(err) : "write failed") +
                      "); nothing was written under this name");
}

BitMask readMaskVdb(const std::string& path, const std::string& name) {
  initVdb();
  openvdb::io::File f(path);
  auto base = openGrid(path, name, f);
  const auto& xf = base->transform();
  if (!xf.isLinear() || !xf.hasUniformScale())
    throw InputError(path + ": grid '" + base->getName() + "' has a non-uniform or non-linear transform; expected a uniform voxel size");
  // grids without a "units" entry are taken to be in mm, like ours and most CT software
  const auto um = base->getMetadata<openvdb::StringMetadata>("units");
  const double toM = unitToMetres(um ? um->value() : std::string("mm"));
  GridGeometry g;
  g.voxel_size = xf.voxelSize()[0] * toM;
  const auto o = xf.indexToWorld(openvdb::Vec3d(0, 0, 0)) * toM;
  g.origin = {o[0], o[1], o[2]};
  openvdb::CoordBBox bbox = base->evalActiveVoxelBoundingBox();
  if (bbox.empty()) throw InputError(path + ": grid '" + base->getName() + "' has no active voxels (empty mask)");
  if (auto dims = base->getMetadata<openvdb::Vec3IMetadata>("pbpm_dims")) {
    g.dims = {dims->value()[0], dims->value()[1], dims->value()[2]};
  } else {  // foreign file: the active bounding box, re-anchored at its minimum corner
    const auto w = xf.indexToWorld(bbox.min()) * toM;
    g.origin = {w[0], w[1], w[2]};
    g.dims = {bbox.dim().x(), bbox.dim().y(), bbox.dim().z()};
  }
  BitMask m(g);
  // shift so that VDB index bbox.min (foreign) or 0 (ours) is mask voxel 0
  const openvdb::Coord shift = base->getMetadata<openvdb::Vec3IMetadata>("pbpm_dims") ? openvdb::Coord(0) : bbox.min();
  auto load = [&](const auto& grid) {
    if (shift == openvdb::Coord(0)) {
      fromTree(grid.tree(), m);
    } else {
      auto copy = grid.deepCopy();
      copy->tree().voxelizeActiveTiles();
      for (auto it = copy->tree().cbeginValueOn(); it; ++it) {
        const auto c = it.getCoord() - shift;
        m.set(c.x(), c.y(), c.z());
      }
    }
  };
  if (auto b = openvdb::gridPtrCast<openvdb::BoolGrid>(base)) load(*b);
  else if (auto mk = openvdb::gridPtrCast<openvdb::MaskGrid>(base)) load(*mk);
  else if (auto fl = openvdb::gridPtrCast<openvdb::FloatGrid>(base)) load(*fl);
  else throw InputError(path + ": grid '" + base->getName() + "' is of type " + base->type() + "; expected a bool, mask or float grid");
  return m;
}

std::map<std::string, std::string> readVdbMetadata(const std::string& path) {
  initVdb();
  if (!std::filesystem::exists(path)) throw InputError(path + ": file not found");
  openvdb::io::File f(path);
  try {
    f.open();
  } catch (const std::exception& e) {
    throw InputError(path + ": not a readable OpenVDB file (" + e.what() + ")");
  }
  std::map<std::string, std::string> out;
  auto meta = f.getMetadata();
  for (auto it = meta->beginMeta(); it != meta->endMeta(); ++it) out[it->first] = it->second->str();
  return out;
}

std::vector<std::string> vdbGridNames(const std::string& path) {
  initVdb();
  openvdb::io::File f(path);
  try {
    f.open();
  } catch (const std::exception& e) {
    throw InputError(path + ": not a readable OpenVDB file (" + e.what() + ")");
  }
  std::vector<std::string> names;
  for (auto it = f.beginName(); it != f.endName(); ++it) names.push_back(*it);
  return names;
}

}  // namespace pbpm
