#include "coupling/imaging_area_provider.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <unordered_map>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "common/union_find.h"
#include "imaging/morphology.h"
#include "imaging/surface.h"
#include "imaging/voxelize.h"

namespace pbpm {
namespace {

// The voxel grid of a set of particles on the lattice of voxel size h anchored at 0 (so that every
// cluster's grid is a window of one global lattice): their bounding box plus the largest radius and
// a voxel (detectSurface pads it further for the probe).
GridGeometry latticeBox(const double* lo, const double* hi, double rmax, double h) {
  GridGeometry g;
  g.voxel_size = h;
  for (int a = 0; a < 3; ++a) {
    const double o = std::floor((lo[a] - rmax) / h) - 1;
    g.origin[a] = o * h;
    g.dims[a] = static_cast<int>(std::ceil((hi[a] + rmax) / h) + 1 - o) + 1;
  }
  return g;
}

}  // namespace

std::vector<std::uint32_t> surfaceClusters(const AreaQuery& q, double reach) {
  const std::size_t n = q.position->size();
  UnionFind uf(n);
  for (std::size_t b = 0; b < q.pair->size(); ++b)
    if ((*q.intact)[b]) uf.join((*q.pair)[b].i, (*q.pair)[b].j);
  // 1. spheres closer than 2 reach (their dilations could touch): a hashed cell grid (cells of
  //    2 rmax + 2 reach; the cloud may span metres once fragments fly off).
  double rmax = 0;
  for (std::size_t k = 0; k < n; ++k) rmax = std::max(rmax, (*q.radius)[k]);
  const double cell = 2 * rmax + 2 * reach;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells;
  auto key = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    return (std::uint64_t(i + (1 << 20)) << 42) | (std::uint64_t(j + (1 << 20)) << 21) | std::uint64_t(k + (1 << 20));
  };
  std::vector<std::array<std::int64_t, 3>> c(n);
  for (std::size_t p = 0; p < n; ++p) {
    const Vec3d& x = (*q.position)[p];
    c[p] = {std::int64_t(std::floor(x.x / cell)), std::int64_t(std::floor(x.y / cell)), std::int64_t(std::floor(x.z / cell))};
    for (auto& v : c[p]) v = std::clamp<std::int64_t>(v, -(1 << 20) + 2, (1 << 20) - 2);
    cells[key(c[p][0], c[p][1], c[p][2])].push_back(std::uint32_t(p));
  }
  // The pairs within reach that bonds do not join already, found in parallel against the bond
  // clusters (read-only), then joined: the partition, and so the labels (below), do not depend on
  // the order of the joins.
  std::vector<std::uint32_t> bonded(n);
  for (std::size_t p = 0; p < n; ++p) bonded[p] = uf.find(std::uint32_t(p));
  tbb::enumerable_thread_specific<std::vector<std::pair<std::uint32_t, std::uint32_t>>> found;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 512), [&](const tbb::blocked_range<std::size_t>& range) {
    auto& out = found.local();
    for (std::size_t p = range.begin(); p < range.end(); ++p) {
      const Vec3d& x = (*q.position)[p];
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const auto it = cells.find(key(c[p][0] + dx, c[p][1] + dy, c[p][2] + dz));
            if (it == cells.end()) continue;
            for (const std::uint32_t o : it->second) {
              if (o <= p || bonded[o] == bonded[p]) continue;
              const Vec3d& y = (*q.position)[o];
              const double d = std::sqrt((x.x - y.x) * (x.x - y.x) + (x.y - y.y) * (x.y - y.y) + (x.z - y.z) * (x.z - y.z));
              if (d - (*q.radius)[p] - (*q.radius)[o] < 2 * reach) out.push_back({std::uint32_t(p), o});
            }
          }
    }
  });
  for (const auto& pairs : found)
    for (const auto& [a, b] : pairs) uf.join(a, b);
  // 2. clusters whose boxes (grown by the reach) overlap are one: a cluster inside another's box
  //    may sit in a closed cavity of it, which only a common flood fill can tell.
  for (bool merged = true; merged;) {
    merged = false;
    std::unordered_map<std::uint32_t, std::array<double, 6>> box;
    for (std::size_t p = 0; p < n; ++p) {
      const Vec3d& x = (*q.position)[p];
      const double r = (*q.radius)[p] + reach;
      auto [it, fresh] = box.try_emplace(uf.find(std::uint32_t(p)), std::array<double, 6>{x.x - r, x.y - r, x.z - r, x.x + r, x.y + r, x.z + r});
      auto& b = it->second;
      b = {std::min(b[0], x.x - r), std::min(b[1], x.y - r), std::min(b[2], x.z - r),
           std::max(b[3], x.x + r), std::max(b[4], x.y + r), std::max(b[5], x.z + r)};
    }
    std::vector<std::pair<std::array<double, 6>, std::uint32_t>> order;
    order.reserve(box.size());
    for (const auto& [root, b] : box) order.push_back({b, root});
    std::sort(order.begin(), order.end());  // by the lower x bound: sweep
    std::vector<std::size_t> active;
    for (std::size_t k = 0; k < order.size(); ++k) {
      const auto& b = order[k].first;
      std::erase_if(active, [&](std::size_t a) { return order[a].first[3] < b[0]; });
      for (const std::size_t a : active) {
        const auto& o = order[a].first;
        if (o[4] >= b[1] && b[4] >= o[1] && o[5] >= b[2] && b[5] >= o[2])
          merged |= uf.join(order[a].second, order[k].second);
      }
      active.push_back(k);
    }
  }
  // label: the smallest particle of the cluster (the first one met in index order)
  std::vector<std::uint32_t> label(n), first(n, 0xffffffffu);
  for (std::size_t p = 0; p < n; ++p) {
    std::uint32_t& f = first[uf.find(std::uint32_t(p))];
    if (f == 0xffffffffu) f = std::uint32_t(p);
    label[p] = f;
  }
  return label;
}

