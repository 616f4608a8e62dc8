// Voxelization (Eqs. 6-11), mean flux and the owner/flux VDB grids on a pellet-sized synthetic
// structure: ~130k particles of radius 76 um filling ~64 % of a 6 mm x 13.2 mm cylinder (jittered
// FCC lattice, no real packing) and the 1.3 M shortest neighbour pairs as bonds (radius 0.4 r),
// voxel size 12 um. Prints JSON (times in s, memory in MB).
//   bench_voxelize [--threads N] [--particles N] [--bonds M] [--flux-grid] [--write out.vdb]
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>

#include "bench/bench_common.h"
#include "common/cpu_time.h"
#include "common/progress.h"
#include "imaging/flux.h"
#include "imaging/voxelize.h"
#include "imaging/voxelize_vdb.h"

using namespace pbpm;

namespace {

struct Structure {
  std::vector<double> pos, rad, brad;
  std::vector<std::int64_t> pair;
  ParticlesView P() const { return {pos.data(), rad.data(), rad.size()}; }
  BondsView B() const { return {pair.data(), brad.data(), brad.size()}; }
};

// Jittered FCC lattice inside the cylinder (radius Rc, height H, axis z from 0), centres at least
// r from the walls; the lattice constant is chosen for ~n particles.
Structure makeParticles(std::size_t n, double r, double Rc, double H, unsigned seed) {
  const double inner = M_PI * (Rc - r) * (Rc - r) * (H - 2 * r);
  const double a = std::cbrt(4.0 * inner / double(n));
  const double jit = 0.04 * a;  // +-4 % of the cell: breaks the lattice's symmetry, few overlaps
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-jit, jit);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  Structure s;
  const int m = int(std::ceil(Rc / a)) + 1, mz = int(std::ceil(H / a)) + 1;
  for (int k = 0; k <= mz; ++k)
    for (int j = -m; j <= m; ++j)
      for (int i = -m; i <= m; ++i)
        for (const auto& b : basis) {
          const double x = (i + b[0]) * a + U(rng), y = (j + b[1]) * a + U(rng), z = (k + b[2]) * a + r + U(rng);
          if (std::hypot(x, y) > Rc - r || z < r || z > H - r) continue;
          s.pos.insert(s.pos.end(), {x, y, z});
          s.rad.push_back(r);
        }
  return s;
}

