// Cost and resolution error of the in-run surface re-detection (solver/external_area.h through
// coupling/imaging_area_provider.h: voxelize the current particles and intact bonds, Sect. 2.5.2,
// nearest-particle areas) on a whole structure, as a coupled bpm-run calls it. A fraction of the
// bonds is broken at random (seeded) to mimic a cracked pellet; for every voxel size the call is
// timed and its per-particle areas compared with the finest voxel size's:
//   area_l1_rel = sum_k |A_k - A_k,fine| / sum_k A_k,fine,   total_rel = sum A / sum A_fine - 1.
// Prints one JSON object.
//   bench_surface_update --structure s.h5 [--voxel 12e-6,24e-6,48e-6] [--probe 100e-6]
//                        [--broken 0,0.4] [--reps 1] [--threads 0]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "bench/bench_common.h"
#include "coupling/imaging_area_provider.h"
#include "structure/structure_io.h"

using namespace pbpm;

int main(int argc, char** argv) {
  CLI::App app("Cost per call and voxel-size error of the in-run external-area re-detection");
  std::string file;
  std::vector<double> voxels{12e-6, 24e-6, 48e-6}, brokenFractions{0.0, 0.4};
  double probe = 100e-6;
  int reps = 1, threads = 0;
  app.add_option("--structure", file, "structure.h5 (ct2bpm build)")->required()->check(CLI::ExistingFile);
  app.add_option("--voxel", voxels, "voxel sizes, m, finest first (default 12e-6,24e-6,48e-6)")->delimiter(',');
  app.add_option("--probe", probe, "probe diameter, m (default 100e-6, the paper's)");
  app.add_option("--broken", brokenFractions, "fractions of bonds broken at random (default 0,0.4)")->delimiter(',');
  app.add_option("--reps", reps, "timed calls per setting (median reported; default 1)")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "TBB threads (0: all)")->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  if (threads <= 0) threads = tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);

  const Structure s = readStructure(file);
  const std::size_t n = s.particleCount(), m = s.bondCount();
  std::vector<Vec3d> pos(n);
  for (std::size_t k = 0; k < n; ++k) pos[k] = {s.position[3 * k], s.position[3 * k + 1], s.position[3 * k + 2]};
  std::vector<ParticlePair> pair(m);
  for (std::size_t b = 0; b < m; ++b)
    pair[b] = {static_cast<std::uint32_t>(s.pair[2 * b]), static_cast<std::uint32_t>(s.pair[2 * b + 1])};

  bench::Json j;
  j.str("benchmark", "bench_surface_update");
  j.str("structure", file);
  j.num("particles", double(n));
  j.num("bonds", double(m));
  j.num("probe_m", probe);
  j.num("threads", threads);
  j.machine();
  std::mt19937_64 rng(1);
  for (const double frac : brokenFractions) {
    std::vector<std::uint8_t> intact(m, 1);
    std::uniform_real_distribution<double> u(0, 1);
    std::size_t broken = 0;
    for (std::size_t b = 0; b < m; ++b)
      if (u(rng) < frac) intact[b] = 0, ++broken;
    const AreaQuery q{&pos, &s.radius, &pair, &s.bondRadius, &intact};
    std::vector<double> fine;
    char tag[64];
    for (const double h : voxels) {
      std::snprintf(tag, sizeof tag, "broken%.2f.voxel%.0fum.", frac, h * 1e6);
      auto provider = makeImagingAreaProvider(h, probe);
      std::vector<double> times, a;
      double peak = 0;
      for (int r = 0; r < reps; ++r) {
        bench::resetPeak();
        const double t0 = bench::now();
        a = provider->areas(q);
        times.push_back(bench::now() - t0);
        peak = std::max(peak, bench::peakSinceResetMB());
      }
      std::sort(times.begin(), times.end());
      double total = 0;
      std::size_t exposed = 0;
      for (const double x : a) total += x, exposed += x > 0;
      if (fine.empty()) fine = a;
      double l1 = 0, totalFine = 0;
      for (std::size_t k = 0; k < n; ++k) l1 += std::fabs(a[k] - fine[k]), totalFine += fine[k];
      const std::string t = tag;
      j.num(t + "broken_bonds", double(broken));
      j.num(t + "seconds", times[times.size() / 2]);
      j.num(t + "peak_rss_mb", peak);
      j.num(t + "area_total_m2", total);
      j.num(t + "particles_exposed", double(exposed));
      j.num(t + "area_l1_rel", totalFine > 0 ? l1 / totalFine : 0);
      j.num(t + "total_rel", totalFine > 0 ? total / totalFine - 1 : 0);
      std::fprintf(stderr, "bench_surface_update: broken %.2f voxel %.0f um: %.2f s, area %.4g m2\n", frac, h * 1e6,
                   times[times.size() / 2], total);
    }
  }
  j.print();
  return 0;
}