namespace {

class ImagingAreaProvider final : public ExternalAreaProvider {
public:
  ImagingAreaProvider(double voxelSize, double probe, bool clustered) : h_(voxelSize), clustered_(clustered) {
    opt_.probeDiameter = probe;
  }

  std::vector<double> areas(const AreaQuery& q) override {
    const std::size_t n = q.position->size();
    if (n == 0) return {};
    ++calls_;
    // Particles far apart (fragments that flew off) do not share a grid: the grid of their common
    // bounding box grows with the cube of the distance (a 10 cm cloud of 24 um voxels is 10^11
    // voxels). Each cluster of spheres whose dilations could touch gets its own window of the
    // same lattice; the result is the whole-domain one (test_area_provider compares them).
    std::vector<std::uint32_t> label(n, 0);
    if (clustered_) label = surfaceClusters(q, (probeRadiusVoxels(opt_.probeDiameter, h_) + 3) * h_);
    // Members and intact bonds of each cluster, gathered once (clusters in the order of their
    // smallest particle; local_: a particle's index within its cluster).
    std::vector<std::uint32_t> cluster(n);
    std::vector<std::vector<std::uint32_t>> members, bonds;
    local_.resize(n);
    for (std::size_t p = 0; p < n; ++p) {
      if (label[p] == p) members.emplace_back();  // a cluster's first particle (label 0 for all: one grid)
      cluster[p] = label[p] == p ? std::uint32_t(members.size() - 1) : cluster[label[p]];
      local_[p] = std::uint32_t(members[cluster[p]].size());
      members[cluster[p]].push_back(std::uint32_t(p));
    }
    bonds.resize(members.size());
    for (std::size_t b = 0; b < q.pair->size(); ++b)
      if ((*q.intact)[b]) bonds[cluster[(*q.pair)[b].i]].push_back(std::uint32_t(b));  // a bond joins one cluster
    clusters_ = members.size();
    std::vector<double> area(n, 0.0);
    for (std::size_t c = 0; c < members.size(); ++c) detect(q, members[c], bonds[c], area);
    return area;
  }

  std::string describe() const override {
    char b[200];
    std::snprintf(b, sizeof b,
                  "imaging surface detection (Sect. 2.5.2), voxel %.3g um, probe %.3g um, %d calls, %zu clusters in the last",
                  h_ * 1e6, opt_.probeDiameter * 1e6, calls_, clusters_);
    return b;
  }

private:
  // The surface of the particles `ids` and the intact bonds `bondIds` between them on their own grid.
  void detect(const AreaQuery& q, const std::vector<std::uint32_t>& ids, const std::vector<std::uint32_t>& bondIds,
              std::vector<double>& area) {
    const std::size_t m = ids.size();
    double lo[3], hi[3], rmax = 0;
    for (int a = 0; a < 3; ++a) lo[a] = std::numeric_limits<double>::infinity(), hi[a] = -lo[a];
    pos_.resize(3 * m);
    rad_.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      const Vec3d& x = (*q.position)[ids[k]];
      const double c[3] = {x.x, x.y, x.z};
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]), pos_[3 * k + a] = c[a];
      rad_[k] = (*q.radius)[ids[k]];
      rmax = std::max(rmax, rad_[k]);
    }
    const GridGeometry g = latticeBox(lo, hi, rmax, h_);
    pair_.clear();
    bondRadius_.clear();
    for (const std::uint32_t b : bondIds) {
      pair_.push_back(local_[(*q.pair)[b].i]);
      pair_.push_back(local_[(*q.pair)[b].j]);
      bondRadius_.push_back((*q.bondRadius)[b]);
    }
    const ParticlesView particles{pos_.data(), rad_.data(), m};
    const BondsView bonds{pair_.data(), bondRadius_.data(), bondRadius_.size()};
    Voxelization v = voxelize(g, particles, bonds, nullptr);
    BitMask occupied = std::move(v.particle);
    orInPlace(occupied, v.bond);
    v = Voxelization();
    const Surface surf = detectSurface(occupied, opt_, nullptr);
    const std::vector<double> a = externalAreas(surf, particles);
    for (std::size_t k = 0; k < m; ++k) area[ids[k]] = a[k];
  }

  double h_;
  bool clustered_;
  SurfaceOptions opt_;
  std::vector<double> pos_, rad_, bondRadius_;
  std::vector<std::int64_t> pair_;
  std::vector<std::uint32_t> local_;
  int calls_ = 0;
  std::size_t clusters_ = 0;
};

}  // namespace

std::unique_ptr<ExternalAreaProvider> makeImagingAreaProvider(double voxelSize, double probeDiameter) {
  return std::make_unique<ImagingAreaProvider>(voxelSize, probeDiameter, true);
}

std::unique_ptr<ExternalAreaProvider> makeWholeDomainAreaProvider(double voxelSize, double probeDiameter) {
  return std::make_unique<ImagingAreaProvider>(voxelSize, probeDiameter, false);
}

}  // namespace pbpm
