#include "coupling/imaging_area_provider.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "imaging/morphology.h"
#include "imaging/surface.h"
#include "imaging/voxelize.h"

namespace pbpm {
namespace {

class ImagingAreaProvider final : public ExternalAreaProvider {
public:
  ImagingAreaProvider(double voxelSize, double probe) : h_(voxelSize) { opt_.probeDiameter = probe; }

  std::vector<double> areas(const AreaQuery& q) override {
    const std::size_t n = q.position->size();
    if (n == 0) return {};
    // The grid: the particles' bounding box plus the largest radius and a voxel, on the lattice
    // of voxel size h (detectSurface pads it further for the probe).
    double lo[3], hi[3], rmax = 0;
    for (int a = 0; a < 3; ++a) lo[a] = std::numeric_limits<double>::infinity(), hi[a] = -lo[a];
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3d& x = (*q.position)[k];
      const double c[3] = {x.x, x.y, x.z};
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
      rmax = std::max(rmax, (*q.radius)[k]);
    }
    GridGeometry g;
    g.voxel_size = h_;
    for (int a = 0; a < 3; ++a) {
      const double o = std::floor((lo[a] - rmax) / h_) - 1;
      g.origin[a] = o * h_;
      g.dims[a] = static_cast<int>(std::ceil((hi[a] + rmax) / h_) + 1 - o) + 1;
    }
    pos_.resize(3 * n);
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3d& x = (*q.position)[k];
      pos_[3 * k] = x.x, pos_[3 * k + 1] = x.y, pos_[3 * k + 2] = x.z;
    }
    pair_.clear();
    bondRadius_.clear();
    for (std::size_t b = 0; b < q.pair->size(); ++b) {
      if (!(*q.intact)[b]) continue;
      pair_.push_back((*q.pair)[b].i);
      pair_.push_back((*q.pair)[b].j);
      bondRadius_.push_back((*q.bondRadius)[b]);
    }
    const ParticlesView particles{pos_.data(), q.radius->data(), n};
    const BondsView bonds{pair_.data(), bondRadius_.data(), bondRadius_.size()};
    Voxelization v = voxelize(g, particles, bonds, nullptr);
    BitMask occupied = std::move(v.particle);
    orInPlace(occupied, v.bond);
    v = Voxelization();
    const Surface surf = detectSurface(occupied, opt_, nullptr);
    ++calls_;
    return externalAreas(surf, particles);
  }

  std::string describe() const override {
    char b[160];
    std::snprintf(b, sizeof b, "imaging surface detection (Sect. 2.5.2), voxel %.3g um, probe %.3g um, %d calls",
                  h_ * 1e6, opt_.probeDiameter * 1e6, calls_);
    return b;
  }

private:
  double h_;
  SurfaceOptions opt_;
  std::vector<double> pos_, bondRadius_;
  std::vector<std::int64_t> pair_;
  int calls_ = 0;
};

}  // namespace

std::unique_ptr<ExternalAreaProvider> makeImagingAreaProvider(double voxelSize, double probeDiameter) {
  return std::make_unique<ImagingAreaProvider>(voxelSize, probeDiameter);
}

}  // namespace pbpm