// The m shortest particle pairs (cell list over pairs closer than `cut`), ties broken by index.
void makeBonds(Structure& s, std::size_t m, double cut, double rb) {
  const std::size_t n = s.rad.size();
  double lo[3] = {1e300, 1e300, 1e300};
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], s.pos[3 * i + a]);
  int dim[3];
  double hi[3] = {-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) hi[a] = std::max(hi[a], s.pos[3 * i + a]);
  for (int a = 0; a < 3; ++a) dim[a] = int((hi[a] - lo[a]) / cut) + 1;
  auto cellOf = [&](std::size_t i, int a) { return int((s.pos[3 * i + a] - lo[a]) / cut); };
  std::vector<std::uint32_t> start(std::size_t(dim[0]) * dim[1] * dim[2] + 1, 0), list(n);
  auto cid = [&](int x, int y, int z) { return std::size_t(x) + std::size_t(dim[0]) * (y + std::size_t(dim[1]) * z); };
  for (std::size_t i = 0; i < n; ++i) ++start[cid(cellOf(i, 0), cellOf(i, 1), cellOf(i, 2)) + 1];
  for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) list[fill[cid(cellOf(i, 0), cellOf(i, 1), cellOf(i, 2))]++] = std::uint32_t(i);
  struct Pair { double d; std::uint32_t i, j; };
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = cellOf(i, 0), cy = cellOf(i, 1), cz = cellOf(i, 2);
    for (int z = std::max(cz - 1, 0); z <= std::min(cz + 1, dim[2] - 1); ++z)
      for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, dim[1] - 1); ++y)
        for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, dim[0] - 1); ++x)
          for (std::uint32_t q = start[cid(x, y, z)]; q < start[cid(x, y, z) + 1]; ++q) {
            const std::uint32_t j = list[q];
            if (j <= i) continue;
            const double d = std::hypot(s.pos[3 * i] - s.pos[3 * j], s.pos[3 * i + 1] - s.pos[3 * j + 1],
                                        s.pos[3 * i + 2] - s.pos[3 * j + 2]);
            if (d < cut) pairs.push_back({d, std::uint32_t(i), j});
          }
  }
  auto less = [](const Pair& a, const Pair& b) { return std::tie(a.d, a.i, a.j) < std::tie(b.d, b.i, b.j); };
  if (pairs.size() > m) {
    std::nth_element(pairs.begin(), pairs.begin() + std::ptrdiff_t(m), pairs.end(), less);
    pairs.resize(m);
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return std::tie(a.i, a.j) < std::tie(b.i, b.j); });
  for (const Pair& p : pairs) {
    s.pair.insert(s.pair.end(), {std::int64_t(p.i), std::int64_t(p.j)});
    s.brad.push_back(rb);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Voxelization / flux / owner-grid benchmark"};
  int threads = 0;
  std::size_t nParticles = 130000, nBonds = 1300000;
  bool fluxGrid = false, noFlux = false, noOwner = false;
  std::string write;
  app.add_option("--threads", threads, "TBB threads (0 = all)");
  app.add_option("--particles", nParticles, "target particle count");
  app.add_option("--bonds", nBonds, "bond count");
  app.add_flag("--flux-grid", fluxGrid, "also build the Vec3S flux grid (several GB at full size)");
  app.add_option("--write", write, "write the grids to this .vdb file");
  app.add_flag("--no-mean-flux", noFlux, "skip meanFlux");
  app.add_flag("--no-owner-grid", noOwner, "skip the owner grid");
  CLI11_PARSE(app, argc, argv);
  std::unique_ptr<tbb::global_control> gc;
  if (threads > 0) gc = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);

  const double r = 76e-6, Rc = 3e-3, H = 13.2e-3, vs = 12e-6;
  bench::Json j;
  j.machine();
  j.num("threads", threads > 0 ? threads : double(std::thread::hardware_concurrency()));
  double t = bench::now();
  Structure s = makeParticles(nParticles, r, Rc, H, 42);
  makeBonds(s, nBonds, 0.29e-3, 0.4 * r);
  j.num("structure.particles", double(s.rad.size()));
  j.num("structure.bonds", double(s.brad.size()));
  j.num("structure.particle_radius_m", r);
  j.num("structure.bond_radius_m", 0.4 * r);
  j.num("structure.solid_fraction_of_cylinder", double(s.rad.size()) * 4.0 / 3.0 * M_PI * r * r * r / (M_PI * Rc * Rc * H));
  j.num("structure.generate_s", bench::now() - t);

  const GridGeometry g = gridFor(s.P(), vs, 2);
  j.num("grid.voxel_size_m", vs);
  j.str("grid.dims", std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" + std::to_string(g.dims[2]));
  j.num("grid.voxels", double(g.count()));
  const double baseMB = bench::currentRssMB();
  j.num("memory.structure_rss_mb", baseMB);

  Progress quiet("bench", true);
  bench::resetPeak();
  t = bench::now();
  double c = pbpm::cpuSeconds();
  Voxelization v = voxelize(g, s.P(), s.B(), &quiet);
  j.num("voxelize.s", bench::now() - t);
  j.num("voxelize.cpu_s", pbpm::cpuSeconds() - c);
  j.num("voxelize.peak_rss_mb", bench::peakSinceResetMB());
  j.num("voxelize.peak_above_structure_mb", bench::peakSinceResetMB() - baseMB);
  j.num("voxelize.particle_voxels", double(v.particleVoxels));
  j.num("voxelize.bond_voxels", double(v.bondVoxels));

  // region: voxels whose centre lies inside the pellet cylinder
  BitMask region(g);
  for (int k = 0; k < g.dims[2]; ++k) {
    const double z = g.origin[2] + k * vs;
    if (z < 0 || z > H) continue;
    for (int jj = 0; jj < g.dims[1]; ++jj) {
      const double y = g.origin[1] + jj * vs;
      if (std::abs(y) > Rc) continue;
      const double hx = std::sqrt(Rc * Rc - y * y);
      const int i0 = std::max(0, int(std::ceil((-hx - g.origin[0]) / vs))), i1 = std::min(g.dims[0], int(std::floor((hx - g.origin[0]) / vs)) + 1);
      if (i0 < i1) setRun(region.row(jj, k), i0, i1);
    }
  }
  if (!noFlux) {
  bench::resetPeak();
  t = bench::now();
  c = pbpm::cpuSeconds();
  std::size_t nFlux = 0;
  const auto f = meanFlux(g, s.P(), s.B(), region, v.particle, &nFlux);
  j.num("mean_flux.s", bench::now() - t);
  j.num("mean_flux.cpu_s", pbpm::cpuSeconds() - c);
  j.num("mean_flux.peak_rss_mb", bench::peakSinceResetMB());
  j.num("mean_flux.x", f[0]);
  j.num("mean_flux.y", f[1]);
  j.num("mean_flux.z", f[2]);
  j.num("mean_flux.voxels", double(nFlux));
  j.num("mean_flux.pellet_voxels", double(region.countOn()));
  }
  v = Voxelization{};
  region = BitMask{};

  if (noOwner) {
    j.print();
    return 0;
  }
  const double before = bench::currentRssMB();
  bench::resetPeak();
  t = bench::now();
  c = pbpm::cpuSeconds();
  VoxelGrids grids = buildVoxelGrids(g, s.P(), s.B(), {true, false}, &quiet);
  j.num("owner_grid.s", bench::now() - t);
  j.num("owner_grid.cpu_s", pbpm::cpuSeconds() - c);
  j.num("owner_grid.peak_rss_mb", bench::peakSinceResetMB());
  j.num("owner_grid.peak_above_before_mb", bench::peakSinceResetMB() - before);
  j.num("owner_grid.leaves", double(grids.stats.ownerLeaves));
  j.num("owner_grid.active_voxels", double(grids.stats.ownerActive));
  j.num("owner_grid.mem_usage_mb", double(grids.stats.ownerBytes) / (1 << 20));
  j.num("owner_grid.bytes_per_leaf", double(grids.stats.ownerBytes) / double(std::max<std::size_t>(1, grids.stats.ownerLeaves)));
  if (fluxGrid) {
    const double before2 = bench::currentRssMB();
    bench::resetPeak();
    t = bench::now();
    c = pbpm::cpuSeconds();
    VoxelGrids fg = buildVoxelGrids(g, s.P(), s.B(), {false, true}, &quiet);
    j.num("flux_grid.s", bench::now() - t);
    j.num("flux_grid.cpu_s", pbpm::cpuSeconds() - c);
    j.num("flux_grid.peak_above_before_mb", bench::peakSinceResetMB() - before2);
    j.num("flux_grid.leaves", double(fg.stats.fluxLeaves));
    j.num("flux_grid.active_voxels", double(fg.stats.fluxActive));
    j.num("flux_grid.mem_usage_mb", double(fg.stats.fluxBytes) / (1 << 20));
    grids.flux = fg.flux;
    grids.stats.fluxLeaves = fg.stats.fluxLeaves;
    grids.stats.fluxActive = fg.stats.fluxActive;
    grids.stats.fluxBytes = fg.stats.fluxBytes;
  }
  if (!write.empty()) {
    t = bench::now();
    writeVoxelGrids(write, grids);
    j.num("write.s", bench::now() - t);
  }
  j.num("memory.process_peak_rss_mb", bench::peakRssMB());
  j.print();
  return 0;
}
